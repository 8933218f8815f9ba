// foos sim: run scripted policies on the batched simulator and print a JSON summary.
#include <fmt/core.h>
#include <fmt/os.h>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "cli/command.h"
#include "engine/env.h"
#include "engine/scripted_policy.h"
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

std::vector<float> parse_floats(const std::string& text, size_t n, const std::string& option) {
  std::vector<float> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stof(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw std::invalid_argument(fmt::format("{}: '{}' is not a number", option, item));
    }
  }
  if (v.size() != n)
    throw std::invalid_argument(
        fmt::format("{}: expected {} comma-separated numbers, got {}", option, n, v.size()));
  return v;
}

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

int run_sim(const SimArgs& a) {
  EnvConfig cfg = a.config.empty() ? EnvConfig{} : load_config(a.config);
  cfg.task = task_from_name(a.task);
  ScriptedKind striker = scripted_kind_from_name(a.striker);
  bool keeper_present = a.goalkeeper != "none";
  if (cfg.task == Task::game && !keeper_present)
    throw std::invalid_argument(
        "--task game needs a goalkeeper policy (idle, random or tracker), not none");
  cfg.goalkeeper_present = keeper_present;
  ScriptedKind keeper = keeper_present ? scripted_kind_from_name(a.goalkeeper) : ScriptedKind::idle;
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
  std::vector<float> rew(E);
  std::vector<uint8_t> term(E), trunc(E), events(E);
  std::vector<EnvSnapshot> finals(E);
  StepOutputs out;
  out.reward[int(Role::striker)] = rew.data();
  out.terminated = term.data();
  out.truncated = trunc.data();
  out.events = events.data();
  std::FILE* trace = nullptr;
  if (a.trace_env >= 0) {
    trace = std::fopen(a.trace_out.c_str(), "w");
    if (!trace)
      throw std::invalid_argument(
          fmt::format("--trace-out {}: cannot open for writing", a.trace_out));
    trace_header(trace);
    trace_row(trace, 0, env.snapshot(a.trace_env));
    out.final_snapshots = finals.data();
  }
#ifdef FOOS_HAVE_VIEW
  std::unique_ptr<ReplayRecorder> recorder;
  if (!a.record.empty()) {
    std::vector<int> ids;
    for (int i = 0; i < std::min(a.record_envs, E); ++i) ids.push_back(i);
    recorder = std::make_unique<ReplayRecorder>(env, ids, a.record_episodes, a.striker,
                                                a.goalkeeper, a.seed);
    recorder->record(env);
    out.final_snapshots = finals.data();
  }
#else
  if (!a.record.empty())
    throw std::invalid_argument("--record: this build has no replay support (view/)");
#endif
  long episodes = 0, goals = 0, behind = 0, stopped = 0, timeouts = 0, ended_steps = 0;
  double striker_return = 0;
  std::vector<int> steps_in(E, 0);
  for (int t = 0; t < a.steps; ++t) {
    apply_scripted(striker, Role::striker, env, a.seed);
    if (keeper_present) apply_scripted(keeper, Role::goalkeeper, env, a.seed);
    env.step(out);
    for (int i = 0; i < E; ++i) {
      striker_return += rew[i];
      steps_in[i] += 1;
      if (term[i] || trunc[i]) {
        episodes += 1;
        goals += (events[i] & kEventGoal) != 0;
        behind += (events[i] & kEventBehindStriker) != 0;
        stopped += (events[i] & kEventStopped) != 0;
        timeouts += (events[i] & kEventTimeout) != 0;
        ended_steps += steps_in[i];
        steps_in[i] = 0;
      }
    }
#ifdef FOOS_HAVE_VIEW
    if (recorder && !recorder->done()) recorder->record(env, finals.data());
#endif
    if (trace) {
      if (term[a.trace_env] || trunc[a.trace_env])
        trace_row(trace, t + 1, finals[a.trace_env]);
      else
        trace_row(trace, t + 1, env.snapshot(a.trace_env));
    }
  }
  if (trace) std::fclose(trace);
#ifdef FOOS_HAVE_VIEW
  if (recorder) save_replay(a.record, recorder->replay());
#endif
  nlohmann::json j;
  j["task"] = a.task;
  j["striker"] = a.striker;
  j["goalkeeper"] = a.goalkeeper;
  j["envs"] = E;
  j["steps"] = a.steps;
  j["seed"] = a.seed;
  j["episodes"] = episodes;
  j["goals"] = goals;
  j["behind_striker"] = behind;
  j["stopped"] = stopped;
  j["timeouts"] = timeouts;
  j["goal_rate"] = episodes ? double(goals) / double(episodes) : 0.0;
  j["mean_episode_steps"] = episodes ? double(ended_steps) / double(episodes) : 0.0;
  j["striker_reward_per_env_step"] = striker_return / (double(E) * a.steps);
  fmt::print("{}\n", j.dump());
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
  c->add_option("--striker", a->striker, "Striker policy: idle, random, tracker")
      ->capture_default_str();
  c->add_option("--goalkeeper", a->goalkeeper,
                "Goalkeeper policy: idle, random, tracker, none (empty goal)")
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
