// foos bench sim: environment steps per second of the batched simulator, optionally next to
// an equivalent MuJoCo model of the same table stepped in the same run (bench/mujoco_peer.*).
#include <fmt/core.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <vector>

#include "bench/median_rate.h"
#include "bench/mujoco_peer.h"
#include "cli/command.h"
#include "engine/env.h"
#include "engine/scripted_policy.h"
#include "kernels/lanes.h"

namespace foos::cli {

namespace {

struct BenchSimArgs {
  int envs = 16384;
  int threads = 2;
  double seconds = 3.0;
  bool sweep = false;
  bool json = false;
  bool vs_mujoco = false;
  int repeats = 5;
  std::string task = "game";
  std::string config;
};

// Steps the batch with random actions for both rods (new commands every step, as training
// does) for about `seconds`, split into `repeats` timed windows; returns the median rate.
double measure_foos(const EnvConfig& cfg, int envs, int threads, double seconds, int repeats,
                    int* chunk_lanes) {
  BatchEnv env(cfg, envs, 7, threads);
  *chunk_lanes = env.chunk_lanes();
  std::vector<float> obs_s(size_t(envs) * env.obs_dim(Role::striker)),
      obs_g(size_t(envs) * env.obs_dim(Role::goalkeeper));
  std::vector<float> rew_s(envs), rew_g(envs), fin_s(obs_s.size()), fin_g(obs_g.size());
  std::vector<uint8_t> term(envs), trunc(envs), ev(envs);
  StepOutputs out;
  out.obs[int(Role::striker)] = obs_s.data();
  out.obs[int(Role::goalkeeper)] = obs_g.data();
  out.reward[int(Role::striker)] = rew_s.data();
  out.reward[int(Role::goalkeeper)] = rew_g.data();
  out.final_obs[int(Role::striker)] = fin_s.data();
  out.final_obs[int(Role::goalkeeper)] = fin_g.data();
  out.terminated = term.data();
  out.truncated = trunc.data();
  out.events = ev.data();
  // Commands are precomputed per step (a policy's cost is not the simulator's).
  const int kCommandSets = 8;
  std::vector<std::vector<float>> cmds(kCommandSets * 2);
  for (int k = 0; k < kCommandSets; ++k) {
    env.step(out);
    for (int r = 0; r < 2; ++r) {
      cmds[2 * k + r].resize(size_t(envs) * 2);
      scripted_commands(ScriptedKind::random, Role(r), env, 0, envs, 11, cmds[2 * k + r].data());
    }
  }
  auto run = [&](long steps) {
    for (long s = 0; s < steps; ++s) {
      int k = int(s % kCommandSets);
      env.set_commands(Role::goalkeeper, 0, envs, cmds[2 * k].data());
      env.set_commands(Role::striker, 0, envs, cmds[2 * k + 1].data());
      env.step(out);
    }
  };
  return bench::median_rate(run, envs, seconds, repeats);
}

void report(const BenchSimArgs& a, int envs, int threads, int chunk_lanes, double rate,
            double mj_rate) {
  if (a.json) {
    nlohmann::json j{{"envs", envs},
                     {"threads", threads},
                     {"env_steps_per_s", rate},
                     {"ns_per_step", 1e9 / rate},
                     {"chunk_lanes", chunk_lanes},
                     {"simd", lanes::kSimdName}};
    if (mj_rate > 0) {
      j["mujoco_env_steps_per_s"] = mj_rate;
      j["ratio"] = rate / mj_rate;
    }
    fmt::print("{}\n", j.dump());
  } else {
    fmt::print("envs {:>6}  threads {}  {:>12.0f} env steps/s  {:>8.1f} ns/step", envs, threads,
               rate, 1e9 / rate);
    if (mj_rate > 0)
      fmt::print("  | MuJoCo {:>10.0f} env steps/s  ratio {:>7.1f}x", mj_rate, rate / mj_rate);
    fmt::print("\n");
  }
  std::fflush(stdout);
}

int run_bench_sim(const BenchSimArgs& a) {
  EnvConfig cfg = a.config.empty() ? EnvConfig{} : load_config(a.config);
  cfg.task = task_from_name(a.task);
  std::vector<int> env_list{a.envs}, thread_list{a.threads};
  if (a.sweep) env_list = {1, 64, 1024, 4096, 16384}, thread_list = {1, 2};
  if (!a.json)
    fmt::print(
        "foos bench sim: task {}, {} sub-steps of {:.3f} ms per 1/{} s step, median of {} "
        "windows; {} chunks of {} environments ({} below that many)\n",
        a.task, cfg.table.substeps, 1e3 * cfg.table.substep_dt(), cfg.table.control_hz, a.repeats,
        lanes::kSimdName, lanes::kLanes, lanes::kNarrowLanes);
  for (int t : thread_list)
    for (int e : env_list) {
      int chunk_lanes = 0;
      double rate = measure_foos(cfg, e, t, a.seconds, a.repeats, &chunk_lanes);
      double mj = 0;
      if (a.vs_mujoco) {
        if (!bench::mujoco_available())
          throw std::runtime_error(
              "--vs-mujoco: this build has no MuJoCo (install libmujoco-dev and rebuild)");
        // MuJoCo is ~1000x slower per step: measure it on fewer environments (its cost is
        // linear in them: one mjData each) for the same wall time.
        mj = bench::mujoco_env_steps_per_s(cfg, std::min(e, 256 * t), t, a.seconds, a.repeats);
      }
      report(a, e, t, chunk_lanes, rate, mj);
    }
  return 0;
}

Registrar reg("bench", [](CLI::App& bench) {
  auto a = std::make_shared<BenchSimArgs>();
  CLI::App* c = bench.add_subcommand("sim", "Environment steps per second of the simulator");
  c->add_option("--envs", a->envs, "Environments")
      ->check(CLI::Range(1, 1 << 22))
      ->capture_default_str();
  c->add_option("--threads", a->threads, "Threads")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  c->add_option("--seconds", a->seconds, "Measuring time per configuration")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  c->add_option("--repeats", a->repeats, "Timed windows per configuration (the median is reported)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  c->add_option("--task", a->task, "striker or game (both rods)")
      ->check(CLI::IsMember({"striker", "game"}))
      ->capture_default_str();
  c->add_option("--config", a->config, "Table config JSON");
  c->add_flag("--sweep", a->sweep, "envs in {1, 64, 1024, 4096, 16384} x threads in {1, 2}");
  c->add_flag("--json", a->json, "One JSON line per measurement");
  c->add_flag("--vs-mujoco", a->vs_mujoco,
              "Also step the equivalent MuJoCo model (bench/table.xml) and print the ratio");
  c->callback([a] { run_bench_sim(*a); });
});

}  // namespace

}  // namespace foos::cli
