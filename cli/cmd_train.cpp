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
#include "cli/progress.h"
#include "rl/agents/agent_checkpoint.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/checkpoint_rotation.h"
#include "rl/files/clock.h"
#include "rl/files/file_io.h"
#include "rl/search/demonstrations.h"
#include "rl/train/evaluate.h"
#include "rl/train/train_progress.h"
#include "rl/train/trainer.h"
#ifdef FOOS_HAVE_VIEW
#include "view/record_rollout.h"
#include "view/report.h"
#endif

namespace foos::cli {

namespace {

namespace fs = std::filesystem;

struct TrainArgs {
  std::string role, opponent, preset = "paper", config, out, resume;
  int64_t samples = 0;
  uint64_t seed = 0;
  int threads = 0, checkpoint_every = -1;
  int record_every = 0, record_envs = 2;
  bool quiet = false;
  int eval_episodes = 0;
  bool eval_only = false;
  std::string pretrain, init;
};

std::atomic<bool> g_stop{false};
extern "C" void on_sigint(int) {
  g_stop.store(true);
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends the process at once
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

// What a run is, resolved from the command line: its config (preset, --config and flags,
// or the resumed run's config.json), the output folder, the checkpoint it resumes from and
// its frozen opponent's checkpoint.
struct Run {
  TrainConfig cfg;
  std::string out;
  std::optional<AgentCheckpoint> resume;
  std::optional<AgentCheckpoint> opponent;
  std::optional<Demonstrations> demos;  // cfg.pretrain's, for a fresh run
  std::optional<Agent> init;            // --init's agent, for a fresh run
  std::string init_path;                // --init's file
};

// The newest checkpoint of the run in `dir`: agent.ckpt or the latest periodic one,
// whichever has more rollouts.
AgentCheckpoint newest_checkpoint(const std::string& dir) {
  const std::vector<std::string> candidates = run_checkpoints(dir);
  if (candidates.empty())
    throw std::runtime_error(
        fmt::format("--resume {}: no agent.ckpt and no checkpoints/ckpt-*.ckpt there", dir));
  std::optional<AgentCheckpoint> best;
  for (const auto& c : candidates) {
    AgentCheckpoint k = load_agent_checkpoint(c);
    if (!best || k.rollouts > best->rollouts) best = std::move(k);
  }
  return std::move(*best);
}

Run resolve_run(const TrainArgs& a, const CLI::App& cmd) {
  Run run;
  TrainConfig& cfg = run.cfg;
  run.out = a.out;
  if (!a.resume.empty()) {
    // The resumed run keeps its own config; only --samples, --threads and --out may change.
    for (const char* opt : {"--role", "--task", "--opponent", "--preset", "--config", "--seed",
                            "--pretrain", "--init"})
      if (cmd.count(opt))
        throw std::runtime_error(
            fmt::format("--resume {}: {} cannot change on resume (the run keeps its config.json); "
                        "only --samples, "
                        "--threads, --checkpoint-every and --out may be given",
                        a.resume, opt));
    cfg = load_run_train_config((fs::path(a.resume) / "config.json").string());
    if (run.out.empty()) run.out = a.resume;
    run.resume = newest_checkpoint(a.resume);
    fmt::print(stderr, "foos train: resuming from rollout {} ({} samples)\n", run.resume->rollouts,
               run.resume->samples);
  } else {
    cfg = train_preset(a.preset);
    if (!a.config.empty()) cfg = load_train_config(a.config, cfg);
  }
  if (cmd.count("--task"))  // the old name of --role
    fmt::print(stderr, "foos train: --task is now called --role; read as --role {}\n", a.role);
  if (cmd.count("--role") || cmd.count("--task")) cfg.role = a.role;
  if (cmd.count("--opponent")) cfg.opponent = a.opponent;
  if (cmd.count("--samples")) cfg.samples = a.samples;
  if (cmd.count("--seed")) cfg.seed = a.seed;
  if (cmd.count("--threads")) cfg.threads = a.threads;
  if (cmd.count("--checkpoint-every")) cfg.checkpoint_every_rollouts = a.checkpoint_every;
  if (cmd.count("--pretrain")) cfg.pretrain = a.pretrain;
  validate(cfg, "command line");
  if (!run.resume && !cfg.pretrain.empty()) {
    run.demos = load_demonstrations(cfg.pretrain);
    fmt::print(stderr, "foos train: behaviour cloning on {} ({} episodes, {} steps)\n",
               cfg.pretrain, run.demos->episodes.size(), run.demos->total_steps());
  }
  if (!run.resume && !a.init.empty()) {
    const AgentCheckpoint ck = load_agent_checkpoint(a.init);
    // the rod, observation channels and action space of this run's, named by the file
    expect_plays(ck, resolve_setup(cfg).role, make_env_config(cfg), "--init " + a.init);
    run.init = from_checkpoint(ck, a.init);
    run.init_path = a.init;
    fmt::print(stderr, "foos train: starting from the networks of {}\n", a.init);
  }
  if (run.out.empty()) throw std::runtime_error("--out DIR is required");
#ifndef FOOS_HAVE_VIEW
  if (a.record_every > 0)
    throw std::runtime_error("--record-every: this foos was built without view/ (Embree)");
#endif
  PolicySpec os = resolve_setup(cfg).opponent;
  os.load_checkpoint("--opponent");
  if (os.loaded) run.opponent = *os.loaded;
  return run;
}

// The run's files: config.json and table.json (rewritten), progress.csv (continued after
// the resumed checkpoint's rows) and the checkpoint rotation.
struct Outputs {
  std::FILE* csv = nullptr;
  std::unique_ptr<CheckpointRotation> rotation;
  ~Outputs() {
    if (csv) std::fclose(csv);
  }
};

void open_outputs(const Run& run, const Trainer& tr, Outputs& o) {
  fs::create_directories(run.out);
  write_text_atomic((fs::path(run.out) / "config.json").string(),
                    train_config_to_json(run.cfg) + "\n");
  write_text_atomic((fs::path(run.out) / "table.json").string(),
                    config_to_json(tr.env_config()) + "\n");
  const std::string csv = (fs::path(run.out) / "progress.csv").string();
  if (run.resume && fs::exists(csv))
    truncate_csv(csv, run.resume->rollouts);
  else
    std::ofstream(csv, std::ios::trunc) << kProgressCsvHeader;
  o.csv = std::fopen(csv.c_str(), "a");
  if (!o.csv) throw std::runtime_error(fmt::format("{}: cannot open for writing", csv));
  if (run.cfg.checkpoint_every_rollouts > 0)
    o.rotation = std::make_unique<CheckpointRotation>((fs::path(run.out) / "checkpoints").string(),
                                                      run.cfg.checkpoint_keep);
}

// The live progress line: every 0.25 s on a terminal (rewritten in place), every 5 s to a
// file or pipe.
class ProgressLine {
 public:
  ProgressLine(bool quiet, int64_t start_samples)
      : quiet_(quiet), tty_(isatty(fileno(stderr))), start_samples_(start_samples) {}
  void update(const RolloutReport& r, const TrainConfig& cfg, Role role, bool last) {
    const auto now = Clock::now();
    if (quiet_ || (seconds_since(last_print_) < (tty_ ? 0.25 : 5.0) && !last)) return;
    last_print_ = now;
    const double el = seconds_since(start_);
    const double sps = el > 0 ? (r.samples - start_samples_) / el : 0;
    const bool any = r.episodes.episodes > 0;
    const std::string line = fmt::format(
        "samples {}/{} ({:.1f}%) | {:.0f} samples/s | return {} | goal rate {} | ETA {}", r.samples,
        cfg.samples, 100.0 * r.samples / cfg.samples, sps,
        any ? fmt::format("{:.3f}", r.episodes.mean_return(role)) : "-",
        any ? fmt::format("{:.1f}%", 100.0 * r.episodes.goal_rate()) : "-",
        hms(sps > 0 ? (cfg.samples - r.samples) / sps : NAN));
    if (tty_)
      fmt::print(stderr, "\r{:<100}", line);
    else
      fmt::print(stderr, "{}\n", line);
  }
  void close() const {
    if (tty_ && !quiet_) fmt::print(stderr, "\n");
  }
  double elapsed() const { return seconds_since(start_); }

 private:
  bool quiet_, tty_;
  int64_t start_samples_;
  Clock::time_point start_ = Clock::now(), last_print_ = Clock::now() - std::chrono::hours(1);
};

// Rollouts until the sample budget or Ctrl-C: a progress.csv row each, a checkpoint every
// checkpoint_every_rollouts, a replay every --record-every.
void train_loop(Trainer& tr, const Run& run, const TrainArgs& a, Outputs& o, ProgressLine& line) {
  const TrainConfig& cfg = run.cfg;
  g_stop.store(false);
  std::signal(SIGINT, on_sigint);
  while (!tr.done() && !g_stop.load()) {
    const RolloutReport r = tr.train_rollout();
    std::fputs(progress_csv_row(r, tr.role()).c_str(), o.csv);
    std::fflush(o.csv);
    if (o.rotation && r.rollouts % cfg.checkpoint_every_rollouts == 0)
      o.rotation->save(tr.checkpoint(), std::isfinite(r.ep_rew_mean)
                                            ? std::optional<double>(r.ep_rew_mean)
                                            : std::nullopt);
#ifdef FOOS_HAVE_VIEW
    if (a.record_every > 0 && r.rollouts % a.record_every == 0)
      save_rollout_replay(tr, run.opponent, run.out, r.rollouts, a.record_envs);
#else
    (void)a;
#endif
    line.update(r, cfg, tr.role(), tr.done());
  }
  std::signal(SIGINT, SIG_DFL);
}

// The run's outputs are all saved by now: a report that cannot be built is a warning.
void write_report(const std::string& dir) {
#ifdef FOOS_HAVE_VIEW
  try {
    fmt::print(stderr, "foos train: wrote {}\n", write_run_report(dir));
  } catch (const std::exception& e) {
    fmt::print(stderr, "foos train: warning: no report: {} (foos report {} retries)\n", e.what(),
               dir);
  }
#else
  (void)dir;
#endif
}

void write_evaluation(const TrainConfig& cfg, const Agent& agent, int episodes,
                      const std::string& dir) {
  const nlohmann::json j = evaluate_run(
      cfg, agent, episodes, [](const std::string& l) { fmt::print(stderr, "  {}\n", l); });
  write_text_atomic((fs::path(dir) / "eval.json").string(), j.dump(2) + "\n");
}

// The final checkpoint (also after Ctrl-C), the evaluation and the report.
void finish_run(const Trainer& tr, const Run& run, const TrainArgs& a, double elapsed) {
  const std::string final_path = (fs::path(run.out) / "agent.ckpt").string();
  save_agent_checkpoint(tr.checkpoint(), final_path);
  fmt::print(stderr, "foos train: {} after {} samples ({} rollouts) in {:.1f} s; wrote {}\n",
             g_stop.load() ? "stopped by Ctrl-C" : "done", tr.agent().samples, tr.agent().rollouts,
             elapsed, final_path);
  if (const ObsHistograms* h = tr.obs_histograms()) {  // record_obs_histograms
    const std::string hp = (fs::path(run.out) / "obs_histograms.json").string();
    nlohmann::json j = h->to_json();
    j["channels"] = tr.agent().spec().channels;
    j["samples"] = tr.agent().samples;
    write_text_atomic(hp, j.dump() + "\n");
    fmt::print(stderr, "foos train: wrote {}\n", hp);
  }
  if (a.eval_episodes > 0) {
    fmt::print(stderr, "foos train: evaluating over {} episodes per opponent\n", a.eval_episodes);
    write_evaluation(run.cfg, tr.agent(), a.eval_episodes, run.out);
  }
  write_report(run.out);
}

// --eval-only: the evaluation (none for --eval-episodes 0) and the report of a finished run,
// the files its foos train writes after the final checkpoint.
void evaluate_only(const TrainArgs& a) {
  if (a.resume.empty())
    throw std::runtime_error("--eval-only needs --resume DIR (the run to evaluate)");
  const TrainConfig cfg = load_run_train_config((fs::path(a.resume) / "config.json").string());
  const std::string ck = (fs::path(a.resume) / "agent.ckpt").string();
  const Agent agent = from_checkpoint(load_agent_checkpoint(ck), ck);
  if (a.eval_episodes > 0) {
    fmt::print(stderr, "foos train: evaluating {} over {} episodes per opponent\n", ck,
               a.eval_episodes);
    write_evaluation(cfg, agent, a.eval_episodes, a.resume);
  }
  write_report(a.resume);
}

void run_train(const TrainArgs& a, const CLI::App& cmd) {
  if (a.eval_only) return evaluate_only(a);
  const Run run = resolve_run(a, cmd);
  std::unique_ptr<Trainer> tr =
      run.resume ? std::make_unique<Trainer>(run.cfg, run.opponent, *run.resume)
                 : std::make_unique<Trainer>(run.cfg, run.opponent,
                                             run.demos ? &*run.demos : nullptr, run.init);
  Outputs outputs;
  open_outputs(run, *tr, outputs);
  if (!run.init_path.empty())  // a fine-tune: where it started
    write_text_atomic(
        (fs::path(run.out) / "init.json").string(),
        nlohmann::json{{"file", run.init_path}, {"sha256", sha256_file_hex(run.init_path)}}.dump(
            2) +
            "\n");
  if (const auto& p = tr->pretrain_report()) {
    nlohmann::json j = {{"file", run.cfg.pretrain},  {"sha256", sha256_file_hex(run.cfg.pretrain)},
                        {"episodes", p->episodes},   {"steps", p->steps},
                        {"epochs", p->epochs},       {"first_nll", p->first_nll},
                        {"final_nll", p->final_nll}, {"final_value_loss", p->final_value_loss},
                        {"accuracy", p->accuracy},   {"wall_s", p->wall_s}};
    write_text_atomic((fs::path(run.out) / "pretrain.json").string(), j.dump(2) + "\n");
    fmt::print(stderr,
               "foos train: behaviour cloning: {} epochs over {} steps in {:.1f} s, negative "
               "log-likelihood {:.3f} -> {:.3f}, {:.1f} % of the demonstrated actions reproduced\n",
               p->epochs, p->steps, p->wall_s, p->first_nll, p->final_nll, 100 * p->accuracy);
  }
  ProgressLine line(a.quiet, tr->agent().samples);
  train_loop(*tr, run, a, outputs, line);
  line.close();
  finish_run(*tr, run, a, line.elapsed());
}

Registrar reg("", [](CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* c =
      app.add_subcommand("train", "Train a striker or goalkeeper with PPO (docs/training.md)");
  CLI::Option* role = c->add_option("--role", a->role, "The rod trained: striker or goalkeeper")
                          ->check(CLI::IsMember({"striker", "goalkeeper"}));
  c->add_option("--task", a->role, "The old name of --role (read as --role, with a notice)")
      ->check(CLI::IsMember({"striker", "goalkeeper"}))
      ->excludes(role)
      ->group("");  // hidden from --help
  c->add_option(
      "--opponent", a->opponent,
      "none (empty goal), idle, random, tracker, a mixture such as tracker+random (one per "
      "environment in turn), or an agent checkpoint played frozen; default: none for "
      "the striker, tracker for the goalkeeper");
  add_preset_and_config(c, a->preset, "paper or throughput", a->config,
                        "Training config JSON applied over the preset (docs/training.md)",
                        {"paper", "throughput"});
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
  c->add_option("--init", a->init,
                "Start from this agent checkpoint's networks and normalisers instead of fresh ones "
                "(a fine-tune; its sample count restarts at 0; cloned on --pretrain first when "
                "given)");
  c->add_option(
      "--pretrain", a->pretrain,
      "Behaviour-clone the agent (fresh, or --init's) on these demonstrations (foos plan --demos) "
      "before PPO");
  c->add_option("--eval-episodes", a->eval_episodes,
                "After training, evaluate the agent and the scripted tracker over N episodes per "
                "opponent (DIR/eval.json)")
      ->check(CLI::NonNegativeNumber);
  c->add_flag("--eval-only", a->eval_only,
              "Only evaluate the run given by --resume DIR over --eval-episodes N (0: none) and "
              "write its report.html");
  c->callback([a, c] { run_train(*a, *c); });
});

}  // namespace

}  // namespace foos::cli
