// foos plan: the open-loop search over the striker's action sequences (rl/search/planner.h), from a
// sample of training spawns or one given ball start, against a scripted or checkpoint
// goalkeeper. Prints the fraction of spawns solved and the steps to goal per spawn class;
// writes a JSON summary (--json), demonstrations for foos train --pretrain (--demos) and
// replays of the solved spawns (--record DIR).
#include <fmt/core.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "cli/parse.h"
#include "cli/progress.h"
#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/stats.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/file_io.h"
#include "rl/search/demonstrations.h"
#include "rl/search/plan_summary.h"
#include "rl/search/planner.h"
#include "rl/train/plan_setup.h"
#include "rl/train/trainer.h"
#ifdef FOOS_HAVE_VIEW
#include "rl/agents/episode_runner.h"
#include "view/replay.h"
#endif

namespace foos::cli {

namespace {

namespace fs = std::filesystem;

struct PlanArgs {
  std::string preset = "throughput", config, opponent = "none", action_space, ball;
  int spawns = 300;
  uint64_t seed = 1;
  PlanConfig plan;
  std::string json, demos, record, prior;
  int record_spawns = 8;
  bool quiet = false;
};

std::string command_line(const CLI::App& cmd) {
  std::string s = "foos plan";
  for (const std::string& a : cmd.remaining()) s += " " + a;
  return s;
}

#ifdef FOOS_HAVE_VIEW
// One replay per solved spawn: the plan played from its spawn, to the end of the episode.
void record_plans(const EnvConfig& cfg, const std::vector<SpawnPlan>& plans,
                  const OpponentFactory& opponent, const std::string& opponent_name,
                  const std::string& dir, int count) {
  fs::create_directories(dir);
  int written = 0;
  for (size_t i = 0; i < plans.size() && written < count; ++i) {
    if (!plans[i].solved) continue;
    BatchEnv env(cfg, 1, 0, 1);
    env.set_ball_start(plans[i].start);
    SequencePolicy me(cfg.action_space, cfg.action_bins);
    std::vector<ActionSequence> seq = {plans[i].best};
    me.set_sequences(&seq);
    std::unique_ptr<Policy> them = opponent ? opponent() : nullptr;
    RunnerOptions opt;
    opt.final_snapshots = true;
    opt.episodes_per_env = 1;
    EpisodeRunner runner(
        env, {Match(0, 1).set(Role::striker, &me).set(Role::goalkeeper, them.get())}, opt);
    runner.reset();
    ReplayRecorder rec(env, {0}, 1, "plan", opponent_name, 0);
    rec.record(env);
    for (int t = 0; t <= cfg.table.max_episode_steps() && !rec.done(); ++t) {
      runner.play_step();
      rec.record(env, runner.final_snapshots());
    }
    save_replay((fs::path(dir) / fmt::format("spawn-{:04}.foosreplay", i)).string(), rec.replay());
    ++written;
  }
}
#endif

// The spawns to search from: the given ball start, or a sample of training spawns.
std::vector<BallStart> plan_starts(const PlanArgs& a, const EnvConfig& cfg) {
  std::vector<BallStart> starts;
  if (!a.ball.empty()) {
    const std::vector<float> v = parse_floats(a.ball, 6, "--ball");
    starts.push_back(BallStart{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}});
  } else {
    starts = sample_spawns(cfg, a.spawns, a.seed);
  }
  return starts;
}

// The summary as a table on stdout, one row per spawn class and one for all.
void print_summary(const EnvConfig& cfg, const PlanConfig& pc, const std::string& opponent_name,
                   double wall, size_t spawns, const PlanSummary& sum) {
  fmt::print("foos plan: {} spawns against {} ({}), population {}, horizon {} steps, {:.1f} s\n",
             spawns, opponent_name, action_space_name(cfg.action_space), pc.population, pc.horizon,
             wall);
  fmt::print("{:<14} {:>7} {:>8} {:>9} {:>13} {:>10} {:>12}\n", "class", "spawns", "solved",
             "fraction", "95 % interval", "steps p50", "steps p90");
  auto row = [&](const std::string& name, const ClassStats& c) {
    double lo = 0, hi = 0;
    wilson_interval(c.solved, c.spawns, &lo, &hi);
    fmt::print("{:<14} {:>7} {:>8} {:>8.1f}% {:>5.1f}-{:>5.1f}% {:>10} {:>12}\n", name, c.spawns,
               c.solved, 100.0 * c.solved / std::max(1, c.spawns), 100 * lo, 100 * hi,
               percentile(c.steps, 0.5), percentile(c.steps, 0.9));
  };
  for (const auto& [c, s] : sum.by_class) row(spawn_class_name(cfg.table, c), s);
  row("all", sum.all);
}

// --demos: the solved plans replayed into demonstrations.
void write_demonstrations(const std::string& path, const CLI::App& cmd, const EnvConfig& cfg,
                          const std::vector<SpawnPlan>& plans, const OpponentFactory& opponent,
                          const std::string& opponent_name) {
  int lost = 0;
  Demonstrations d = record_demonstrations(cfg, plans, opponent, opponent_name, &lost);
  d.created_by = command_line(cmd);
  save_demonstrations(path, d);
  fmt::print(
      "demonstrations: {} episodes, {} steps -> {}{}\n", d.episodes.size(), d.total_steps(), path,
      lost ? fmt::format(" ({} plans did not replay to their goal and were left out)", lost) : "");
}

int run_plan(const PlanArgs& a, const CLI::App& cmd) {
  TrainConfig base = train_preset(a.preset);
  if (!a.config.empty()) base = load_train_config(a.config, base);
  const PlanSetup setup = plan_setup(base, cmd.count("--opponent") ? a.opponent : std::string(),
                                     a.action_space, a.seed, "--opponent");
  const EnvConfig& cfg = setup.env;
  const OpponentFactory opponent = setup.factory();
  const std::string& opponent_name = setup.opponent_name;

  const std::vector<BallStart> starts = plan_starts(a, cfg);
  PlanConfig pc = a.plan;
  pc.seed = a.seed;
  if (a.prior.empty() && (cmd.count("--prior-probability") || cmd.count("--change-cost")))
    throw std::invalid_argument("--prior-probability and --change-cost need --prior AGENT");
  if (!a.prior.empty() && !a.ball.empty())
    throw std::invalid_argument("--prior: search from the training spawns (leave out --ball)");
  if (!a.prior.empty() && (a.plan.simplify || a.plan.goals_kept != 1))
    throw std::invalid_argument(
        "--prior keeps one goal per spawn, the smallest change to the agent's play: leave out "
        "--simplify and --demos-per-spawn");
  PlanProgress progress(a.quiet, starts.size());
  const auto report = [&](int i, const SpawnPlan& p) { progress.report(i, p); };
  // --prior: from the agent's own deterministic play from the same spawns
  const PlanOutcome o =
      a.prior.empty() ? search_spawns(setup, starts, pc, report)
                      : search_from_prior(setup, a.prior, a.spawns, a.seed, pc, "--prior", report);
  const std::vector<SpawnPlan>& plans = o.plans;
  if (!a.prior.empty()) {
    const nlohmann::json& p = o.summary["prior"];
    fmt::print("prior: {} scores by itself from {} of {} spawns within {} steps{}\n", a.prior,
               p["scored"].get<int>(), a.spawns, pc.horizon,
               p["not_reproduced"].get<int>()
                   ? fmt::format(" ({} of them did not replay the same way in the search: a table "
                                 "or goalkeeper that is not deterministic)",
                                 p["not_reproduced"].get<int>())
                   : "");
    fmt::print(
        "prior: its play kept in {} spawns, changed in {} ({:.1f} changed entries each on "
        "average), no goal found in {}\n",
        p["kept"].get<int>(), p["changed"].get<int>(), p["mean_changes"].get<double>(),
        int(plans.size()) - p["kept"].get<int>() - p["changed"].get<int>());
  }
  print_summary(cfg, pc, opponent_name, o.wall_s, plans.size(), summarise(plans));
  if (!a.json.empty()) write_text_atomic(a.json, o.summary.dump(2) + "\n");
  if (!a.demos.empty()) write_demonstrations(a.demos, cmd, cfg, plans, opponent, opponent_name);
  if (!a.record.empty()) {
#ifdef FOOS_HAVE_VIEW
    record_plans(cfg, plans, opponent, opponent_name, a.record, a.record_spawns);
    fmt::print("replays: {}/spawn-NNNN.foosreplay (foos render)\n", a.record);
#else
    throw std::invalid_argument("--record: this build has no replay support (view/)");
#endif
  }
  return 0;
}

Registrar reg("", [](CLI::App& app) {
  auto a = std::make_shared<PlanArgs>();
  CLI::App* c = app.add_subcommand(
      "plan",
      "Open-loop search (cross-entropy method) for scoring striker action sequences: the "
      "ceiling for learned strikers, and demonstrations for foos train --pretrain");
  add_preset_and_config(c, a->preset, "Training preset whose table and action space to use",
                        a->config,
                        "Training config JSON (docs/training.md: table, action_space, channels)");
  c->add_option("--opponent", a->opponent,
                "Goalkeeper: none (empty goal), idle, tracker, or an agent checkpoint (played "
                "deterministically)")
      ->capture_default_str();
  c->add_option("--action-space", a->action_space, "multi_discrete or continuous")
      ->check(CLI::IsMember({"multi_discrete", "continuous"}));
  c->add_option("--spawns", a->spawns, "Training spawns to search from (environments 0..N-1)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  c->add_option("--seed", a->seed, "Seed of the spawns and of the search")->capture_default_str();
  c->add_option("--ball", a->ball, "Search from this ball state instead: x,y,z,vx,vy,vz");
  c->add_option("--population", a->plan.population, "Sequences per iteration")
      ->check(CLI::Range(2, 1 << 20))
      ->capture_default_str();
  c->add_option("--horizon", a->plan.horizon, "Control steps per sequence")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  c->add_option("--iterations", a->plan.iterations, "CEM iterations at most")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  c->add_option("--demos-per-spawn", a->plan.goals_kept,
                "Distinct scoring sequences per spawn --demos writes (the fastest)")
      ->check(CLI::Range(1, 1 << 20))
      ->capture_default_str();
  c->add_flag("--simplify", a->plan.simplify,
              "Reduce every kept scoring sequence to the actions its goal needs (the others "
              "hold the rod still), so that a clone can fit them");
  c->add_option("--prior", a->prior,
                "Search from what this striker checkpoint plays (deterministically) from each "
                "spawn: the smallest change to its play that scores, as demonstrations that "
                "agree with it wherever it already scores (docs/training.md)");
  c->add_option("--prior-probability", a->plan.prior_probability,
                "With --prior: the first distribution's weight on each of the agent's entries, "
                "in (0, 1)")
      ->check(CLI::Validator(
          [](const std::string& v) -> std::string {
            double x = 0;
            if (!CLI::detail::lexical_cast(v, x)) return "'" + v + "' is not a number";
            return x > 0 && x < 1 ? "" : "must be in (0, 1)";
          },
          "(0, 1)"))
      ->capture_default_str();
  c->add_option("--change-cost", a->plan.change_cost,
                "With --prior: a goal's score lost per changed entry (a step's bin on one axis; "
                "a goal scores 10 - 0.01 * steps)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c->add_option("--threads", a->plan.threads, "Threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  c->add_option("--json", a->json, "Write the summary (per class and per spawn) as JSON");
  c->add_option("--demos", a->demos,
                "Write the solved spawns' (observation, action) steps for foos train --pretrain");
  c->add_option("--record", a->record, "Write replays of the first solved spawns into this folder");
  c->add_option("--record-spawns", a->record_spawns, "Solved spawns --record writes")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  c->add_flag("--quiet", a->quiet, "No progress line");
  c->callback([a, c] { run_plan(*a, *c); });
});

}  // namespace

}  // namespace foos::cli
