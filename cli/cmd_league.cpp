// foos league: the multi-agent league of the paper's section 5.2 (docs/league.md), and
// foos tournament: its round-robin sweep for any checkpoints and scripted policies.
#include <fmt/core.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "cli/command.h"
#include "cli/interrupt.h"
#include "cli/progress.h"
#include "rl/distributed/mpi_world.h"
#include "rl/league/league.h"
#include "rl/league/tournament.h"
#ifdef FOOS_HAVE_VIEW
#include "view/league_report.h"
#endif

namespace foos::cli {

namespace {

namespace fs = std::filesystem;

struct LeagueArgs {
  std::string preset = "quick", config, out, resume, warm_start_from;
  uint64_t seed = 1;
  int threads = 2;
  double mpi_timeout = 1800;
  std::string mpi_split = "speed";
  bool quiet = false, no_report = false;
};

void run_league_ranks(const LeagueArgs& a, const CLI::App& cmd);

// Under mpirun (docs/distributed.md) every rank runs the league; rank 0 alone writes the
// folder and prints. An error on any rank ends every rank with a message naming it.
void run_league_command(const LeagueArgs& a, const CLI::App& cmd) {
  const char* world = std::getenv("OMPI_COMM_WORLD_SIZE");
  MpiWorld& comm = MpiWorld::world();
  if (!comm.mpi_built() && world && std::atoi(world) > 1)
    throw std::invalid_argument(
        fmt::format("started by mpirun as one of {} ranks, but this foos was built without MPI "
                    "(install libopenmpi-dev and rebuild; docs/distributed.md)",
                    world));
  if (cmd.count("--mpi-timeout")) comm.set_timeout(a.mpi_timeout);
  comm.set_split_by_speed(a.mpi_split == "speed");
  if (!comm.distributed()) return run_league_ranks(a, cmd);
  try {
    run_league_ranks(a, cmd);
  } catch (const std::exception& e) {
    comm.abort(e.what(), kExitUserError);
  }
  comm.finalize();
}

void run_league_ranks(const LeagueArgs& a, const CLI::App& cmd) {
  const MpiWorld& comm = MpiWorld::world();
  const bool root = comm.rank() == 0;
  const bool resume = !a.resume.empty();
  if (resume && (cmd.count("--preset") || cmd.count("--config") || cmd.count("--seed")))
    throw std::invalid_argument(fmt::format(
        "--resume {}: the league keeps its config.json; --preset, --config and --seed cannot "
        "change",
        a.resume));
  if (!resume && a.out.empty()) throw std::invalid_argument("--out DIR is required");
  const bool from = !a.warm_start_from.empty();
  if (from && resume)
    throw std::invalid_argument(
        fmt::format("--warm-start-from {} starts a new league in --out DIR; --resume continues one",
                    a.warm_start_from));
  const std::string dir = resume ? a.resume : a.out;
  LeagueConfig cfg = league_preset(a.preset);
  if (!a.config.empty()) cfg = load_league_config(a.config, cfg);
  if (cmd.count("--seed")) cfg.seed = a.seed;
  if (cmd.count("--threads")) cfg.threads = a.threads;
  validate(cfg, "command line");
  LeagueProgressLine progress(a.quiet || !root);
  bool stopped = false;
  LeagueTiming t;
  {
    SigintStop sigint;
    // rank 0 copies the warm start; every rank then goes on as from a resumed folder
    if (from && root) start_from_warm_start(cfg, a.warm_start_from, dir);
    t = run_league(cfg, dir, resume || from, progress.callback(), sigint.stop_flag());
    stopped = sigint.stopped();
  }
  if (!root) return;  // rank 0 reports
  progress.finish();
  if (stopped) {
    fmt::print(stderr,
               "foos league: stopped by Ctrl-C; the last completed phase is saved, foos league "
               "--resume {} continues\n",
               dir);
    return;
  }
  fmt::print(stderr,
             "foos league: done in {:.1f} s on {} (sweeps {:.1f} s, simulation {:.1f} s, "
             "inference {:.1f} s, updates {:.1f} s; {} learner samples)\n",
             t.total_s,
             comm.distributed() ? fmt::format("{} ranks (rank 0's times)", comm.size())
                                : std::string("one process"),
             t.sweep_s, t.sim_s, t.inference_s, t.update_s, t.samples);
#ifdef FOOS_HAVE_VIEW
  if (!a.no_report) {
    try {
      fmt::print(stderr, "foos league: wrote {}\n", write_league_report(dir));
    } catch (const std::exception& e) {
      fmt::print(stderr, "foos league: warning: no report: {}\n", e.what());
    }
  }
#endif
  fmt::print("{}\n", (fs::path(dir) / "report.html").string());
}

struct TournamentArgs {
  std::vector<std::string> strikers, goalkeepers;
  int episodes = 100;
  uint64_t seed = 1;
  int threads = 2;
  std::string config;
  bool json = false;
  bool play_style = false;
};

namespace {

std::string percent(const nlohmann::json& v) {
  return v.is_null() ? std::string("-") : fmt::format("{:.1f}%", 100 * v.get<double>());
}
std::string number(const nlohmann::json& v, const char* unit) {
  return v.is_null() ? std::string("-") : fmt::format("{:.2f}{}", v.get<double>(), unit);
}

}  // namespace

void run_tournament_command(const TournamentArgs& a) {
  if (a.episodes < 1) throw std::invalid_argument("--episodes must be at least 1");
  // the game with both rods, on the table of --config or the default; agents are checked
  // against it (role, channels, action space)
  TournamentOptions opt;
  opt.episodes_per_pair = a.episodes;
  opt.seed = a.seed;
  opt.threads = a.threads;
  opt.play_style = a.play_style;
  const TournamentResult r = run_named_tournament(
      a.config.empty() ? EnvConfig{} : load_config(a.config), a.strikers, a.goalkeepers, opt, "--");
  const nlohmann::json j = tournament_json(r, a.strikers, a.goalkeepers);
  if (a.json) {
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print("{} episodes per pair in {:.2f} s; goal rate (striker mean return)\n",
             r.episodes_per_pair, r.seconds);
  for (const auto& p : j["pairs"])
    fmt::print("  {:<40} vs {:<40} {:5.1f}% ({:+.3f})\n", p["striker"].get<std::string>(),
               p["goalkeeper"].get<std::string>(), 100 * p["goal_rate"].get<double>(),
               p["mean_return"].get<double>());
  if (!a.play_style) return;
  fmt::print(
      "play (docs/league.md, \"The agents' play\"): on the striker's spawns, the striker's "
      "first shot, shots blocked by the keeper, keeper on the ball-goal line, the goal rate "
      "per striker figure the ball spawned in front of; on the keeper's spawns, keeper shots "
      "past the striker\n");
  for (const auto& p : j["pairs"]) {
    const auto& s = p["play_style"]["striker_spawns"];
    const auto& g = p["play_style"]["goalkeeper_spawns"];
    std::string figures;
    for (const auto& f : p["play_style"]["striker_spawns_by_figure"])
      figures += (figures.empty() ? "" : " / ") + percent(f["goal_rate"]);
    fmt::print(
        "  {:<40} vs {:<40} first shot {:>6}  blocked {:>6}  on line {:>6}  goals by figure {}  "
        "past {:>6}\n",
        p["striker"].get<std::string>(), p["goalkeeper"].get<std::string>(),
        number(s["first_shot_s"], " s"), percent(s["striker_shots_blocked"]),
        percent(s["keeper_on_line"]), figures, percent(g["keeper_shots_past_striker"]));
  }
}

Registrar reg("", [](CLI::App& app) {
  auto a = std::make_shared<LeagueArgs>();
  CLI::App* c = app.add_subcommand(
      "league",
      "The multi-agent league: strikers and goalkeepers trained against each other's "
      "strongest (docs/league.md)");
  add_preset_and_config(c, a->preset, "quick (minutes), fast or paper", a->config,
                        "League config JSON applied over the preset", league_preset_names());
  c->add_option("--seed", a->seed, "Seed")->capture_default_str();
  c->add_option("--threads", a->threads, "Worker threads")->check(CLI::Range(1, 1024));
  c->add_option("--out", a->out, "Output folder (new or empty)");
  c->add_option("--resume", a->resume, "Continue the league in this folder");
  c->add_option("--warm-start-from", a->warm_start_from,
                "Start the league in --out from this league folder's warm start (its iteration "
                "0), to compare the iterations' keys without repeating it; the config must make "
                "the same warm start");
  c->add_option("--mpi-timeout", a->mpi_timeout,
                "Under mpirun: seconds a rank waits for another before it aborts the league "
                "(default 1800, or FOOS_MPI_TIMEOUT_S)")
      ->check(CLI::Range(0.1, 1e7));
  c->add_option("--mpi-split", a->mpi_split,
                "Under mpirun: split the learners and sweep pairs in proportion to each rank's "
                "speed measured in the last training phase (speed), or equally (equal); the "
                "league's files are the same either way")
      ->check(CLI::IsMember({"speed", "equal"}))
      ->capture_default_str();
  c->add_flag("--quiet", a->quiet, "No progress line");
  c->add_flag("--no-report", a->no_report, "Do not write report.html");
  c->callback([a, c] { run_league_command(*a, *c); });

  auto t = std::make_shared<TournamentArgs>();
  CLI::App* tc = app.add_subcommand(
      "tournament", "Every striker against every goalkeeper in one batched sweep (the game)");
  tc->add_option("--strikers", t->strikers, "Striker checkpoints or scripted policies")->required();
  tc->add_option("--goalkeepers", t->goalkeepers, "Goalkeeper checkpoints or scripted policies")
      ->required();
  tc->add_option("--episodes", t->episodes, "Episodes per pair (rounded up to even)")
      ->capture_default_str();
  tc->add_option("--seed", t->seed, "Seed")->capture_default_str();
  tc->add_option("--threads", t->threads, "Threads")->check(CLI::Range(1, 1024));
  tc->add_option("--config", t->config, "Table config JSON (docs/config.md)");
  tc->add_flag("--json", t->json, "Print one JSON object");
  tc->add_flag("--play-style", t->play_style,
               "Count the agents' play per spawn class too (shots, blocks, the keeper on the "
               "line; docs/league.md, \"The agents' play\")");
  tc->callback([t] { run_tournament_command(*t); });
});

}  // namespace

}  // namespace foos::cli
