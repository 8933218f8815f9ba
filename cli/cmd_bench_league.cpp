// foos bench tournament: the round-robin sweep of a 4 x 4 ensemble of [128, 128] agents,
// 100 episodes per pair, as one batched sweep against the same pairs evaluated one after
// another; foos bench league: the wall time of a whole league and where it goes.
#include <fmt/core.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/command.h"
#include "cli/progress.h"
#include "rl/agents/agent_policy.h"
#include "rl/distributed/mpi_world.h"
#include "rl/league/league.h"
#include "rl/train/trainer.h"

namespace foos::cli {

namespace {

namespace fs = std::filesystem;

struct BenchTournamentArgs {
  int ensemble = 4, episodes = 100, threads = 2, repeats = 3;
  bool json = false;
};

void run_bench_tournament(const BenchTournamentArgs& a) {
  // untrained agents of the league's shape: the forward passes cost what trained ones cost
  const LeagueConfig lc = league_preset("paper");
  const EnvConfig cfg = league_env_config(lc);
  std::vector<std::string> channels;
  for (Channel c : cfg.effective_channels()) channels.push_back(channel_name(c));
  std::vector<std::unique_ptr<Policy>> owned;
  std::vector<Policy*> side[kNumRoles];
  for (Role role : {Role::striker, Role::goalkeeper})
    for (int i = 0; i < a.ensemble; ++i) {
      TrainConfig t = lc.train;
      t.role = role_name(role);
      t.opponent = "tracker";
      const AgentSpec spec =
          make_agent_spec(t, resolve_setup(t), observation_dim(cfg, role), channels);
      owned.push_back(std::make_unique<AgentPolicy>(Agent(spec, uint64_t(100 + int(role) * 10 + i)),
                                                    fmt::format("{}-{}", role_name(role), i), 0,
                                                    true));
      side[int(role)].push_back(owned.back().get());
    }
  TournamentOptions opt;
  opt.episodes_per_pair = a.episodes;
  opt.threads = a.threads;
  // medians over the repeats, the two ways alternating in one run
  std::vector<double> sweep_s, pairs_s;
  TournamentResult sweep, pairs;
  for (int k = 0; k < a.repeats; ++k) {
    sweep = run_tournament(cfg, side[int(Role::striker)], side[int(Role::goalkeeper)], opt);
    pairs =
        run_tournament_pairwise(cfg, side[int(Role::striker)], side[int(Role::goalkeeper)], opt);
    sweep_s.push_back(sweep.seconds);
    pairs_s.push_back(pairs.seconds);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const int64_t episodes = int64_t(sweep.pairs.size()) * sweep.episodes_per_pair;
  const double s = median(sweep_s), p = median(pairs_s);
  nlohmann::json j;
  j["bench"] = "tournament";
  j["strikers"] = a.ensemble;
  j["goalkeepers"] = a.ensemble;
  j["episodes_per_pair"] = sweep.episodes_per_pair;
  j["episodes"] = episodes;
  j["layers"] = lc.train.actor_layers;
  j["threads"] = a.threads;
  j["seconds"] = s;
  j["episodes_per_s"] = double(episodes) / s;
  j["env_steps"] = sweep.env_steps;
  j["pairwise_seconds"] = p;
  j["speedup_vs_pairwise"] = p / s;
  j["repeats"] = a.repeats;
  if (a.json) {
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print(
      "tournament {} x {} x {} episodes ([{}] agents, {} threads): {:.3f} s as one sweep "
      "({:.0f} episodes/s), {:.3f} s pair by pair: {:.1f}x (medians of {})\n",
      a.ensemble, a.ensemble, sweep.episodes_per_pair, fmt::join(lc.train.actor_layers, ", "),
      a.threads, s, double(episodes) / s, p, p / s, a.repeats);
}

struct BenchLeagueArgs {
  std::string preset = "fast", config, out, mpi_split = "speed";
  int threads = 2;
  bool json = false;
};

void run_bench_league(const BenchLeagueArgs& a) {
  LeagueConfig cfg = league_preset(a.preset);
  if (!a.config.empty()) cfg = load_league_config(a.config, cfg);
  cfg.threads = a.threads;
  const fs::path dir =
      a.out.empty() ? fs::temp_directory_path() / fmt::format("foos-bench-league-{}", a.preset)
                    : fs::path(a.out);
  // under mpirun (docs/distributed.md) rank 0 owns the folder and prints
  MpiWorld& comm = MpiWorld::world();
  comm.set_split_by_speed(a.mpi_split == "speed");
  const bool root = comm.rank() == 0;
  if (root) fs::remove_all(dir);
  auto progress = [root](const LeagueProgress& p) {
    if (!root) return;
    static std::string last;
    const std::string now = fmt::format("iteration {} | {}", p.iteration, p.phase);
    if (now == last) return;
    last = now;
    fmt::print(stderr, "{} | {:.0f} samples/s | {} elapsed | ETA {}\n", now, p.samples_per_s,
               hms(p.elapsed_s), hms(p.eta_s));
  };
  LeagueTiming t;
  try {
    t = run_league(cfg, dir.string(), false, progress, nullptr);
  } catch (const std::exception& e) {
    if (!comm.distributed()) throw;
    comm.abort(e.what(), kExitUserError);
  }
  const int ranks = comm.size();
  const int64_t sent = comm.bytes_sent(), received = comm.bytes_received();
  comm.finalize();
  if (!root) return;
  nlohmann::json j;
  j["bench"] = "league";
  j["preset"] = a.preset;
  j["ensemble"] = cfg.ensemble;
  j["iterations"] = cfg.iterations;
  j["rollouts_per_iteration"] = cfg.rollouts_per_iteration;
  j["striker_extra_rollouts_per_iteration"] = cfg.striker_extra_rollouts_per_iteration;
  j["rollout_transitions"] = cfg.train.rollout_transitions();
  j["threads"] = a.threads;
  j["ranks"] = ranks;
  j["mpi_split"] = a.mpi_split;
  j["rank0_bytes_sent"] = sent;
  j["rank0_bytes_received"] = received;
  j["wall_s"] = t.total_s;
  j["sweep_s"] = t.sweep_s;
  j["sim_s"] = t.sim_s;
  j["inference_s"] = t.inference_s;
  j["update_s"] = t.update_s;
  j["samples"] = t.samples;
  j["samples_per_s"] = double(t.samples) / (t.total_s - t.sweep_s);
  j["out"] = dir.string();
  if (a.json) {
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print(
      "league {}: {} + {} agents, {} iterations of {} rollouts of {}, {} rank(s) x {} threads "
      "(rank 0 sent {} and received {} bytes): {} ({:.1f} s; sweeps {:.1f} "
      "s, simulation {:.1f} s, inference {:.1f} s, updates {:.1f} s); {:.0f} learner samples/s "
      "of all agents together while training; the paper: about 144 h on two laptops\n",
      a.preset, cfg.ensemble, cfg.ensemble, cfg.iterations, cfg.rollouts_per_iteration,
      cfg.train.rollout_transitions(), ranks, a.threads, sent, received, hms(t.total_s), t.total_s,
      t.sweep_s, t.sim_s, t.inference_s, t.update_s, double(t.samples) / (t.total_s - t.sweep_s));
}

Registrar reg("bench", [](CLI::App& bench) {
  auto a = std::make_shared<BenchTournamentArgs>();
  CLI::App* c = bench.add_subcommand(
      "tournament", "Round-robin sweep of an ensemble as one batch vs pair by pair");
  c->add_option("--ensemble", a->ensemble, "Strikers and goalkeepers")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  c->add_option("--episodes", a->episodes, "Episodes per pair")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  c->add_option("--threads", a->threads, "Threads")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  c->add_option("--repeats", a->repeats, "Timed repeats (the median is reported)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  c->add_flag("--json", a->json, "One JSON line");
  c->callback([a] { run_bench_tournament(*a); });

  auto l = std::make_shared<BenchLeagueArgs>();
  CLI::App* lc = bench.add_subcommand("league", "Wall time of a whole league and where it goes");
  add_preset_and_config(lc, l->preset, "quick, fast or paper", l->config,
                        "League config JSON over the preset", league_preset_names());
  lc->add_option("--threads", l->threads, "Threads")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  lc->add_option("--out", l->out, "League folder (default: a temporary one)");
  lc->add_option("--mpi-split", l->mpi_split,
                 "Under mpirun: learners and pairs per rank by measured speed, or equal")
      ->check(CLI::IsMember({"speed", "equal"}))
      ->capture_default_str();
  lc->add_flag("--json", l->json, "One JSON line");
  lc->callback([l] { run_bench_league(*l); });
});

}  // namespace

}  // namespace foos::cli
