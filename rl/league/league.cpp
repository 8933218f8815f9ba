// The league's loop and its phases (rl/league/league.h): sweep, select, train, save; the
// final sweep and the cross-iteration tournament. The training phase is league_train.cpp,
// the league folder's files league_files.cpp, what the ranks exchange exchange.cpp.
#include "rl/league/league.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <utility>

#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/policy_spec.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/file_io.h"
#include "rl/league/faults.h"
#include "rl/league/league_run.h"
#include "rl/nets/seeds.h"
#include "rl/train/trainer.h"

namespace foos {

namespace fs = std::filesystem;

EnvConfig league_env_config(const LeagueConfig& cfg) {
  TrainConfig t = cfg.train;
  t.role = "goalkeeper";  // the game with both rods and the opponent channel
  t.opponent = "tracker";
  t.env_task = "game";
  return parse_config(cfg.game, "the league config's game", make_env_config(t));
}

LeagueRun::LeagueRun(LeagueConfig cfg, std::string dir, std::unique_ptr<LeagueExchange> ranks,
                     const std::function<void(const LeagueProgress&)>& progress,
                     const std::atomic<bool>* stop)
    : cfg_(std::move(cfg)),
      dir_(std::move(dir)),
      progress_(progress),
      ranks_(std::move(ranks)),
      // Ctrl-C under mpirun ends every rank; a stop flag seen by one rank only would leave
      // the others waiting
      stop_(ranks_->distributed() ? nullptr : stop),
      env_cfg_(league_env_config(cfg_)),
      arena_(cfg_.threads) {
  for (Channel c : env_cfg_.effective_channels()) channels_.push_back(channel_name(c));
  for (Role r : {Role::goalkeeper, Role::striker}) obs_dim_[int(r)] = observation_dim(env_cfg_, r);
  samples_total_ = int64_t(2) * cfg_.ensemble *
                   (cfg_.iterations * cfg_.rollouts_per_iteration +
                    (cfg_.warm_start ? cfg_.warm_start_rollouts : 0)) *
                   cfg_.train.rollout_transitions();
}

void LeagueRun::report(const std::string& phase, int iteration, int agents) {
  ranks_->set_phase(fmt::format("{} of iteration {}", phase, iteration));
  if (!progress_ || !root()) return;
  LeagueProgress p;
  p.iteration = iteration;
  p.phase = phase;
  p.agents = agents;
  p.samples = samples_done_;
  p.samples_total = samples_total_;
  p.elapsed_s = seconds_since(start_);
  const double fresh = double(samples_done_ - samples_at_start_);
  p.samples_per_s = p.elapsed_s > 0 ? fresh / p.elapsed_s : 0;
  p.eta_s = p.samples_per_s > 0 ? double(samples_total_ - samples_done_) / p.samples_per_s : NAN;
  progress_(p);
}

// ---- the agents ----------------------------------------------------------------------------

TrainConfig LeagueRun::agent_train_config(Role role, const std::string& opponent) const {
  TrainConfig t = cfg_.train;
  t.role = role_name(role);
  t.opponent = opponent.empty() ? "tracker" : opponent;
  t.env_task = "game";
  t.seed = cfg_.seed;
  t.threads = cfg_.threads;
  return t;
}

Agent LeagueRun::fresh_agent(Role role, int index) const {
  TrainConfig t = agent_train_config(role, "");
  const TrainSetup setup = resolve_setup(t);
  const AgentSpec spec = make_agent_spec(t, setup, obs_dim_[int(role)], channels_);
  return Agent(spec,
               derive_seed(cfg_.seed, SeedUse::league_agent, uint64_t(int(role) * 1000 + index)));
}

AgentCheckpoint LeagueRun::checkpoint_of(const Agent& a, Role role,
                                         const std::string& opponent) const {
  return to_checkpoint(a, train_config_to_json(agent_train_config(role, opponent)),
                       config_to_json(env_cfg_));
}

AgentCodec LeagueRun::codec() const {
  return {[this](const Agent& a, Role role) {
            return serialize_agent_checkpoint(checkpoint_of(a, role, ""),
                                              "an agent sent to the ranks");
          },
          [](const std::vector<uint8_t>& b, const std::string& name) {
            return from_checkpoint(parse_agent_checkpoint(b.data(), b.size(), name), name);
          }};
}

std::vector<std::unique_ptr<Policy>> LeagueRun::frozen(Role role) const {
  std::vector<std::unique_ptr<Policy>> out;
  const int r = int(role);
  for (size_t i = 0; i < ens_.agents[r].size(); ++i)
    out.push_back(make_policy(agent_policy_spec(ens_.agents[r][i], ens_.paths[r][i], true), role,
                              env_cfg_, 0));
  return out;
}

// ---- the phases ----------------------------------------------------------------------------

namespace {

std::vector<Policy*> raw(const std::vector<std::unique_ptr<Policy>>& v) {
  std::vector<Policy*> out;
  for (const auto& p : v) out.push_back(p.get());
  return out;
}

}  // namespace

// Each rank plays its contiguous block of the pairs (all of them with one process), its
// batch numbered as in the whole sweep; the tallies go to rank 0, the other ranks keep the
// result's shape and no pairs.
TournamentResult LeagueRun::sweep(int iteration, const std::string& phase, int episodes,
                                  const std::vector<std::unique_ptr<Policy>>& strikers,
                                  const std::vector<std::unique_ptr<Policy>>& goalkeepers) {
  report(phase, iteration, int(strikers.size() + goalkeepers.size()));
  TournamentOptions opt;
  opt.episodes_per_pair = episodes;
  opt.seed = derive_seed(cfg_.seed,
                         phase == "cross-iteration" ? SeedUse::league_cross : SeedUse::league_sweep,
                         uint64_t(iteration));
  opt.threads = cfg_.threads;
  const auto start = Clock::now();
  const int pairs = int(strikers.size() * goalkeepers.size());
  const auto split = ranks_->blocks(pairs);
  const auto [b, e] = split[size_t(ranks_->rank())];
  TournamentResult r = run_tournament_slice(env_cfg_, raw(strikers), raw(goalkeepers), opt, b, e);
  ranks_->gather_sweep(r, split, phase);
  r.seconds = seconds_since(start);
  timing_.sweep_s += r.seconds;
  return r;
}

// The matrix the strongest opponents are chosen on (the `selection` key): higher is better
// for the striker.
std::vector<double> LeagueRun::selection_matrix(const TournamentResult& r) const {
  if (cfg_.selection == "goal_rate") return r.goal_rate();
  if (cfg_.selection == "event_return") return r.event_return();
  return r.striker_return();
}

// The sweep that opens iteration k, its matrix and every agent's strongest opponent
// (rank 0's choice, for every rank).
OpponentChoice LeagueRun::select(int k) {
  const int n = cfg_.ensemble;
  const TournamentResult r =
      sweep(k, "sweep", cfg_.episodes_per_pair, frozen(Role::striker), frozen(Role::goalkeeper));
  OpponentChoice c;
  if (root()) {
    c = strongest_opponents(selection_matrix(r), n, n);
    write_matrix(fmt::format("iter-{}", k), k, r, ens_.paths[int(Role::striker)],
                 ens_.paths[int(Role::goalkeeper)]);
    write_opponents(k, c);
  }
  c = ranks_->share_choice(c, n);
  fault_point(fmt::format("sweep:{}", k), ranks_->rank());
  if (root()) save_league(k - 1, &r, &c);
  return c;
}

// Rank 0 starts the folder or reads where its league stands; the other ranks get its state
// and ensemble by message.
LeagueState LeagueRun::start(bool resume) {
  const int n = cfg_.ensemble;
  LeagueState st;
  if (root() && !resume) {
    if (fs::exists(dir_) && !fs::is_empty(dir_))
      throw LeagueConfigError(fmt::format(
          "{}: the folder is not empty; give a new --out, or --resume {} to continue its league",
          dir_, dir_));
    fs::create_directories(dir_);
    write_text_atomic(path("config.json"), league_config_to_json(cfg_) + "\n");
    for (Role role : {Role::striker, Role::goalkeeper})
      for (int i = 0; i < n; ++i) ens_.agents[int(role)].push_back(fresh_agent(role, i));
    save_agents(0, nullptr);
    save_league(0, nullptr, nullptr);
  } else if (root()) {
    const LeagueCheckpoint l = load_league_checkpoint(league_file());
    load_members(l);
    st.done = l.iteration;
    if (!l.striker_opponents.empty()) {
      st.swept = OpponentChoice{l.striker_opponents, l.goalkeeper_opponents};
      if (int(st.swept->striker_opponents.size()) != n ||
          int(st.swept->goalkeeper_opponents.size()) != n)
        throw CheckpointError(
            fmt::format("{}: its chosen opponents do not match the ensemble", league_file()));
    }
    st.final_done = fs::exists(path("final/matrix.json"));
    st.cross_done = fs::exists(path("cross/ratings.json"));
    st.warm_done = fs::exists(path("warm-start/report.json"));
  }
  ranks_->set_phase("start (the league state from rank 0)");
  ranks_->share_state(st, ens_, n, codec());
  return st;
}

void LeagueRun::final_sweep() {
  const TournamentResult r = sweep(cfg_.iterations + 1, "final sweep", cfg_.episodes_per_pair,
                                   frozen(Role::striker), frozen(Role::goalkeeper));
  if (root())
    write_matrix("final", cfg_.iterations + 1, r, ens_.paths[int(Role::striker)],
                 ens_.paths[int(Role::goalkeeper)]);
}

// Every iteration's agents, from their files (rank 0's bytes on the other ranks), against
// each other and the scripted baselines.
void LeagueRun::cross_iteration() {
  std::vector<PolicySpec> specs[kNumRoles];
  std::vector<std::string> names[kNumRoles];
  std::vector<int> iterations[kNumRoles];  // of each entry (-1: scripted)
  std::vector<std::string> files;
  for (int k = 0; k <= cfg_.iterations; ++k)
    for (Role role : {Role::striker, Role::goalkeeper})
      for (int i = 0; i < cfg_.ensemble; ++i) {
        files.push_back(path(league_agent_path(k, role, i)));
        specs[int(role)].push_back(checkpoint_policy_spec(files.back(), true));
        names[int(role)].push_back(league_agent_path(k, role, i));
        iterations[int(role)].push_back(k);
      }
  ranks_->set_phase("cross-iteration agents");
  const std::vector<std::vector<uint8_t>> bytes = ranks_->share_files(files);
  if (!bytes.empty())  // rank 0's files on the other ranks, in the order of `files`
    for (size_t f = 0, k = 0; k <= size_t(cfg_.iterations); ++k)
      for (Role role : {Role::striker, Role::goalkeeper})
        for (int i = 0; i < cfg_.ensemble; ++i, ++f) {
          PolicySpec& s = specs[int(role)][k * size_t(cfg_.ensemble) + size_t(i)];
          s.loaded = std::make_shared<const AgentCheckpoint>(
              parse_agent_checkpoint(bytes[f].data(), bytes[f].size(), s.path));
        }
  for (auto [role, kind] : {std::pair{Role::striker, ScriptedKind::tracker},
                            {Role::goalkeeper, ScriptedKind::idle},
                            {Role::goalkeeper, ScriptedKind::tracker}}) {
    specs[int(role)].push_back(scripted_policy_spec(kind));
    names[int(role)].push_back(scripted_kind_name(kind));
    iterations[int(role)].push_back(-1);
  }
  std::vector<std::unique_ptr<Policy>> players[kNumRoles];
  for (Role role : {Role::striker, Role::goalkeeper})
    for (const PolicySpec& s : specs[int(role)])
      players[int(role)].push_back(make_policy(s, role, env_cfg_, cfg_.seed));
  const int S = int(Role::striker), G = int(Role::goalkeeper);
  const TournamentResult r = sweep(cfg_.iterations + 1, "cross-iteration",
                                   cfg_.cross_episodes_per_pair, players[S], players[G]);
  if (!root()) return;
  write_matrix("cross", cfg_.iterations + 1, r, names[S], names[G]);
  write_ratings(r, names[S], iterations[S], names[G], iterations[G]);
}

LeagueTiming LeagueRun::run(bool resume) {
  LeagueState st = start(resume);  // st.swept: the sweep of iteration done + 1, when completed
  const int64_t per_rollout = int64_t(2) * cfg_.ensemble * cfg_.train.rollout_transitions();
  samples_done_ = samples_at_start_ =
      per_rollout * (st.done * cfg_.rollouts_per_iteration +
                     (cfg_.warm_start && st.warm_done ? cfg_.warm_start_rollouts : 0));
  if (cfg_.warm_start && !st.warm_done && st.done == 0) {
    // from the fresh agents, whatever a warm start stopped half way left in iter-0/
    for (Role role : {Role::striker, Role::goalkeeper})
      for (int i = 0; i < cfg_.ensemble; ++i)
        ens_.agents[int(role)][size_t(i)] = fresh_agent(role, i);
    if (!warm_start() || stopped()) return timing_;
  }
  for (int k = st.done + 1; k <= cfg_.iterations; ++k) {
    if (!st.swept) {
      st.swept = select(k);
      if (stopped()) return timing_;
    }
    if (!train(k, chosen_opponents(*st.swept), cfg_.rollouts_per_iteration)) return timing_;
    if (root()) save_league(k, nullptr, nullptr);
    st.swept.reset();
    if (stopped()) return timing_;
  }
  if (!st.final_done) final_sweep();
  if (stopped()) return timing_;
  if (cfg_.cross_episodes_per_pair > 0 && !st.cross_done) cross_iteration();
  ranks_->set_phase("done");
  timing_.total_s = seconds_since(start_);
  return timing_;
}

LeagueTiming run_league(const LeagueConfig& cfg, const std::string& dir, bool resume,
                        const std::function<void(const LeagueProgress&)>& progress,
                        const std::atomic<bool>* stop) {
  std::unique_ptr<LeagueExchange> ranks = make_league_exchange();
  LeagueConfig c = cfg;
  if (ranks->root()) {
    if (resume) {
      const std::string p = (fs::path(dir) / "config.json").string();
      if (!fs::exists(p))
        throw LeagueConfigError(
            fmt::format("--resume {}: no config.json there; is it a league folder?", dir));
      c = load_league_config(p, league_preset("quick"));
      // a folder from before these keys were written played the table's own rules and
      // started from scratch, whatever its preset does now
      const std::vector<uint8_t> text = read_file_bytes(p);
      const nlohmann::json written = nlohmann::json::parse(text.begin(), text.end());
      if (!written.contains("game")) c.game = "{}";
      if (!written.contains("warm_start")) c.warm_start = false;
    }
    validate(c, resume ? dir + "/config.json" : "league config");
  }
  // rank 0's config (its config.json on a resume) for every rank, threads per rank included
  const std::string text = ranks->share_config(league_config_to_json(c));
  if (!ranks->root())
    c = parse_league_config(text, "the league config from rank 0", league_preset("quick"));
  LeagueRun run(c, dir, std::move(ranks), progress, stop);
  return run.run(resume);
}

}  // namespace foos
