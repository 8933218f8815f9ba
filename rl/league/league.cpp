// The league's loop and its phases (rl/league/league.h): sweep, select, train, save; the
// final sweep and the cross-iteration tournament. The training phase is league_train.cpp,
// the league folder's files league_files.cpp, what the ranks exchange exchange.cpp.
#include "rl/league/league.h"

#include <fmt/format.h>

#include <algorithm>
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

namespace {

// Rollouts the warm start trains, per pair of a striker and a goalkeeper: each trains
// warm_start_rollouts, and the striker its extra ones.
int64_t warm_start_rollouts(const LeagueConfig& c) {
  return c.warm_start ? 2 * int64_t(c.warm_start_rollouts) + c.warm_start_striker_extra_rollouts
                      : 0;
}

// Learner transitions of one iteration, all 2n agents together: each trains l rollouts, the
// n strikers their extra ones after them.
int64_t iteration_transitions(const LeagueConfig& c) {
  return int64_t(c.ensemble) * c.train.rollout_transitions() *
         (2 * int64_t(c.rollouts_per_iteration) + c.striker_extra_rollouts_per_iteration);
}

}  // namespace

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
  samples_total_ =
      cfg_.iterations * iteration_transitions(cfg_) +
      int64_t(cfg_.ensemble) * cfg_.train.rollout_transitions() * warm_start_rollouts(cfg_);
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

TrainConfig LeagueRun::agent_train_config(Role role, const std::string& opponent,
                                          const TrainConfig* base) const {
  TrainConfig t = base ? *base : cfg_.train;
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

// ---- the opponent pool ----------------------------------------------------------------------

const std::vector<ScriptedKind>& LeagueRun::pool_scripted(Role role) {
  static const std::vector<ScriptedKind> strikers = {ScriptedKind::tracker};
  static const std::vector<ScriptedKind> goalkeepers = {ScriptedKind::idle, ScriptedKind::tracker};
  return role == Role::striker ? strikers : goalkeepers;
}

int LeagueRun::candidates(Role role) const {
  return cfg_.ensemble +
         (pooled() ? int(pool_.agents[int(role)].size() + pool_scripted(role).size()) : 0);
}

std::string LeagueRun::candidate_name(Role role, int o) const {
  const int n = cfg_.ensemble, h = int(pool_.agents[int(role)].size());
  if (o < n) return ens_.paths[int(role)][size_t(o)];
  if (o < n + h) return pool_.paths[int(role)][size_t(o - n)];
  return scripted_kind_name(pool_scripted(role)[size_t(o - n - h)]);
}

PolicySpec LeagueRun::candidate_spec(Role role, int o) const {
  const int n = cfg_.ensemble, h = int(pool_.agents[int(role)].size());
  if (o < 0 || o >= candidates(role))
    throw CheckpointError(fmt::format(
        "{}: a chosen opponent index {} is not among the {} {} candidates; resume with the "
        "league's own config.json",
        league_file(), o, candidates(role), role_name(role)));
  if (o < n)
    return agent_policy_spec(ens_.agents[int(role)][size_t(o)], ens_.paths[int(role)][size_t(o)],
                             cfg_.train.opponent_deterministic);
  if (o < n + h)
    return agent_policy_spec(pool_.agents[int(role)][size_t(o - n)],
                             pool_.paths[int(role)][size_t(o - n)],
                             cfg_.train.opponent_deterministic);
  return scripted_policy_spec(pool_scripted(role)[size_t(o - n - h)]);
}

std::vector<std::unique_ptr<Policy>> LeagueRun::pool_players(Role role) const {
  std::vector<std::unique_ptr<Policy>> out;
  for (int o = cfg_.ensemble; o < candidates(role); ++o) {
    PolicySpec s = candidate_spec(role, o);
    s.deterministic = true;  // as the sweep plays the ensemble (frozen())
    out.push_back(make_policy(s, role, env_cfg_, 0));
  }
  return out;
}

// Iterations 0 .. k - 2 (the ensemble is iteration k - 1), from rank 0's files on every rank.
void LeagueRun::load_pool(int k) {
  if (pool_.iteration == k) return;
  std::vector<std::string> files, names;
  std::vector<Role> roles;
  for (int it = 0; it + 1 < k; ++it)
    for (Role role : {Role::striker, Role::goalkeeper})
      for (int i = 0; i < cfg_.ensemble; ++i) {
        names.push_back(league_agent_path(it, role, i));
        files.push_back(path(names.back()));
        roles.push_back(role);
      }
  ranks_->set_phase(fmt::format("opponent pool of iteration {}", k));
  const std::vector<std::vector<uint8_t>> bytes = ranks_->share_files(files);
  Pool p;
  p.iteration = k;
  for (size_t f = 0; f < files.size(); ++f) {
    const std::vector<uint8_t> b = bytes.empty() ? read_file_bytes(files[f]) : bytes[f];
    const AgentCheckpoint ck = parse_agent_checkpoint(b.data(), b.size(), files[f]);
    expect_plays(ck, roles[f], env_cfg_, files[f]);
    p.agents[int(roles[f])].push_back(from_checkpoint(ck, files[f]));
    p.paths[int(roles[f])].push_back(names[f]);
  }
  pool_ = std::move(p);
}

// Agent a's block of the choice: its k strongest (strongest_opponents' rows or columns, k
// each), then h candidates drawn without replacement from the rest by a partial
// Fisher-Yates shuffle of SplitMix draws, seeded (league seed, iteration, learner), so the
// draw does not depend on the ranks or on a resume. When h exceeds the rest (a small
// ensemble, or the first iterations of a small pool), the draws go on in fresh rounds over
// the rest, so every other candidate is met before any is met twice; with no other
// candidate at all the rounds are over the strongest. A round's first draws are those of a
// single round, so a pool large enough for h draws each learner's h as before.
OpponentChoice LeagueRun::with_history(const OpponentChoice& strongest, int S, int G,
                                       int iteration) const {
  const int n = cfg_.ensemble, k = cfg_.strongest_opponents, h = cfg_.history_opponents;
  OpponentChoice c;
  for (int learner = 0; learner < 2 * n; ++learner) {
    const bool striker = learner < n;
    const int a = striker ? learner : learner - n, count = striker ? G : S;
    const std::vector<int>& best =
        striker ? strongest.striker_opponents : strongest.goalkeeper_opponents;
    std::vector<int>& out = striker ? c.striker_opponents : c.goalkeeper_opponents;
    const auto first = best.begin() + std::ptrdiff_t(a) * k;
    out.insert(out.end(), first, first + k);
    std::vector<int> rest;
    for (int o = 0; o < count; ++o)
      if (std::find(first, first + k, o) == first + k) rest.push_back(o);
    if (rest.empty()) rest.assign(first, first + k);
    uint64_t state = derive_seed(cfg_.seed, SeedUse::league_history,
                                 uint64_t(iteration) * 1000 + uint64_t(learner));
    for (int d = 0; d < h; ++d) {
      const size_t r = size_t(d) % rest.size();  // this round's draw
      state = splitmix64(state);
      const size_t pick = r + size_t(state % uint64_t(rest.size() - r));
      std::swap(rest[r], rest[pick]);
      out.push_back(rest[r]);
    }
  }
  return c;
}

// The sweep of the pool: the ensemble's strikers against every goalkeeper candidate, and the
// earlier and scripted strikers against the ensemble's goalkeepers (the earlier agents do
// not play each other). The strongest opponents come from both; matrix.json and the league
// file keep the ensemble's own n x n block, iter-k/pool.json every candidate's row or column.
OpponentChoice LeagueRun::select_from_pool(int k) {
  const int n = cfg_.ensemble;
  load_pool(k);
  std::vector<std::unique_ptr<Policy>> keepers = frozen(Role::goalkeeper);
  for (auto& p : pool_players(Role::goalkeeper)) keepers.push_back(std::move(p));
  const TournamentResult a =
      sweep(k, "sweep", cfg_.episodes_per_pair, frozen(Role::striker), keepers);
  const TournamentResult b = sweep(k, "sweep of the pool", cfg_.episodes_per_pair,
                                   pool_players(Role::striker), frozen(Role::goalkeeper));
  OpponentChoice c;
  TournamentResult own;  // the ensemble's block
  if (root()) {
    const int S = candidates(Role::striker), G = candidates(Role::goalkeeper);
    const std::vector<double> va = selection_matrix(a), vb = selection_matrix(b);
    // the earlier agents' own pairs are never played: they choose nothing that is kept
    std::vector<double> m(size_t(S) * size_t(G), 0.0);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < G; ++j) m[size_t(i) * G + j] = va[size_t(i) * G + j];
    for (int i = n; i < S; ++i)
      for (int j = 0; j < n; ++j) m[size_t(i) * G + j] = vb[size_t(i - n) * n + j];
    // the ensemble's choices (the pool's own agents train no more)
    c = with_history(strongest_opponents(m, S, G, cfg_.strongest_opponents), S, G, k);
    own = a;
    own.goalkeepers = n;
    own.pairs.clear();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) own.pairs.push_back(a.at(i, j));
    write_matrix(fmt::format("iter-{}", k), k, own, ens_.paths[int(Role::striker)],
                 ens_.paths[int(Role::goalkeeper)]);
    nlohmann::json pool = {{"iteration", k}, {"selection", cfg_.selection}};
    for (Role role : {Role::striker, Role::goalkeeper})
      for (int o = 0; o < candidates(role); ++o)
        pool[role == Role::striker ? "strikers" : "goalkeepers"].push_back(candidate_name(role, o));
    nlohmann::json rows = nlohmann::json::array(), cols = nlohmann::json::array();
    for (int i = 0; i < n; ++i) {
      nlohmann::json row = nlohmann::json::array();
      for (int j = 0; j < G; ++j)
        row.push_back(
            {{"goal_rate", a.at(i, j).goal_rate()}, {"selection", va[size_t(i) * G + j]}});
      rows.push_back(row);
    }
    for (int j = 0; j < n; ++j) {
      nlohmann::json col = nlohmann::json::array();
      for (int i = 0; i < S; ++i) {
        const EpisodeTally& t = i < n ? a.at(i, j) : b.at(i - n, j);
        const double v = i < n ? va[size_t(i) * G + j] : vb[size_t(i - n) * n + j];
        col.push_back({{"goal_rate", t.goal_rate()}, {"selection", v}});
      }
      cols.push_back(col);
    }
    pool["ensemble_strikers_vs_every_goalkeeper"] = rows;
    pool["every_striker_vs_ensemble_goalkeepers"] = cols;
    write_text_atomic(path(fmt::format("iter-{}/pool.json", k)), pool.dump(2) + "\n");
    write_opponents(k, c);
  }
  c = ranks_->share_choice(c, n * opponents_per_agent());
  fault_point(fmt::format("sweep:{}", k), ranks_->rank());
  if (root()) save_league(k - 1, &own, &c);
  return c;
}

// The sweep that opens iteration k, its matrix and every agent's strongest opponent
// (rank 0's choice, for every rank).
OpponentChoice LeagueRun::select(int k) {
  if (pooled()) return select_from_pool(k);
  const int n = cfg_.ensemble;
  const TournamentResult r =
      sweep(k, "sweep", cfg_.episodes_per_pair, frozen(Role::striker), frozen(Role::goalkeeper));
  OpponentChoice c;
  if (root()) {
    c = with_history(strongest_opponents(selection_matrix(r), n, n, cfg_.strongest_opponents), n, n,
                     k);
    write_matrix(fmt::format("iter-{}", k), k, r, ens_.paths[int(Role::striker)],
                 ens_.paths[int(Role::goalkeeper)]);
    write_opponents(k, c);
  }
  c = ranks_->share_choice(c, n * opponents_per_agent());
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
    st.warm_done = fs::exists(path("warm-start/report.json"));
    if (cfg_.warm_start && !st.warm_done && l.iteration == 0) {
      // a warm start stopped half way, its agents in iter-0/ as far as it got (trained, not
      // yet recorded in the league file): run() does it again from the fresh agents
      for (Role role : {Role::striker, Role::goalkeeper}) {
        ens_.agents[int(role)].clear();
        ens_.paths[int(role)].clear();
        for (int i = 0; i < n; ++i) {
          ens_.agents[int(role)].push_back(fresh_agent(role, i));
          ens_.paths[int(role)].push_back(league_agent_path(0, role, i));
        }
      }
    } else {
      load_members(l);
    }
    st.done = l.iteration;
    if (!l.striker_opponents.empty()) {
      st.swept = OpponentChoice{l.striker_opponents, l.goalkeeper_opponents};
      resumed_candidates_[int(Role::goalkeeper)] = l.striker_candidates;
      resumed_candidates_[int(Role::striker)] = l.goalkeeper_candidates;
      const int entries = n * opponents_per_agent();
      if (int(st.swept->striker_opponents.size()) != entries ||
          int(st.swept->goalkeeper_opponents.size()) != entries)
        throw CheckpointError(fmt::format(
            "{}: its chosen opponents ({} and {} entries) do not match the ensemble: {} "
            "agents x (strongest_opponents {} + history_opponents {}) = {} per side; resume "
            "with the config the league was run with",
            league_file(), st.swept->striker_opponents.size(),
            st.swept->goalkeeper_opponents.size(), n, cfg_.strongest_opponents,
            cfg_.history_opponents, entries));
    }
    st.final_done = fs::exists(path("final/matrix.json"));
    st.cross_done = fs::exists(path("cross/ratings.json"));
  }
  ranks_->set_phase("start (the league state from rank 0)");
  ranks_->share_state(st, ens_, n, codec());
  return st;
}

void LeagueRun::final_sweep() {
  const TournamentResult r = sweep(cfg_.iterations + 1, "final sweep", cfg_.episodes_per_pair,
                                   frozen(Role::striker), frozen(Role::goalkeeper));
  if (!root()) return;
  // before the matrix, whose file marks the final sweep done for a resume
  final_play_style();
  write_matrix("final", cfg_.iterations + 1, r, ens_.paths[int(Role::striker)],
               ens_.paths[int(Role::goalkeeper)]);
}

// The final agents and the tracker on each side, every striker against every goalkeeper,
// counted per spawn class; the file has every pair and three pools: the final strikers
// against the final goalkeepers, each side against the other's tracker, and the trackers
// against each other (the scripted reference of the same run).
void LeagueRun::final_play_style() {
  report("play style", cfg_.iterations + 1, 2 * cfg_.ensemble + 2);
  std::vector<std::unique_ptr<Policy>> players[kNumRoles];
  std::vector<std::string> names[kNumRoles];
  for (Role role : {Role::striker, Role::goalkeeper}) {
    players[int(role)] = frozen(role);
    names[int(role)] = ens_.paths[int(role)];
    players[int(role)].push_back(
        make_policy(scripted_policy_spec(ScriptedKind::tracker), role, env_cfg_, cfg_.seed));
    names[int(role)].push_back("tracker");
  }
  TournamentOptions opt;
  opt.episodes_per_pair = cfg_.episodes_per_pair;
  opt.seed = derive_seed(cfg_.seed, SeedUse::league_sweep, uint64_t(cfg_.iterations + 2));
  opt.threads = cfg_.threads;
  opt.play_style = true;
  const int S = int(Role::striker), G = int(Role::goalkeeper), n = cfg_.ensemble;
  const TournamentResult r = run_tournament(env_cfg_, raw(players[S]), raw(players[G]), opt);
  timing_.sweep_s += r.seconds;
  PlayStyleByClass pool[2][2];  // [striker is the tracker][goalkeeper is the tracker]
  nlohmann::json pairs = nlohmann::json::array();
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const PlayStyleByClass& s = r.styles[size_t(i) * size_t(n + 1) + size_t(j)];
      pool[i == n][j == n].add(s);
      nlohmann::json p = s.to_json(r.control_hz);
      p["striker"] = names[S][size_t(i)];
      p["goalkeeper"] = names[G][size_t(j)];
      p["goal_rate"] = r.at(i, j).goal_rate();
      pairs.push_back(p);
    }
  nlohmann::json j = {
      {"episodes_per_pair", r.episodes_per_pair},
      {"definitions", "rl/agents/play_style.h; docs/league.md, \"The agents' play\""},
      {"shot_speed", kShotSpeed},
      {"final_strikers_vs_final_goalkeepers", pool[0][0].to_json(r.control_hz)},
      {"final_strikers_vs_tracker", pool[0][1].to_json(r.control_hz)},
      {"tracker_vs_final_goalkeepers", pool[1][0].to_json(r.control_hz)},
      {"tracker_vs_tracker", pool[1][1].to_json(r.control_hz)},
      {"pairs", pairs}};
  fs::create_directories(path("final"));
  write_text_atomic(path("final/play_style.json"), j.dump(2) + "\n");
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
  samples_done_ = samples_at_start_ =
      st.done * iteration_transitions(cfg_) +
      (st.warm_done
           ? int64_t(cfg_.ensemble) * cfg_.train.rollout_transitions() * warm_start_rollouts(cfg_)
           : 0);
  if (cfg_.warm_start && !st.warm_done && st.done == 0) {
    // from the fresh agents (start(): whatever a warm start stopped half way left in
    // iter-0/ is not read)
    if (!warm_start() || stopped()) return timing_;
  }
  for (int k = st.done + 1; k <= cfg_.iterations; ++k) {
    if (pooled()) load_pool(k);  // before a resumed choice's indices are read
    if (st.swept && root())
      for (Role role : {Role::striker, Role::goalkeeper}) {
        const int recorded = resumed_candidates_[int(role)];
        const int now = pooled() ? candidates(role) : 0;
        if (recorded != now)
          throw CheckpointError(fmt::format(
              "{}: its chosen opponents index {} {} candidates, this league's config gives {}; "
              "resume with the league's own config.json and files",
              league_file(), recorded == 0 ? cfg_.ensemble : recorded, role_name(role),
              now == 0 ? cfg_.ensemble : now));
      }
    if (!st.swept) {
      st.swept = select(k);
      if (stopped()) return timing_;
    }
    const std::vector<PolicySpec> opponents = chosen_opponents(*st.swept);
    if (!train(k, opponents, cfg_.rollouts_per_iteration)) return timing_;
    if (cfg_.striker_extra_rollouts_per_iteration > 0) {
      // the strikers go on against the same opponents and spawns
      if (!train(k, opponents, cfg_.striker_extra_rollouts_per_iteration, nullptr, nullptr,
                 strikers_alone_phase(cfg_.ensemble, "train: strikers")))
        return timing_;
    }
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

namespace {

// A league folder's config.json. It holds every key its writer knew, so a key it lacks came
// later, and the league played as before it: with LeagueConfig{}'s value (the table's own
// rules, no warm start, the ensemble as the pool, no mix, ...), whatever its preset does now.
LeagueConfig folder_config(const std::string& dir, const std::string& option) {
  const std::string p = (fs::path(dir) / "config.json").string();
  if (!fs::exists(p))
    throw LeagueConfigError(
        fmt::format("{} {}: no config.json there; is it a league folder?", option, dir));
  load_league_config(p, league_preset("quick"));  // the file's own errors, named
  const std::vector<uint8_t> text = read_file_bytes(p);
  nlohmann::json written = nlohmann::json::parse(text.begin(), text.end());
  const nlohmann::json before = nlohmann::json::parse(league_config_to_json(LeagueConfig{}));
  for (const auto& [key, value] : before.items())
    if (!written.contains(key)) written[key] = value;
  LeagueConfig c = parse_league_config(written.dump(), p, league_preset("quick"));
  validate(c, p);
  return c;
}

// The name of the training config's key in the messages below.
const char* const kWarmTrain = "the warm start's training config";

// The keys the warm start depends on, as JSON: the seed, the ensemble, the game, every
// warm_start* key but warm_start_train, and the warm start's own training config (train with
// warm_start_train over it, so that the same settings written either way compare equal),
// without what changes no number of it: the threads, and the keys the league sets itself or
// never reads (train.seed is the league's seed, no checkpoints are rotated, no samples count).
nlohmann::json warm_start_keys(const LeagueConfig& c, const std::string& source) {
  const nlohmann::json all = nlohmann::json::parse(league_config_to_json(c));
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [key, value] : all.items())
    if (key == "seed" || key == "ensemble" || key == "game" ||
        (key.rfind("warm_start", 0) == 0 && key != "warm_start_train"))
      out[key] = value;
  TrainConfig t = warm_start_train_config(c, source);
  const TrainConfig fixed;
  t.threads = fixed.threads, t.seed = fixed.seed, t.samples = fixed.samples;
  t.preset = fixed.preset, t.checkpoint_every_rollouts = fixed.checkpoint_every_rollouts;
  t.checkpoint_keep = fixed.checkpoint_keep;
  out[kWarmTrain] = nlohmann::json::parse(train_config_to_json(t));
  return out;
}

void copy_folder(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::copy(from, to, fs::copy_options::recursive, ec);
  if (ec)
    throw FileError(
        fmt::format("{}: cannot copy it to {}: {}", from.string(), to.string(), ec.message()));
}

// `dir` without a trailing separator ("out/" is "out").
fs::path folder_path(const std::string& dir) {
  fs::path d = fs::path(dir).lexically_normal();
  return d.has_filename() ? d : d.parent_path();
}

}  // namespace

void start_from_warm_start(const LeagueConfig& cfg, const std::string& from,
                           const std::string& dir) {
  const std::string option = "--warm-start-from";
  const LeagueConfig f = folder_config(from, option);
  if (!f.warm_start)
    throw LeagueConfigError(fmt::format(
        "{} {}: that league has no warm start (its config.json has \"warm_start\": false); "
        "give a league folder that warm-started",
        option, from));
  if (!fs::exists(fs::path(from) / "warm-start" / "report.json"))
    throw LeagueConfigError(fmt::format(
        "{} {}: its warm start has not finished (no warm-start/report.json); --resume {} "
        "finishes it",
        option, from, from));
  if (!cfg.warm_start)
    throw LeagueConfigError(fmt::format(
        "{} {}: key 'warm_start' is false in this league's config; a league from another's "
        "warm start needs \"warm_start\": true",
        option, from));
  // the first key whose value differs, named as a config file spells it
  const nlohmann::json mine = warm_start_keys(cfg, "league config"),
                       theirs = warm_start_keys(f, from + "/config.json");
  for (const auto& [key, value] : theirs.items()) {
    if (mine.at(key) == value) continue;
    std::string name = "key '" + key + "'", here = mine.at(key).dump(), there = value.dump();
    if (key == kWarmTrain)
      for (const auto& [k, v] : value.items()) {
        if (mine.at(key).at(k) == v) continue;
        // warm_start_train's key where either config sets it there, else train's
        const bool over = nlohmann::json::parse(cfg.warm_start_train).contains(k) ||
                          nlohmann::json::parse(f.warm_start_train).contains(k);
        name = fmt::format("key '{}.{}' ({})", over ? "warm_start_train" : "train", k, kWarmTrain);
        here = mine.at(key).at(k).dump(), there = v.dump();
        break;
      }
    throw LeagueConfigError(
        fmt::format("{} {}: {} is {} there and {} in this league's config, so its warm start "
                    "is not the one this config makes; give the same value, or start the "
                    "league without {}",
                    option, from, name, there, here, option));
  }
  if (fs::exists(dir) && !fs::is_empty(dir))
    throw LeagueConfigError(
        fmt::format("{}: the folder is not empty; give a new --out for a league from {}'s warm "
                    "start",
                    dir, from));
  // everything in a folder of its own first, moved to `dir` when complete, so that a crash
  // leaves no half-copied league there (the next start removes the leftover)
  const fs::path target = folder_path(dir);
  fs::path tmp = target;
  tmp += ".warm-start-from.tmp";
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  copy_folder(fs::path(from) / "iter-0", tmp / "iter-0");
  copy_folder(fs::path(from) / "warm-start", tmp / "warm-start");
  write_text_atomic((tmp / "config.json").string(), league_config_to_json(cfg) + "\n");
  LeagueCheckpoint l;
  l.iteration = 0;
  const std::string league_file = (tmp / "league.league").string();
  for (int i = 0; i < cfg.ensemble; ++i)
    for (Role role : {Role::striker, Role::goalkeeper}) {
      const std::string file = (tmp / league_agent_path(0, role, i)).string();
      load_agent_checkpoint(file);  // its own checks
      (role == Role::striker ? l.strikers : l.goalkeepers)
          .push_back(make_league_member(league_file, file));
    }
  l.config_json = league_config_to_json(cfg);
  save_league_checkpoint(l, league_file);
  if (fs::exists(target)) fs::remove(target);  // empty, checked above
  fs::rename(tmp, target);
}

LeagueTiming run_league(const LeagueConfig& cfg, const std::string& dir, bool resume,
                        const std::function<void(const LeagueProgress&)>& progress,
                        const std::atomic<bool>* stop) {
  std::unique_ptr<LeagueExchange> ranks = make_league_exchange();
  LeagueConfig c = cfg;
  if (ranks->root()) {
    if (resume)
      c = folder_config(dir, "--resume");  // validated, naming the file
    else
      validate(c, "league config");
  }
  // rank 0's config (its config.json on a resume) for every rank, threads per rank included
  const std::string text = ranks->share_config(league_config_to_json(c));
  if (!ranks->root())
    c = parse_league_config(text, "the league config from rank 0", league_preset("quick"));
  LeagueRun run(c, dir, std::move(ranks), progress, stop);
  return run.run(resume);
}

}  // namespace foos
