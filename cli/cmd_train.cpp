// foos train: single-agent PPO on the batched simulator (docs/training.md).
//
// Outputs in --out DIR: config.json (the effective training config), table.json (the
// engine config), progress.csv (one row per rollout), checkpoints/ckpt-N.ckpt every
// checkpoint_every_rollouts rollouts, agent.ckpt at the end (also after Ctrl-C). Every
// checkpoint holds the trainer state (simulator state, episode accumulators), so that
// --resume DIR continues bit-identically. With --record-every K, replays/rollout-N.foosreplay
// every K rollouts; report.html (view/report.h) at the end, also after Ctrl-C.
#include <fmt/core.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "cli/command.h"
#include "rl/agent_checkpoint.h"
#include "rl/checkpoint_io.h"
#include "rl/evaluate.h"
#include "rl/trainer.h"
#ifdef FOOS_HAVE_VIEW
#include "view/play.h"
#include "view/replay.h"
#include "view/report.h"
#endif

namespace foos::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct TrainArgs {
  std::string task, opponent, preset = "paper", config, out, resume;
  int64_t samples = 0;
  uint64_t seed = 0;
  int threads = 0, checkpoint_every = -1;
  int record_every = 0, record_envs = 2;
  bool quiet = false;
  int eval_episodes = 0;
  bool eval_only = false;
};

std::atomic<bool> g_stop{false};
extern "C" void on_sigint(int) {
  g_stop.store(true);
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends the process at once
}

void write_text(const std::string& path, const std::string& text) {
  write_file_atomic(path, text.data(), text.size());
}

const char* kCsvHeader =
    "samples,wall_s,mean_return,goal_rate,behind_striker_rate,mean_episode_steps,episodes,"
    "rollout/ep_rew_mean,rollout/ep_len_mean,train/policy_gradient_loss,train/value_loss,"
    "train/entropy_loss,train/approx_kl,train/clip_fraction,train/explained_variance,"
    "train/learning_rate,train/loss,train/n_updates,train/clip_range,train/clip_range_vf,"
    "train/std,train/grad_norm,time/fps,sim_s,inference_s,update_s\n";

std::string num(double v) {
  return std::isfinite(v) ? fmt::format("{:.8g}", v) : "nan";
}

std::string csv_row(const RolloutReport& r) {
  const auto& e = r.episodes;
  const double n = double(e.episodes);
  const double nan = std::nan("");
  const auto& p = r.ppo;
  const double dt = r.sim_s + r.inference_s + r.update_s;
  std::vector<std::string> f = {fmt::format("{}", r.samples),
                                num(r.wall_s),
                                num(n ? e.return_sum / n : nan),
                                num(n ? e.goals / n : nan),
                                num(n ? e.behind_striker / n : nan),
                                num(n ? e.steps_sum / n : nan),
                                fmt::format("{}", e.episodes),
                                num(r.ep_rew_mean),
                                num(r.ep_len_mean),
                                num(p.policy_gradient_loss),
                                num(p.value_loss),
                                num(p.entropy_loss),
                                num(p.approx_kl),
                                num(p.clip_fraction),
                                num(p.explained_variance),
                                num(p.learning_rate),
                                num(p.loss),
                                fmt::format("{}", p.n_updates),
                                num(p.clip_range),
                                num(p.clip_range_vf),
                                num(p.std),
                                num(p.grad_norm),
                                num(dt > 0 ? r.rollout_samples / dt : nan),
                                num(r.sim_s),
                                num(r.inference_s),
                                num(r.update_s)};
  std::string s;
  for (size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
  return s + "\n";
}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = long(s + 0.5);
  return t >= 3600 ? fmt::format("{}:{:02}:{:02}", t / 3600, t / 60 % 60, t % 60)
                   : fmt::format("{}:{:02}", t / 60, t % 60);
}

// Keeps the header and the first `rows` data rows (a resumed run rewrites what came after
// its checkpoint).
void truncate_csv(const std::string& path, int64_t rows) {
  std::ifstream f(path);
  std::string line, kept;
  int64_t i = -1;
  while (i < rows && std::getline(f, line)) kept += line + "\n", ++i;
  f.close();
  std::ofstream(path, std::ios::trunc) << kept;
}

// The learned agent (sampled and deterministic) and the scripted tracker on the same rod,
// against each opponent the issue asks for: striker vs an empty goal and vs the tracker
// goalkeeper; goalkeeper vs the tracker striker. Written to DIR/eval.json.
void evaluate_run(const TrainConfig& cfg, const Agent& agent, int episodes,
                  const std::string& out) {
  nlohmann::json j;
  const Role role = cfg.task == "striker" ? Role::striker : Role::goalkeeper;
  const std::vector<std::string> opponents = role == Role::striker
                                                 ? std::vector<std::string>{"none", "tracker"}
                                                 : std::vector<std::string>{"tracker"};
  for (const std::string& opp : opponents) {
    TrainConfig c = cfg;
    c.opponent = opp;
    const EnvConfig e = make_env_config(c);
    std::optional<EvalPlayer> o;
    if (opp != "none") o = EvalPlayer{nullptr, true, scripted_kind_from_name(opp)};
    auto put = [&](const std::string& who, const EvalResult& r) {
      j[opp][who] = {{"episodes", r.episodes},
                     {"mean_return", r.mean_return},
                     {"goal_rate", r.goal_rate},
                     {"behind_striker_rate", r.behind_striker_rate},
                     {"mean_episode_steps", r.mean_episode_steps}};
      fmt::print(stderr,
                 "  vs {:<8} {:<22} goal rate {:5.1f}% | return {:7.3f} | behind striker {:5.1f}% "
                 "| {:.0f} steps\n",
                 opp, who, 100 * r.goal_rate, r.mean_return, 100 * r.behind_striker_rate,
                 r.mean_episode_steps);
    };
    put("agent_deterministic",
        evaluate(e, role, EvalPlayer{&agent, true}, o, episodes, cfg.seed + 1000, cfg.threads));
    put("agent_sampled",
        evaluate(e, role, EvalPlayer{&agent, false}, o, episodes, cfg.seed + 1000, cfg.threads));
    put("scripted_tracker", evaluate(e, role, EvalPlayer{nullptr, true, ScriptedKind::tracker}, o,
                                     episodes, cfg.seed + 1000, cfg.threads));
  }
  const std::string text = j.dump(2) + "\n";
  write_text((fs::path(out) / "eval.json").string(), text);
}

#ifdef FOOS_HAVE_VIEW
// One episode in each of `envs` environments of the current policy, deterministic (the mode
// of every action), written to DIR/replays/rollout-<N>.foosreplay. It plays in its own small
// batch with the trainer's engine config and a copy of the agent (frozen normaliser, own
// random stream), so the training batch, its random streams and its statistics are never
// touched: a run is bit-identical with or without recording. The batch seed is the same for
// every rollout, so successive replays start from the same ball positions.
std::string record_rollout(const Trainer& tr, const std::optional<AgentCheckpoint>& opp_ckpt,
                           const std::string& out, int64_t rollout, int envs) {
  const TrainConfig& cfg = tr.config();
  const Role role = tr.role(), orole = other(role);
  const uint64_t seed = cfg.seed ^ 0x7265636f7264ull;  // "record"
  BatchEnv env(tr.env_config(), envs, seed, 1);
  const std::string me_name = fmt::format("{} (rollout {})", role_name(role), rollout);
  std::unique_ptr<RodPolicy> me = make_frozen_policy(tr.agent(), me_name, seed, true);
  std::unique_ptr<RodPolicy> them;
  std::string them_name = "none";
  const OpponentSpec os = resolve_opponent(cfg);
  if (os.kind == OpponentSpec::kScripted) {
    them_name = scripted_kind_name(os.scripted);
    them = make_scripted_policy(them_name, orole, env.config(), seed);
  } else if (os.kind == OpponentSpec::kAgent) {
    them_name = os.path;
    them = make_frozen_policy(from_checkpoint(*opp_ckpt, os.path), os.path, seed,
                              cfg.opponent_deterministic);
  }
  std::vector<int> ids;
  for (int i = 0; i < envs; ++i) ids.push_back(i);
  ReplayRecorder rec(env, ids, 1, role == Role::striker ? me_name : them_name,
                     role == Role::striker ? them_name : me_name, seed);
  std::vector<EnvSnapshot> finals(static_cast<size_t>(envs));
  StepOutputs so;
  so.final_snapshots = finals.data();
  rec.record(env);
  // every episode ends by the time limit at the latest
  const int max_steps = env.config().table.max_episode_steps() + 1;
  for (int t = 0; t < max_steps && !rec.done(); ++t) {
    me->act(role, env);
    if (them) them->act(orole, env);
    env.step(so);
    rec.record(env, finals.data());
  }
  const fs::path dir = fs::path(out) / "replays";
  fs::create_directories(dir);
  const std::string path = (dir / fmt::format("rollout-{:06}.foosreplay", rollout)).string();
  save_replay(path, rec.take());
  return path;
}
#endif

void run_train(const TrainArgs& a, const CLI::App& cmd) {
  if (a.eval_only) {
    if (a.resume.empty())
      throw std::runtime_error("--eval-only needs --resume DIR (the run to evaluate)");
    const TrainConfig cfg =
        load_train_config((fs::path(a.resume) / "config.json").string(), TrainConfig{});
    const std::string ck = (fs::path(a.resume) / "agent.ckpt").string();
    const Agent agent = from_checkpoint(load_agent_checkpoint(ck), ck);
    fmt::print(stderr, "foos train: evaluating {} over {} episodes per opponent\n", ck,
               a.eval_episodes);
    evaluate_run(cfg, agent, std::max(1, a.eval_episodes), a.resume);
    return;
  }
  TrainConfig cfg;
  std::string out = a.out;
  std::optional<AgentCheckpoint> resume_ckpt;
  if (!a.resume.empty()) {
    // The resumed run keeps its own config; only --samples, --threads and --out may change.
    for (const char* opt : {"--task", "--opponent", "--preset", "--config", "--seed"})
      if (cmd.count(opt))
        throw std::runtime_error(
            fmt::format("--resume {}: {} cannot change on resume (the run keeps its config.json); "
                        "only --samples, "
                        "--threads, --checkpoint-every and --out may be given",
                        a.resume, opt));
    const std::string cfg_path = (fs::path(a.resume) / "config.json").string();
    cfg = load_train_config(cfg_path, TrainConfig{});
    if (out.empty()) out = a.resume;
    std::vector<std::string> candidates;
    const std::string fin = (fs::path(a.resume) / "agent.ckpt").string();
    if (fs::exists(fin)) candidates.push_back(fin);
    const fs::path cdir = fs::path(a.resume) / "checkpoints";
    if (fs::exists(cdir))
      if (auto l = CheckpointRotation(cdir.string(), cfg.checkpoint_keep).latest())
        candidates.push_back(*l);
    if (candidates.empty())
      throw std::runtime_error(
          fmt::format("--resume {}: no agent.ckpt and no checkpoints/ckpt-*.ckpt there", a.resume));
    for (const auto& c : candidates) {
      AgentCheckpoint k = load_agent_checkpoint(c);
      if (!resume_ckpt || k.rollouts > resume_ckpt->rollouts) resume_ckpt = std::move(k);
    }
    fmt::print(stderr, "foos train: resuming from rollout {} ({} samples)\n", resume_ckpt->rollouts,
               resume_ckpt->samples);
  } else {
    cfg = train_preset(a.preset);
    if (!a.config.empty()) cfg = load_train_config(a.config, cfg);
  }
  if (cmd.count("--task")) cfg.task = a.task;
  if (cmd.count("--opponent")) cfg.opponent = a.opponent;
  if (cmd.count("--samples")) cfg.samples = a.samples;
  if (cmd.count("--seed")) cfg.seed = a.seed;
  if (cmd.count("--threads")) cfg.threads = a.threads;
  if (cmd.count("--checkpoint-every")) cfg.checkpoint_every_rollouts = a.checkpoint_every;
  validate(cfg, "command line");
  if (out.empty()) throw std::runtime_error("--out DIR is required");
  fs::create_directories(out);
#ifndef FOOS_HAVE_VIEW
  if (a.record_every > 0)
    throw std::runtime_error("--record-every: this foos was built without view/ (Embree)");
#endif

  std::optional<AgentCheckpoint> opp;
  const OpponentSpec os = resolve_opponent(cfg);
  if (os.kind == OpponentSpec::kAgent) {
    if (!fs::exists(os.path))
      throw std::runtime_error(
          fmt::format("--opponent {}: not a scripted policy (idle, random, tracker, none) and no "
                      "such checkpoint file",
                      os.path));
    opp = load_agent_checkpoint(os.path);
  }
  std::unique_ptr<Trainer> tr = resume_ckpt ? std::make_unique<Trainer>(cfg, opp, *resume_ckpt)
                                            : std::make_unique<Trainer>(cfg, opp);
  write_text((fs::path(out) / "config.json").string(), train_config_to_json(cfg) + "\n");
  write_text((fs::path(out) / "table.json").string(), config_to_json(tr->env_config()) + "\n");
  const std::string csv = (fs::path(out) / "progress.csv").string();
  if (resume_ckpt && fs::exists(csv)) {
    truncate_csv(csv, resume_ckpt->rollouts);
  } else {
    std::ofstream(csv, std::ios::trunc) << kCsvHeader;
  }
  std::FILE* csvf = std::fopen(csv.c_str(), "a");
  if (!csvf) throw std::runtime_error(fmt::format("{}: cannot open for writing", csv));
  std::unique_ptr<CheckpointRotation> rot;
  if (cfg.checkpoint_every_rollouts > 0)
    rot = std::make_unique<CheckpointRotation>((fs::path(out) / "checkpoints").string(),
                                               cfg.checkpoint_keep);

  g_stop.store(false);
  std::signal(SIGINT, on_sigint);
  const bool tty = isatty(fileno(stderr));
  const double every = tty ? 0.25 : 5.0;
  auto last_print = Clock::now() - std::chrono::hours(1);
  const auto start = Clock::now();
  const int64_t start_samples = tr->agent().samples;
  RolloutReport r;
  while (!tr->done() && !g_stop.load()) {
    r = tr->train_rollout();
    std::fputs(csv_row(r).c_str(), csvf);
    std::fflush(csvf);
    if (rot && r.rollouts % cfg.checkpoint_every_rollouts == 0) {
      rot->save(tr->checkpoint(),
                std::isfinite(r.ep_rew_mean) ? std::optional<double>(r.ep_rew_mean) : std::nullopt);
    }
#ifdef FOOS_HAVE_VIEW
    if (a.record_every > 0 && r.rollouts % a.record_every == 0)
      record_rollout(*tr, opp, out, r.rollouts, a.record_envs);
#endif
    const auto now = Clock::now();
    if (!a.quiet &&
        (std::chrono::duration<double>(now - last_print).count() >= every || tr->done())) {
      last_print = now;
      const double el = std::chrono::duration<double>(now - start).count();
      const double sps = el > 0 ? (r.samples - start_samples) / el : 0;
      const double n = double(r.episodes.episodes);
      const std::string line = fmt::format(
          "samples {}/{} ({:.1f}%) | {:.0f} samples/s | return {} | goal rate {} | ETA {}",
          r.samples, cfg.samples, 100.0 * r.samples / cfg.samples, sps,
          n ? fmt::format("{:.3f}", r.episodes.return_sum / n) : "-",
          n ? fmt::format("{:.1f}%", 100.0 * r.episodes.goals / n) : "-",
          hms(sps > 0 ? (cfg.samples - r.samples) / sps : NAN));
      if (tty)
        fmt::print(stderr, "\r{:<100}", line);
      else
        fmt::print(stderr, "{}\n", line);
    }
  }
  std::signal(SIGINT, SIG_DFL);
  std::fclose(csvf);
  if (tty && !a.quiet) fmt::print(stderr, "\n");
  save_agent_checkpoint(tr->checkpoint(), (fs::path(out) / "agent.ckpt").string());
  const double el = std::chrono::duration<double>(Clock::now() - start).count();
  fmt::print(stderr, "foos train: {} after {} samples ({} rollouts) in {:.1f} s; wrote {}\n",
             g_stop.load() ? "stopped by Ctrl-C" : "done", tr->agent().samples,
             tr->agent().rollouts, el, (fs::path(out) / "agent.ckpt").string());
  if (a.eval_episodes > 0) {
    fmt::print(stderr, "foos train: evaluating over {} episodes per opponent\n", a.eval_episodes);
    evaluate_run(cfg, tr->agent(), a.eval_episodes, out);
  }
#ifdef FOOS_HAVE_VIEW
  // The run's outputs are all saved by now: a report that cannot be built is a warning.
  try {
    fmt::print(stderr, "foos train: wrote {}\n", write_run_report(out));
  } catch (const std::exception& e) {
    fmt::print(stderr, "foos train: warning: no report: {} (foos report {} retries)\n", e.what(),
               out);
  }
#endif
}

Registrar reg("", [](CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* c =
      app.add_subcommand("train", "Train a striker or goalkeeper with PPO (docs/training.md)");
  c->add_option("--task", a->task, "striker (section 4, single agent) or goalkeeper (game task)")
      ->check(CLI::IsMember({"striker", "goalkeeper"}));
  c->add_option("--opponent", a->opponent,
                "none (empty goal), idle, random, tracker, or an agent checkpoint played frozen; "
                "default: none for the striker, tracker for the goalkeeper");
  c->add_option("--preset", a->preset, "paper or throughput")
      ->check(CLI::IsMember({"paper", "throughput"}))
      ->capture_default_str();
  c->add_option("--config", a->config,
                "Training config JSON applied over the preset (docs/training.md)");
  c->add_option("--samples", a->samples, "Learner transitions to train for")
      ->check(CLI::PositiveNumber);
  c->add_option("--seed", a->seed, "Seed");
  c->add_option("--threads", a->threads, "Worker threads")->check(CLI::Range(1, 1024));
  c->add_option("--out", a->out, "Output folder (progress.csv, checkpoints, agent.ckpt)");
  c->add_option("--resume", a->resume,
                "Continue the run in this folder from its newest checkpoint");
  c->add_option("--checkpoint-every", a->checkpoint_every,
                "Save a checkpoint every K rollouts (0: only at the end)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--record-every", a->record_every,
                "Every K rollouts, record one episode per environment of the current policy "
                "(deterministic) to DIR/replays/rollout-N.foosreplay (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c->add_option("--record-envs", a->record_envs, "Environments --record-every records")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  c->add_flag("--quiet", a->quiet, "No progress line");
  c->add_option("--eval-episodes", a->eval_episodes,
                "After training, evaluate the agent and the scripted tracker over N episodes per "
                "opponent (DIR/eval.json)")
      ->check(CLI::NonNegativeNumber);
  c->add_flag("--eval-only", a->eval_only,
              "Only evaluate the run given by --resume DIR (with --eval-episodes)");
  c->callback([a, c] { run_train(*a, *c); });
});

}  // namespace

}  // namespace foos::cli
