// foos bench ppo: PPO update throughput (samples per second = buffer x epochs / time) for
// the paper's shapes, the achieved GFLOPS against this machine's Eigen GEMM peak measured
// in the same run, and the PyTorch peer (bench/ppo_torch.py) when torch imports under
// /usr/bin/python3.
#include <fmt/core.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "cli/command.h"
#include "engine/env.h"
#include "rl/train/ppo.h"

namespace foos::cli {

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

struct BenchPpoArgs {
  int threads = 2;
  int repeats = 3;
  bool json = false;
  bool no_torch = false;
  std::string python = "/usr/bin/python3";
};

struct Case {
  std::vector<int> layers;
  int minibatch, buffer, epochs;
};

// The instruction set Eigen's kernels were compiled for (its widest packet).
const char* eigen_simd() {
#if defined(EIGEN_VECTORIZE_AVX512)
  return "AVX-512";
#elif defined(EIGEN_VECTORIZE_AVX2)
  return "AVX2";
#elif defined(EIGEN_VECTORIZE_AVX)
  return "AVX";
#else
  return "SSE";
#endif
}

double secs(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Forward + backward FLOPs per sample per epoch of actor and critic: per layer 2 in out for
// the forward GEMM, 2 in out for dW and 2 in out for the input gradient (not for layer 0).
double flops_per_sample(int obs_dim, const std::vector<int>& layers, int head_out) {
  double f = 0;
  for (int out_last : {head_out, 1}) {
    std::vector<int> s = {obs_dim};
    s.insert(s.end(), layers.begin(), layers.end());
    s.push_back(out_last);
    for (size_t l = 0; l + 1 < s.size(); ++l) f += 2.0 * s[l] * s[l + 1] * (l == 0 ? 2 : 3);
  }
  return f;
}

// GFLOPS of Eigen float GEMM 128x128 times 128x4096 on `threads` threads (one independent
// product per thread, as the update runs actor and critic side by side).
double gemm_peak(int threads) {
  const int n = 128, B = 4096;
  std::vector<Eigen::MatrixXf> W(threads, Eigen::MatrixXf::Random(n, n)),
      X(threads, Eigen::MatrixXf::Random(n, B)), Y(threads, Eigen::MatrixXf(n, B));
  tbb::task_arena arena(threads);
  auto once = [&] {
    arena.execute([&] {
      if (threads == 1) {
        Y[0].noalias() = W[0] * X[0];
      } else {
        tbb::parallel_for(0, threads, [&](int t) { Y[t].noalias() = W[t] * X[t]; });
      }
    });
  };
  once();
  double best = 0;
  for (int r = 0; r < 5; ++r) {
    const auto t0 = Clock::now();
    const int reps = 20;
    for (int i = 0; i < reps; ++i) once();
    const double dt = secs(t0, Clock::now());
    best = std::max(best, 2.0 * n * n * B * reps * threads / dt / 1e9);
  }
  return best;
}

struct Measure {
  double samples_per_s, seconds;
};

Measure measure_update(int obs_dim, const Case& c, int threads, int repeats) {
  NetSpec spec;
  spec.obs_dim = obs_dim;
  spec.actor_layers = spec.critic_layers = c.layers;
  ActorCritic<float> net(spec);
  Rng rng(1);
  net.init(rng, true);
  Adam adam(net.num_params());
  const int N = c.buffer, K = spec.action_components();
  AlignedVector<float> obs(size_t(N) * obs_dim), logp(N), val(N), adv(N), ret(N);
  AlignedVector<int32_t> bins(size_t(N) * K);
  for (auto& o : obs) o = float(rng.normal());
  net.reserve(std::min(N, 4096));
  for (int s = 0; s < N; s += 4096) {
    const int m = std::min(4096, N - s);
    net.act(&obs[size_t(s) * obs_dim], m, rng, false, &bins[size_t(s) * K], nullptr, &logp[s],
            &val[s]);
  }
  for (int i = 0; i < N; ++i) {
    adv[i] = float(rng.normal());
    ret[i] = val[i] + adv[i];
  }
  StepRows data{N,       obs_dim,     K,          obs.data(), bins.data(),
                nullptr, logp.data(), val.data(), adv.data(), ret.data()};
  TrainConfig cfg;  // the PPO keys at their defaults, ent_coef 0.01
  cfg.n_epochs = c.epochs;
  cfg.minibatch_size = c.minibatch;
  cfg.threads = threads;  // the actor and the critic as two tasks when > 1
  PpoScratch scratch;
  int64_t n_updates = 0;
  tbb::task_arena arena(threads);
  std::vector<double> times;
  for (int r = 0; r < repeats + 1; ++r) {  // the first run warms up
    const auto t0 = Clock::now();
    arena.execute([&] { ppo_update(net, adam, rng, data, cfg, scratch, n_updates); });
    if (r > 0) times.push_back(secs(t0, Clock::now()));
  }
  std::sort(times.begin(), times.end());
  const double t = times[times.size() / 2];
  return {double(N) * c.epochs / t, t};
}

// Runs the PyTorch peer; returns its JSON line, or null when torch is missing.
nlohmann::json run_torch(const BenchPpoArgs& a, int obs_dim, const Case& c, int threads) {
  const fs::path script = fs::path(__FILE__).parent_path().parent_path() / "bench" / "ppo_torch.py";
  if (!fs::exists(script)) return nullptr;
  const std::string cmd = fmt::format(
      "{} {} --obs-dim {} --layers {} --minibatch {} --buffer {} --epochs {} --threads {} "
      "--repeats {} 2>/dev/null",
      a.python, script.string(), obs_dim, fmt::format("{},{}", c.layers[0], c.layers[1]),
      c.minibatch, c.buffer, c.epochs, threads, a.repeats);
  std::unique_ptr<FILE, int (*)(FILE*)> p(popen(cmd.c_str(), "r"), pclose);
  if (!p) return nullptr;
  std::string out;
  std::array<char, 4096> buf;
  while (fgets(buf.data(), buf.size(), p.get())) out += buf.data();
  try {
    auto j = nlohmann::json::parse(out);
    return j.contains("samples_per_s") ? j : nullptr;
  } catch (const std::exception&) {
    return nullptr;
  }
}

bool torch_available(const BenchPpoArgs& a) {
  return std::system(fmt::format("{} -c 'import torch' >/dev/null 2>&1", a.python).c_str()) == 0;
}

void run_bench_ppo(const BenchPpoArgs& a) {
  EnvConfig ecfg;
  const int obs_dim = observation_dim(ecfg, Role::striker);
  const int head_out = 22;
  const double peak = gemm_peak(a.threads);
  const bool torch = !a.no_torch && torch_available(a);
  if (!a.json) {
    fmt::print(
        "PPO update, multi-discrete [11, 11], obs {} | Eigen GEMM peak on {} thread(s), {}: "
        "{:.1f} GFLOPS{}\n",
        obs_dim, a.threads, eigen_simd(), peak, torch ? "" : " | PyTorch peer: not available");
    fmt::print("{:<11} {:>9} {:>8} {:>7} {:>14} {:>8} {:>7} {:>14} {:>7}\n", "layers", "minibatch",
               "buffer", "epochs", "samples/s", "GFLOPS", "of peak", "torch samples/s", "ratio");
  }
  const std::vector<Case> cases = {{{64, 64}, 64, 2048, 10},   {{128, 128}, 64, 2048, 10},
                                   {{64, 64}, 1024, 65536, 4}, {{128, 128}, 1024, 65536, 4},
                                   {{64, 64}, 4096, 65536, 4}, {{128, 128}, 4096, 65536, 4}};
  for (const Case& c : cases) {
    const Measure m = measure_update(obs_dim, c, a.threads, a.repeats);
    const double gflops = m.samples_per_s * flops_per_sample(obs_dim, c.layers, head_out) / 1e9;
    // The peer at its best: PyTorch on 1 thread and on `threads` (a second thread often
    // makes its small-minibatch update slower).
    nlohmann::json t = nullptr;
    if (torch) {
      for (int th : {1, a.threads}) {
        nlohmann::json x = run_torch(a, obs_dim, c, th);
        if (!x.is_null() &&
            (t.is_null() || x["samples_per_s"].get<double>() > t["samples_per_s"].get<double>()))
          t = x;
        if (th == a.threads) break;
      }
    }
    nlohmann::json j;
    j["bench"] = "ppo";
    j["layers"] = c.layers;
    j["minibatch"] = c.minibatch;
    j["buffer"] = c.buffer;
    j["epochs"] = c.epochs;
    j["threads"] = a.threads;
    j["obs_dim"] = obs_dim;
    j["samples_per_s"] = m.samples_per_s;
    j["gflops"] = gflops;
    j["peak_gflops"] = peak;
    j["simd"] = eigen_simd();
    j["fraction_of_peak"] = gflops / peak;
    if (!t.is_null()) {
      j["torch_samples_per_s"] = t["samples_per_s"];
      j["torch_blas"] = t.value("blas", "");
      j["torch_version"] = t.value("torch", "");
      j["torch_threads"] = t.value("threads", 0);
      j["ratio"] = m.samples_per_s / t["samples_per_s"].get<double>();
    }
    if (a.json) {
      fmt::print("{}\n", j.dump());
    } else {
      fmt::print("{:<11} {:>9} {:>8} {:>7} {:>14.0f} {:>8.1f} {:>6.0f}% {:>14} {:>7}\n",
                 fmt::format("[{}, {}]", c.layers[0], c.layers[1]), c.minibatch, c.buffer, c.epochs,
                 m.samples_per_s, gflops, 100 * gflops / peak,
                 t.is_null() ? "-" : fmt::format("{:.0f}", t["samples_per_s"].get<double>()),
                 t.is_null() ? "-" : fmt::format("{:.2f}x", j["ratio"].get<double>()));
    }
    std::fflush(stdout);
  }
}

Registrar reg("bench", [](CLI::App& bench) {
  auto a = std::make_shared<BenchPpoArgs>();
  CLI::App* c =
      bench.add_subcommand("ppo", "PPO update throughput vs the Eigen GEMM peak and PyTorch");
  c->add_option("--threads", a->threads, "Threads")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  c->add_option("--repeats", a->repeats, "Timed repeats per case (median)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  c->add_option("--python", a->python, "Python with torch for the peer")->capture_default_str();
  c->add_flag("--no-torch", a->no_torch, "Skip the PyTorch peer");
  c->add_flag("--json", a->json, "One JSON line per measurement");
  c->callback([a] { run_bench_ppo(*a); });
});

}  // namespace

}  // namespace foos::cli
