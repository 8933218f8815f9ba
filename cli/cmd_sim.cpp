// foos sim: run scripted policies on the batched simulator and print a JSON summary.
#include <fmt/core.h>
#include <fmt/os.h>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "cli/command.h"
#include "cli/episode_json.h"
#include "cli/parse.h"
#include "engine/env.h"
#include "rl/agents/episode_runner.h"
#include "rl/agents/policy_spec.h"
#ifdef FOOS_HAVE_VIEW
#include "view/replay.h"
#endif

namespace foos::cli {

namespace {

struct SimArgs {
  int envs = 64;
  int threads = 0;
  int steps = 600;
  uint64_t seed = 1;
  std::string striker = "tracker";
  std::string goalkeeper = "none";
  std::string task = "striker";
  std::string config;
  int trace_env = -1;
  std::string trace_out;
  std::string ball;
  std::string record;
  int record_envs = 1;
  int record_episodes = 3;
};

void trace_header(std::FILE* f) {
  fmt::print(
      f,
      "step,episode,episode_step,time,ball_x,ball_y,ball_z,ball_vx,ball_vy,ball_vz,ball_wx,ball_wy,"
      "ball_wz,"
      "goalkeeper_lateral,goalkeeper_angle,goalkeeper_lateral_vel,goalkeeper_angular_vel,"
      "goalkeeper_cmd_lateral,goalkeeper_cmd_angular,"
      "striker_lateral,striker_angle,striker_lateral_vel,striker_angular_vel,striker_cmd_lateral,"
      "striker_cmd_angular,events\n");
}

void trace_row(std::FILE* f, long step, const EnvSnapshot& s) {
  fmt::print(f, "{},{},{},{:.6f}", step, s.episode, s.episode_step, s.time);
  for (int k = 0; k < 3; ++k) fmt::print(f, ",{:.9g}", s.ball_pos[k]);
  for (int k = 0; k < 3; ++k) fmt::print(f, ",{:.9g}", s.ball_vel[k]);
  for (int k = 0; k < 3; ++k) fmt::print(f, ",{:.9g}", s.ball_spin[k]);
  for (int r = 0; r < kNumRoles; ++r)
    fmt::print(f, ",{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}", s.rod_lateral[r], s.rod_angle[r],
               s.rod_lateral_vel[r], s.rod_angular_vel[r], s.command[r][0], s.command[r][1]);
  fmt::print(f, ",{}\n", s.events);
}

// The striker's and the goalkeeper's policies: scripted ones only, and a striker that plays.
void parse_scripted_specs(const SimArgs& a, PolicySpec specs[kNumRoles]) {
  for (const auto& [option, name, role] : {std::tuple{"--striker", a.striker, Role::striker},
                                           {"--goalkeeper", a.goalkeeper, Role::goalkeeper}}) {
    PolicySpec& s = specs[int(role)];
    s = parse_policy_spec(name);
    if (s.has_agent())
      throw std::invalid_argument(fmt::format(
          "{} {}: foos sim plays the scripted policies idle, random and tracker and their "
          "mixtures (none: an empty goal); checkpoints play in foos play",
          option, name));
    if (role == Role::striker && s.kind == PolicySpec::Kind::none)
      throw std::invalid_argument(
          "--striker none: the striker needs a policy (idle, random, tracker)");
  }
}

// --trace-out with its header and the state before the first step; null without --trace-env.
std::FILE* open_trace(const SimArgs& a, BatchEnv& env) {
  if (a.trace_env < 0) return nullptr;
  std::FILE* trace = std::fopen(a.trace_out.c_str(), "w");
  if (!trace)
    throw std::invalid_argument(
        fmt::format("--trace-out {}: cannot open for writing", a.trace_out));
  trace_header(trace);
  trace_row(trace, 0, env.snapshot(a.trace_env));
  return trace;
}

#ifdef FOOS_HAVE_VIEW
// --record: a recorder of the first --record-envs environments, from their first state.
std::unique_ptr<ReplayRecorder> start_recorder(const SimArgs& a, BatchEnv& env) {
  std::unique_ptr<ReplayRecorder> recorder;
  if (!a.record.empty()) {
    std::vector<int> ids;
    for (int i = 0; i < std::min(a.record_envs, a.envs); ++i) ids.push_back(i);
    recorder = std::make_unique<ReplayRecorder>(env, ids, a.record_episodes, a.striker,
                                                a.goalkeeper, a.seed);
    recorder->record(env);
  }
  return recorder;
}
#endif

// The JSON summary printed at the end.
nlohmann::json sim_summary(const SimArgs& a, const EpisodeRunner& runner) {
  const int E = a.envs;
  nlohmann::json j;
  j["task"] = a.task;
  j["striker"] = a.striker;
  j["goalkeeper"] = a.goalkeeper;
  j["envs"] = E;
  j["steps"] = a.steps;
  j["seed"] = a.seed;
  const EpisodeTally& t = runner.tally(0);
  put_episode_counts(j, t);
  j["goal_rate"] = t.episodes ? t.goal_rate() : 0.0;
  j["mean_episode_steps"] = t.episodes ? t.mean_episode_steps() : 0.0;
  j["striker_reward_per_env_step"] = runner.reward_sum(0, Role::striker) / (double(E) * a.steps);
  return j;
}

int run_sim(const SimArgs& a) {
  EnvConfig cfg = a.config.empty() ? EnvConfig{} : load_config(a.config);
  cfg.task = task_from_name(a.task);
  PolicySpec specs[kNumRoles];
  parse_scripted_specs(a, specs);
  std::unique_ptr<Policy> striker =
      make_policy(specs[int(Role::striker)], Role::striker, cfg, a.seed);
  std::unique_ptr<Policy> keeper =
      make_policy(specs[int(Role::goalkeeper)], Role::goalkeeper, cfg, a.seed);
  if (cfg.task == Task::game && !keeper)
    throw std::invalid_argument(
        "--task game needs a goalkeeper policy (idle, random or tracker), not none");
  cfg.goalkeeper_present = keeper != nullptr;
  if (a.trace_env >= a.envs)
    throw std::invalid_argument(
        fmt::format("--trace-env {} is outside --envs {}", a.trace_env, a.envs));
  if ((a.trace_env >= 0) != !a.trace_out.empty())
    throw std::invalid_argument("--trace-env and --trace-out go together");

  BatchEnv env(cfg, a.envs, a.seed, a.threads);
  if (!a.ball.empty()) {
    auto v = parse_floats(a.ball, 6, "--ball");
    BallStart b{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
    env.set_ball_start(b);
    env.reset(nullptr, nullptr);
  }
  const int E = a.envs;
  RunnerOptions ropt;
  ropt.final_snapshots = a.trace_env >= 0 || !a.record.empty();
  EpisodeRunner runner(
      env, {Match(0, E).set(Role::striker, striker.get()).set(Role::goalkeeper, keeper.get())},
      ropt);
  std::FILE* trace = open_trace(a, env);
#ifdef FOOS_HAVE_VIEW
  std::unique_ptr<ReplayRecorder> recorder = start_recorder(a, env);
#else
  if (!a.record.empty())
    throw std::invalid_argument("--record: this build has no replay support (view/)");
#endif
  for (int t = 0; t < a.steps; ++t) {
    runner.play_step();
#ifdef FOOS_HAVE_VIEW
    if (recorder && !recorder->done()) recorder->record(env, runner.final_snapshots());
#endif
    if (trace) {
      const int i = a.trace_env;
      if (runner.terminated()[i] || runner.truncated()[i])
        trace_row(trace, t + 1, runner.final_snapshots()[i]);
      else
        trace_row(trace, t + 1, env.snapshot(i));
    }
  }
  if (trace) std::fclose(trace);
#ifdef FOOS_HAVE_VIEW
  if (recorder) save_replay(a.record, recorder->replay());
#endif
  fmt::print("{}\n", sim_summary(a, runner).dump());
  return 0;
}

Registrar reg("", [](CLI::App& app) {
  auto a = std::make_shared<SimArgs>();
  CLI::App* c =
      app.add_subcommand("sim", "Run scripted policies on the simulator and print a JSON summary");
  c->add_option("--envs", a->envs, "Number of environments")
      ->check(CLI::Range(1, 1 << 22))
      ->capture_default_str();
  c->add_option("--threads", a->threads, "Threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  c->add_option("--steps", a->steps, "Control steps (1/60 s each) per environment")
      ->check(CLI::Range(0, 1 << 30))
      ->capture_default_str();
  c->add_option("--seed", a->seed, "Seed")->capture_default_str();
  c->add_option("--striker", a->striker,
                "Striker policy: idle, random, tracker, or a mixture such as tracker+random")
      ->capture_default_str();
  c->add_option("--goalkeeper", a->goalkeeper,
                "Goalkeeper policy: idle, random, tracker, a mixture, none (empty goal)")
      ->capture_default_str();
  c->add_option("--task", a->task, "striker (section 4) or game (section 5)")
      ->check(CLI::IsMember({"striker", "game"}))
      ->capture_default_str();
  c->add_option("--config", a->config, "Table config JSON (docs/config.md)");
  c->add_option("--trace-env", a->trace_env, "Environment whose full state is written per step");
  c->add_option("--trace-out", a->trace_out, "CSV file for --trace-env");
  c->add_option("--record", a->record,
                "Write a replay of the first --record-envs environments (foos render)");
  c->add_option("--record-envs", a->record_envs, "Environments recorded by --record")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  c->add_option("--record-episodes", a->record_episodes,
                "Episodes recorded per environment (0 = all steps)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  c->add_option("--ball", a->ball,
                "Start every episode from this ball state: x,y,z,vx,vy,vz (m, m/s)");
  c->callback([a] { run_sim(*a); });
});

}  // namespace

}  // namespace foos::cli
