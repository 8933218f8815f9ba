// foos bench export [--agent FILE]: the single-observation latency of an agent's exported C
// header on one core (a 60 Hz controller has 16.7 ms per step), next to foos's own
// FrozenPolicy::act on one observation. The header is compiled with the system's C compiler
// into bench/export_latency.c's driver, which also checks its actions against foos's.
#include <fmt/core.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/command.h"
#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/export.h"
#include "rl/files/checkpoint_io.h"
#include "rl/league/league.h"
#include "rl/train/trainer.h"

namespace foos::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct BenchExportArgs {
  std::string agent;  // empty: an untrained agent of the paper's shape
  long calls = 100000;
  long observations = 1000;
  std::string cc;  // empty: $CC, else cc
  std::string cflags = "-std=c99 -O2 -march=native -ffp-contract=off";
  std::string keep;  // the folder to build in and keep; empty: a temporary one, removed
  bool json = false;
};

// The league's striker at the paper's shape ([128, 128], the game's channels), untrained: its
// forward pass costs what a trained one's does.
std::string write_paper_agent(const fs::path& dir) {
  const LeagueConfig lc = league_preset("paper");
  const EnvConfig cfg = league_env_config(lc);
  std::vector<std::string> channels;
  for (Channel c : cfg.effective_channels()) channels.push_back(channel_name(c));
  TrainConfig t = lc.train;
  t.role = "striker";
  t.opponent = "tracker";
  const AgentSpec spec =
      make_agent_spec(t, resolve_setup(t), observation_dim(cfg, Role::striker), channels);
  const std::string path = (dir / "paper_striker.ckpt").string();
  save_agent_checkpoint(to_checkpoint(Agent(spec, 1), train_config_to_json(t), config_to_json(cfg)),
                        path);
  return path;
}

std::string run_capture(const std::string& cmd, int* rc) {
  std::unique_ptr<FILE, int (*)(FILE*)> p(popen(cmd.c_str(), "r"), pclose);
  if (!p) throw std::runtime_error("cannot run: " + cmd);
  std::string out;
  std::array<char, 4096> buf;
  while (fgets(buf.data(), buf.size(), p.get())) out += buf.data();
  const int status = pclose(p.release());
  *rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

template <class T>
void write_raw(const fs::path& f, const std::vector<T>& v) {
  write_file_atomic(f.string(), v.data(), v.size() * sizeof(T));
}

// foos's own call on one observation, timed one by one like the driver's.
double foos_median_us(const std::string& agent_path, const ExportVectors& v, long calls) {
  FrozenPolicy frozen(from_checkpoint(load_agent_checkpoint(agent_path), agent_path), 0, true);
  std::vector<int32_t> bins(size_t(v.action_dims));
  std::vector<float> commands(size_t(v.action_dims));
  std::vector<double> t;
  t.reserve(size_t(calls));
  for (long i = 0; i < calls + 2000; ++i) {
    const float* o = v.obs.data() + size_t(i % v.count) * size_t(v.obs_dim);
    const auto t0 = Clock::now();
    frozen.act(o, 1, v.multi_discrete ? bins.data() : nullptr,
               v.multi_discrete ? nullptr : commands.data());
    if (i >= 2000)
      t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void run_bench_export(const BenchExportArgs& a) {
  const fs::path driver =
      fs::path(__FILE__).parent_path().parent_path() / "bench" / "export_latency.c";
  if (!fs::exists(driver))
    throw std::runtime_error(driver.string() + ": the driver is missing (run foos from its build)");
  fs::path dir = a.keep;
  if (dir.empty()) {
    std::string tmpl = (fs::temp_directory_path() / "foos_bench_export.XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("cannot create a temporary folder");
    dir = tmpl;
  } else {
    fs::create_directories(dir);
  }
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      if (!dir.empty()) fs::remove_all(dir, ec);
    }
  } cleanup{a.keep.empty() ? dir : fs::path()};
  const std::string agent = a.agent.empty() ? write_paper_agent(dir) : a.agent;
  const ExportedPolicy p = load_exported_policy(agent);
  write_text_atomic((dir / "policy.h").string(), c_header_text(p, "policy"));
  ExportVectorsOptions vo;
  vo.count = a.observations;
  const ExportVectors v = make_export_vectors(agent, vo);
  write_raw(dir / "obs.f32", v.obs);
  if (v.multi_discrete)
    write_raw(dir / "expected.bin", v.bins);
  else
    write_raw(dir / "expected.bin", v.commands);

  const char* env_cc = std::getenv("CC");
  const std::string cc = !a.cc.empty() ? a.cc : (env_cc && *env_cc ? env_cc : "cc");
  const std::string exe = (dir / "latency").string();
  const std::string compile =
      fmt::format("{} {} -I {} -DPOLICY_HEADER='\"policy.h\"' {} -o {} -lm 2>&1", cc, a.cflags,
                  dir.string(), driver.string(), exe);
  int rc = 0;
  const std::string log = run_capture(compile, &rc);
  if (rc != 0)
    throw std::runtime_error(fmt::format("the C compiler failed ({}):\n{}{}", compile, log,
                                         "pass another one with --cc or flags with --cflags"));
  int vrc = 0;
  std::string version = run_capture(cc + " --version 2>/dev/null", &vrc);
  version = version.substr(0, version.find('\n'));
  const std::string out =
      run_capture(fmt::format("{} {} {} {} {}", exe, (dir / "obs.f32").string(),
                              (dir / "expected.bin").string(), v.count, a.calls),
                  &rc);
  if (rc != 0) throw std::runtime_error("the latency driver failed: " + out);
  nlohmann::json j = nlohmann::json::parse(out);
  j["bench"] = "export";
  j["agent"] = a.agent.empty() ? "untrained paper-shaped striker" : a.agent;
  std::string arch = std::to_string(p.obs_dim);
  for (const ExportedLayer& l : p.layers) arch += " -> " + std::to_string(l.out);
  j["layers"] = arch;
  j["compiler"] = fmt::format("{} {}", cc, a.cflags);
  j["compiler_version"] = version;
  j["foos_median_us"] = foos_median_us(agent, v, std::min(a.calls, 20000L));
  j["budget_60hz_fraction"] = j["median_us"].get<double>() / (1e6 / 60.0);
  if (a.json) {
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print("C header of the {} ({}), {} ({})\n", j["agent"].get<std::string>(), arch,
             j["compiler"].get<std::string>(), version);
  fmt::print(
      "  one observation on CPU {}: median {:.2f} us, 99th percentile {:.2f} us, max {:.1f} us "
      "over {} calls ({:.3f} % of a 60 Hz step)\n",
      j["cpu"].get<int>(), j["median_us"].get<double>(), j["p99_us"].get<double>(),
      j["max_us"].get<double>(), a.calls, 100 * j["budget_60hz_fraction"].get<double>());
  fmt::print("  actions equal to foos's on {} of {} observations\n", j["agree"].get<long>(),
             j["observations"].get<long>());
  fmt::print("  foos's FrozenPolicy::act on one observation (Eigen): median {:.2f} us\n",
             j["foos_median_us"].get<double>());
}

Registrar reg("bench", [](CLI::App& bench) {
  auto a = std::make_shared<BenchExportArgs>();
  CLI::App* c = bench.add_subcommand(
      "export", "Single-observation latency of an agent's exported C header on one core");
  c->add_option("--agent", a->agent,
                "Agent checkpoint; default: an untrained striker of the paper's shape");
  c->add_option("--calls", a->calls, "Timed calls (the median is reported)")
      ->check(CLI::Range(1L, 100000000L))
      ->capture_default_str();
  c->add_option("--observations", a->observations,
                "Observations of episodes the agent plays, cycled through and checked")
      ->check(CLI::Range(1L, 1000000L))
      ->capture_default_str();
  c->add_option("--cc", a->cc, "C compiler; default: $CC, else cc");
  c->add_option("--cflags", a->cflags, "C compiler flags")->capture_default_str();
  c->add_option("--keep", a->keep, "Build in this folder and keep it (header, driver, inputs)");
  c->add_flag("--json", a->json, "One JSON line");
  c->callback([a] { run_bench_export(*a); });
});

}  // namespace

}  // namespace foos::cli
