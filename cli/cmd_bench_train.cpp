// foos bench train: end-to-end training throughput (simulation, inference and PPO updates)
// for both presets on the striker task, and the split of the time between the three.
#include <fmt/core.h>

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/command.h"
#include "rl/train/trainer.h"

namespace foos::cli {

namespace {

using Clock = std::chrono::steady_clock;

struct BenchTrainArgs {
  int threads = 2;
  double seconds = 10.0;  // per preset, after one warm-up rollout
  std::vector<std::string> presets = {"paper", "throughput"};
  bool json = false;
};

void run_bench_train(const BenchTrainArgs& a) {
  for (const std::string& name : a.presets) {
    TrainConfig cfg = train_preset(name);
    cfg.threads = a.threads;
    cfg.samples = int64_t(1) << 40;
    cfg.seed = 1;
    Trainer tr(cfg, std::nullopt);
    tr.train_rollout();  // warm-up: first-touch of the buffers
    double sim = 0, inf = 0, upd = 0;
    int64_t samples = 0;
    const auto t0 = Clock::now();
    double wall = 0;
    int rollouts = 0;
    while (wall < a.seconds || rollouts < 2) {
      const RolloutReport r = tr.train_rollout();
      sim += r.sim_s, inf += r.inference_s, upd += r.update_s;
      samples += r.rollout_samples;
      ++rollouts;
      wall = std::chrono::duration<double>(Clock::now() - t0).count();
    }
    const double sps = samples / wall;
    const double tot = sim + inf + upd;
    nlohmann::json j;
    j["bench"] = "train";
    j["preset"] = name;
    j["threads"] = a.threads;
    j["num_envs"] = cfg.num_envs;
    j["rollout_transitions"] = cfg.rollout_transitions();
    j["minibatch_size"] = cfg.minibatch_size;
    j["n_epochs"] = cfg.n_epochs;
    j["rollouts"] = rollouts;
    j["samples"] = samples;
    j["wall_s"] = wall;
    j["samples_per_s"] = sps;
    j["sim_fraction"] = sim / tot;
    j["inference_fraction"] = inf / tot;
    j["update_fraction"] = upd / tot;
    j["seconds_for_2160000_samples"] = 2160000.0 / sps;
    if (a.json)
      fmt::print("{}\n", j.dump());
    else
      fmt::print(
          "{:<10} {:>10.0f} samples/s | sim {:4.1f}% inference {:4.1f}% update {:4.1f}% | 2.16M "
          "samples in {:.1f} s\n",
          name, sps, 100 * sim / tot, 100 * inf / tot, 100 * upd / tot, 2160000.0 / sps);
    std::fflush(stdout);
  }
}

Registrar reg("bench", [](CLI::App& bench) {
  auto a = std::make_shared<BenchTrainArgs>();
  CLI::App* c = bench.add_subcommand(
      "train", "End-to-end training throughput of the presets and its time split");
  c->add_option("--threads", a->threads, "Threads")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  c->add_option("--seconds", a->seconds, "Seconds measured per preset")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c->add_option("--preset", a->presets, "Presets to measure")
      ->check(CLI::IsMember({"paper", "throughput"}));
  c->add_flag("--json", a->json, "One JSON line per preset");
  c->callback([a] { run_bench_train(*a); });
});

}  // namespace

}  // namespace foos::cli
