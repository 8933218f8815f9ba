#include "rl/league/league.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/agent_policy.h"
#include "rl/agents/episode_runner.h"
#include "rl/agents/stats.h"
#include "rl/distributed/mpi_world.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/clock.h"
#include "rl/files/file_io.h"
#include "rl/nets/seeds.h"
#include "rl/train/learner.h"
#include "rl/train/train_progress.h"
#include "rl/train/trainer.h"

namespace foos {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// Fault injection for the tests of resume (docs/league.md): with FOOS_LEAGUE_KILL_AT set to
// a point's name ("sweep:K" after the sweep of iteration K wrote its matrix, "train:K:R"
// before rollout R of iteration K's training), the process kills itself there with SIGKILL,
// as a crash or kill -9 would. FOOS_LEAGUE_HANG_AT makes it stop answering there instead (it
// sleeps), as a rank cut off from the others would; FOOS_LEAGUE_FAULT_RANK limits both to
// one rank of a distributed league (docs/distributed.md).
void fault_point(const std::string& where) {
  static const char* kill_at = std::getenv("FOOS_LEAGUE_KILL_AT");
  static const char* hang_at = std::getenv("FOOS_LEAGUE_HANG_AT");
  static const char* rank = std::getenv("FOOS_LEAGUE_FAULT_RANK");
  const bool kill = kill_at && where == kill_at, hang = hang_at && where == hang_at;
  if (!kill && !hang) return;
  if (rank && std::atoi(rank) != MpiWorld::world().rank()) return;
  if (kill) std::raise(SIGKILL);
  for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
}

// A slower machine, for the tests of the speed-proportional split: FOOS_LEAGUE_SLOW_RANK=R:S
// makes rank R sleep S seconds before each of its training rollouts (its measured speed
// drops accordingly).
void slow_point() {
  static const char* slow = std::getenv("FOOS_LEAGUE_SLOW_RANK");
  if (!slow) return;
  const char* colon = std::strchr(slow, ':');
  if (!colon || std::atoi(slow) != MpiWorld::world().rank()) return;
  std::this_thread::sleep_for(std::chrono::duration<double>(std::atof(colon + 1)));
}

// The fields of a tally in a message.
void put(ByteWriter& w, const EpisodeTally& t) {
  for (int64_t v : {t.episodes, t.goals, t.behind_striker, t.stopped, t.timeouts, t.steps_sum})
    w.u64(uint64_t(v));
  for (double v : t.return_sum) w.f64(v);
}
EpisodeTally get_tally(ByteReader& r) {
  EpisodeTally t;
  for (int64_t* v :
       {&t.episodes, &t.goals, &t.behind_striker, &t.stopped, &t.timeouts, &t.steps_sum})
    *v = int64_t(r.u64());
  for (double& v : t.return_sum) v = r.f64();
  return t;
}

// ---- config ------------------------------------------------------------------------------

struct Key {
  const char* name;
  const char* doc;
};
template <class C, class F>
void visit(C& c, F&& f) {
  f(Key{"ensemble", "n: strikers and goalkeepers in the ensemble"}, c.ensemble);
  f(Key{"iterations", "N: league iterations (sweep, opponent selection, training)"}, c.iterations);
  f(Key{"rollouts_per_iteration",
        "l: rollouts each agent trains per iteration (of train.num_envs * train.n_steps_per_env "
        "transitions)"},
    c.rollouts_per_iteration);
  f(Key{"episodes_per_pair",
        "m: episodes per striker-goalkeeper pair in the sweep (rounded up "
        "to even: one spawn on each side per environment)"},
    c.episodes_per_pair);
  f(Key{"cross_episodes_per_pair",
        "episodes per pair of the cross-iteration tournament after the last iteration (0: none)"},
    c.cross_episodes_per_pair);
  f(Key{"selection",
        "what makes an opponent the strongest: `return` (the paper: the striker's mean return "
        "in the sweep) or `goal_rate` (goals only; the shaping cannot reward a stalled ball)"},
    c.selection);
  f(Key{"seed", "seed of the agents' initialisation, the sweeps and the training batches"}, c.seed);
  f(Key{"threads", "worker threads (simulation, the agents' updates)"}, c.threads);
}

}  // namespace

const std::vector<std::string>& league_preset_names() {
  static const std::vector<std::string> names = {"quick", "fast", "paper"};
  return names;
}

LeagueConfig league_preset(const std::string& name) {
  LeagueConfig c;
  c.preset = name;
  if (name == "paper") {
    // Table 4 with section 4.4's final choice (lr 3e-4, [128, 128]): rollouts of 2048
    // transitions of one environment, minibatch 64, 10 epochs; l = 1200, m = 100.
    c.train = train_preset("paper");
    c.rollouts_per_iteration = 1200;
  } else if (name == "fast" || name == "quick") {
    // The throughput PPO settings (64 environments x 128 steps = 8192 transitions per rollout,
    // minibatch 1024, 5 epochs, lr 1e-3): 300 of its rollouts are the paper's 1200 x 2048
    // samples per agent and iteration; quick trains half of that (3.5 minutes here).
    c.train = train_preset("throughput");
    c.rollouts_per_iteration = name == "fast" ? 300 : 150;
  } else {
    std::string all;
    for (const auto& n : league_preset_names()) all += (all.empty() ? "" : ", ") + n;
    throw LeagueConfigError(fmt::format("unknown league preset '{}'; use one of {}", name, all));
  }
  c.train.env_task = "game";
  c.train.checkpoint_every_rollouts = 0;
  return c;
}

void validate(const LeagueConfig& c, const std::string& source) {
  auto need = [&](bool ok, const char* key, const std::string& what) {
    if (!ok) throw LeagueConfigError(fmt::format("{}: key '{}': {}", source, key, what));
  };
  need(c.ensemble >= 1 && c.ensemble <= 64, "ensemble", "must be in [1, 64] agents per role");
  need(c.iterations >= 1, "iterations", "must be >= 1");
  need(c.rollouts_per_iteration >= 1, "rollouts_per_iteration", "must be >= 1");
  need(c.selection == "return" || c.selection == "goal_rate", "selection",
       "use return (the paper) or goal_rate, got '" + c.selection + "'");
  need(c.episodes_per_pair >= 1, "episodes_per_pair", "must be >= 1 (the sweep plays each pair)");
  need(c.cross_episodes_per_pair >= 0, "cross_episodes_per_pair", "must be >= 0 (0: none)");
  need(c.threads >= 1 && c.threads <= 1024, "threads", "must be in [1, 1024]");
  need(int64_t(c.ensemble) * 2 * c.train.num_envs <= (1 << 22), "train.num_envs",
       "2 x ensemble x num_envs environments must fit one batch (<= 4194304)");
  try {
    TrainConfig t = c.train;
    t.task = "striker";
    foos::validate(t, source + " (train)");
  } catch (const TrainConfigError& e) {
    throw LeagueConfigError(e.what());
  }
}

LeagueConfig parse_league_config(const std::string& text, const std::string& source,
                                 const LeagueConfig& base) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw LeagueConfigError(fmt::format("{}: not valid JSON: {}", source, e.what()));
  }
  if (!j.is_object())
    throw LeagueConfigError(fmt::format("{}: the league config must be a JSON object", source));
  LeagueConfig c = base;
  if (j.contains("preset")) {
    if (!j["preset"].is_string())
      throw LeagueConfigError(fmt::format("{}: key 'preset' must be a string", source));
    try {
      c = league_preset(j["preset"].get<std::string>());
    } catch (const LeagueConfigError& e) {
      throw LeagueConfigError(fmt::format("{}: key 'preset': {}", source, e.what()));
    }
  }
  std::string names = "preset, train";
  visit(c, [&](const Key& k, auto&) { names += std::string(", ") + k.name; });
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = it.key() == "preset" || it.key() == "train";
    visit(c, [&](const Key& k, auto&) { known |= it.key() == k.name; });
    if (!known)
      throw LeagueConfigError(
          fmt::format("{}: unknown key '{}'; known keys: {}", source, it.key(), names));
  }
  visit(c, [&](const Key& k, auto& v) {
    if (!j.contains(k.name)) return;
    using V = std::decay_t<decltype(v)>;
    const json& x = j[k.name];
    const bool ok = std::is_same_v<V, std::string> ? x.is_string()
                    : std::is_same_v<V, uint64_t>  ? x.is_number_unsigned()
                                                   : x.is_number_integer();
    if (!ok)
      throw LeagueConfigError(fmt::format("{}: key '{}' must be {}, got {}", source, k.name,
                                          std::is_same_v<V, std::string> ? "a string"
                                          : std::is_same_v<V, uint64_t>  ? "an unsigned integer"
                                                                         : "an integer",
                                          x.dump()));
    v = x.get<V>();
  });
  if (j.contains("train")) {
    if (!j["train"].is_object())
      throw LeagueConfigError(fmt::format(
          "{}: key 'train' must be an object of training-config keys (docs/training.md)", source));
    try {
      c.train = parse_train_config(j["train"].dump(), source + " (train)", c.train);
    } catch (const TrainConfigError& e) {
      throw LeagueConfigError(e.what());
    }
  }
  validate(c, source);
  return c;
}

LeagueConfig load_league_config(const std::string& path, const LeagueConfig& base) {
  std::ifstream f(path);
  if (!f) throw LeagueConfigError(fmt::format("{}: cannot open the league config", path));
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_league_config(ss.str(), path, base);
}

std::string league_config_to_json(const LeagueConfig& cfg) {
  LeagueConfig c = cfg;
  json j;
  j["preset"] = c.preset;
  visit(c, [&](const Key& k, auto& v) { j[k.name] = v; });
  j["train"] = json::parse(train_config_to_json(c.train));
  return j.dump(2);
}

EnvConfig league_env_config(const LeagueConfig& cfg) {
  TrainConfig t = cfg.train;
  t.task = "goalkeeper";  // the game with both rods and the opponent channel
  t.opponent = "tracker";
  t.env_task = "game";
  return make_env_config(t);
}

std::string league_agent_path(int iteration, Role role, int index) {
  return fmt::format("iter-{}/{}s/{}-{}.ckpt", iteration, role_name(role), role_name(role), index);
}

// ---- the run -------------------------------------------------------------------------------

namespace {

// One side's ensemble in memory, with the files they came from.
struct Ensemble {
  std::vector<Agent> agents[kNumRoles];
  std::vector<std::string> paths[kNumRoles];  // relative to the league folder
};

class LeagueRun {
 public:
  LeagueRun(LeagueConfig cfg, std::string dir,
            const std::function<void(const LeagueProgress&)>& progress,
            const std::atomic<bool>* stop)
      : cfg_(std::move(cfg)),
        dir_(std::move(dir)),
        progress_(progress),
        comm_(MpiWorld::world()),
        // Ctrl-C under mpirun ends every rank; a stop flag seen by one rank only would leave
        // the others waiting
        stop_(comm_.distributed() ? nullptr : stop),
        env_cfg_(league_env_config(cfg_)),
        arena_(cfg_.threads),
        speeds_(size_t(comm_.size()), 1.0) {
    for (Channel c : env_cfg_.effective_channels()) channels_.push_back(channel_name(c));
    for (Role r : {Role::goalkeeper, Role::striker})
      obs_dim_[int(r)] = observation_dim(env_cfg_, r);
    const int n = cfg_.ensemble;
    samples_total_ = int64_t(2) * n * cfg_.iterations * cfg_.rollouts_per_iteration *
                     cfg_.train.rollout_transitions();
  }

  LeagueTiming run(bool resume);

 private:
  // This phase's split of `count` items (learners, sweep pairs) over the ranks: in proportion
  // to the learner samples per second each rank reached in the last training phase (equal
  // before the first); rank 0 measures and broadcasts, so every rank cuts the same blocks.
  std::vector<std::pair<int, int>> blocks(int count) const {
    return speed_blocks(
        count, comm_.split_by_speed() ? speeds_ : std::vector<double>(speeds_.size(), 1.0));
  }
  std::string path(const std::string& rel) const { return (fs::path(dir_) / rel).string(); }
  bool root() const { return comm_.rank() == 0; }
  std::vector<uint8_t> agent_bytes(const Agent& a, Role role) const {
    return serialize_agent_checkpoint(checkpoint_of(a, role, ""), "an agent sent to the ranks");
  }
  static Agent agent_from(const std::vector<uint8_t>& b, const std::string& name) {
    return from_checkpoint(parse_agent_checkpoint(b.data(), b.size(), name), name);
  }
  struct Resumed {
    int done = 0;
    std::optional<OpponentChoice> swept;
    bool final_done = false, cross_done = false;
  };
  Resumed share_state(Resumed s);
  OpponentChoice share_choice(const OpponentChoice& c);
  std::string league_file() const { return path("league.league"); }
  bool stopped() const { return stop_ && stop_->load(); }
  TrainConfig agent_train_config(Role role, const std::string& opponent) const;
  Agent fresh_agent(Role role, int index) const;
  AgentCheckpoint checkpoint_of(const Agent& a, Role role, const std::string& opponent) const;
  void save_agents(int iteration, const std::vector<std::string>* opponents);
  void load_members(const LeagueCheckpoint& l);
  void save_league(int iteration, const TournamentResult* sweep, const OpponentChoice* choice);
  TournamentResult sweep(int iteration, const std::string& phase, int episodes,
                         const std::vector<std::unique_ptr<Policy>>& strikers,
                         const std::vector<std::unique_ptr<Policy>>& goalkeepers);
  std::vector<std::unique_ptr<Policy>> frozen(Role role) const;
  void write_matrix(const std::string& folder, int iteration, const TournamentResult& r,
                    const std::vector<std::string>& striker_names,
                    const std::vector<std::string>& goalkeeper_names);
  bool train(int iteration, const OpponentChoice& choice);
  void cross_iteration();
  void report(const std::string& phase, int iteration, int agents);

  LeagueConfig cfg_;
  std::string dir_;
  const std::function<void(const LeagueProgress&)>& progress_;
  MpiWorld& comm_;
  const std::atomic<bool>* stop_;
  EnvConfig env_cfg_;
  std::vector<std::string> channels_;
  int obs_dim_[kNumRoles] = {0, 0};
  tbb::task_arena arena_;
  Ensemble ens_;
  std::vector<double> speeds_;  // per rank, learner samples per second (all 1: not measured)
  bool speeds_measured_ = false;
  LeagueTiming timing_;
  int64_t samples_total_ = 0, samples_done_ = 0, samples_at_start_ = 0;
  Clock::time_point start_ = Clock::now();
};

void LeagueRun::report(const std::string& phase, int iteration, int agents) {
  comm_.set_phase(fmt::format("{} of iteration {}", phase, iteration));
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

TrainConfig LeagueRun::agent_train_config(Role role, const std::string& opponent) const {
  TrainConfig t = cfg_.train;
  t.task = role_name(role);
  t.opponent = opponent.empty() ? "tracker" : opponent;
  t.env_task = "game";
  t.seed = cfg_.seed;
  t.threads = cfg_.threads;
  return t;
}

Agent LeagueRun::fresh_agent(Role role, int index) const {
  TrainConfig t = agent_train_config(role, "");
  const TrainTask task = resolve_task(t);
  const AgentSpec spec = make_agent_spec(t, task, obs_dim_[int(role)], channels_);
  return Agent(spec,
               derive_seed(cfg_.seed, SeedUse::league_agent, uint64_t(int(role) * 1000 + index)));
}

AgentCheckpoint LeagueRun::checkpoint_of(const Agent& a, Role role,
                                         const std::string& opponent) const {
  return to_checkpoint(a, train_config_to_json(agent_train_config(role, opponent)),
                       config_to_json(env_cfg_));
}

void LeagueRun::save_agents(int iteration, const std::vector<std::string>* opponents) {
  for (Role role : {Role::striker, Role::goalkeeper}) {
    const int r = int(role);
    ens_.paths[r].clear();
    for (int i = 0; i < cfg_.ensemble; ++i) {
      const std::string rel = league_agent_path(iteration, role, i);
      ens_.paths[r].push_back(rel);
      if (!root()) continue;  // rank 0 owns the folder
      fs::create_directories(fs::path(path(rel)).parent_path());
      const std::string opp = opponents ? opponents[r][size_t(i)] : "";
      save_agent_checkpoint(checkpoint_of(ens_.agents[r][size_t(i)], role, opp), path(rel));
    }
  }
}

void LeagueRun::save_league(int iteration, const TournamentResult* sweep,
                            const OpponentChoice* choice) {
  LeagueCheckpoint l;
  l.iteration = iteration;
  for (int i = 0; i < cfg_.ensemble; ++i) {
    l.strikers.push_back(
        make_league_member(league_file(), path(ens_.paths[int(Role::striker)][size_t(i)])));
    l.goalkeepers.push_back(
        make_league_member(league_file(), path(ens_.paths[int(Role::goalkeeper)][size_t(i)])));
  }
  if (sweep) {
    l.striker_return = sweep->striker_return();
    l.goal_rate = sweep->goal_rate();
    l.behind_striker_rate = sweep->behind_striker_rate();
    l.episodes_per_pair = sweep->episodes_per_pair;
  }
  if (choice) {
    l.striker_opponents = choice->striker_opponents;
    l.goalkeeper_opponents = choice->goalkeeper_opponents;
  }
  l.config_json = league_config_to_json(cfg_);
  save_league_checkpoint(l, league_file());
}

void LeagueRun::load_members(const LeagueCheckpoint& l) {
  if (int(l.strikers.size()) != cfg_.ensemble || int(l.goalkeepers.size()) != cfg_.ensemble)
    throw CheckpointError(fmt::format(
        "{}: holds {} strikers and {} goalkeepers, the config an ensemble of {}; resume with the "
        "league's own config.json",
        league_file(), l.strikers.size(), l.goalkeepers.size(), cfg_.ensemble));
  for (Role role : {Role::striker, Role::goalkeeper}) {
    const int r = int(role);
    ens_.agents[r].clear();
    ens_.paths[r].clear();
    for (const LeagueMember& m : role == Role::striker ? l.strikers : l.goalkeepers) {
      const AgentCheckpoint ck = load_league_member(league_file(), m);
      const std::string file = league_member_path(league_file(), m);
      expect_observation_spec(ck, role_name(role), channels_, obs_dim_[int(role)], file);
      ens_.agents[r].push_back(from_checkpoint(ck, file));
      ens_.paths[r].push_back(m.path);
    }
  }
}

std::vector<std::unique_ptr<Policy>> LeagueRun::frozen(Role role) const {
  std::vector<std::unique_ptr<Policy>> out;
  const int r = int(role);
  for (size_t i = 0; i < ens_.agents[r].size(); ++i)
    out.push_back(std::make_unique<AgentPolicy>(ens_.agents[r][i], ens_.paths[r][i], 0, true));
  return out;
}

std::vector<Policy*> raw(const std::vector<std::unique_ptr<Policy>>& v) {
  std::vector<Policy*> out;
  for (const auto& p : v) out.push_back(p.get());
  return out;
}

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
  if (!comm_.distributed()) {
    TournamentResult r = run_tournament(env_cfg_, raw(strikers), raw(goalkeepers), opt);
    timing_.sweep_s += r.seconds;
    return r;
  }
  // this rank's contiguous block of pairs, its batch numbered as in the whole sweep; the
  // tallies go to rank 0 (the others get the result's shape and no pairs)
  const auto start = Clock::now();
  const int pairs = int(strikers.size() * goalkeepers.size());
  const auto split = blocks(pairs);
  const auto [b, e] = split[size_t(comm_.rank())];
  TournamentResult r = run_tournament_slice(env_cfg_, raw(strikers), raw(goalkeepers), opt, b, e);
  ByteWriter w;
  w.u64(uint64_t(r.env_steps));
  for (const EpisodeTally& t : r.pairs) put(w, t);
  const auto all = comm_.gather(w.out());
  r.pairs.clear();
  r.env_steps = 0;
  for (size_t k = 0; k < all.size(); ++k) {
    ByteReader in(all[k], fmt::format("{} tallies from rank {}", phase, k));
    r.env_steps += int64_t(in.u64());
    const auto [kb, ke] = split[k];
    for (int p = kb; p < ke; ++p) r.pairs.push_back(get_tally(in));
  }
  r.seconds = seconds_since(start);
  timing_.sweep_s += r.seconds;
  return r;
}

LeagueRun::Resumed LeagueRun::share_state(Resumed s) {
  if (!comm_.distributed()) return s;
  const int n = cfg_.ensemble;
  ByteWriter w;
  if (root()) {
    w.u64(uint64_t(s.done));
    w.u64(s.swept ? 1 : 0);
    if (s.swept)
      for (int i = 0; i < n; ++i)
        w.u64(uint64_t(s.swept->striker_opponents[size_t(i)])),
            w.u64(uint64_t(s.swept->goalkeeper_opponents[size_t(i)]));
    w.u64(s.final_done), w.u64(s.cross_done);
    for (Role role : {Role::striker, Role::goalkeeper})
      for (int i = 0; i < n; ++i) {
        w.str(ens_.paths[int(role)][size_t(i)]);
        w.bytes(agent_bytes(ens_.agents[int(role)][size_t(i)], role));
      }
  }
  comm_.broadcast(w.out());
  if (root()) return s;
  ByteReader in(w.out(), "the league state from rank 0");
  s.done = int(in.u64());
  s.swept.reset();
  if (in.u64()) {
    s.swept = OpponentChoice{};
    for (int i = 0; i < n; ++i)
      s.swept->striker_opponents.push_back(int(in.u64())),
          s.swept->goalkeeper_opponents.push_back(int(in.u64()));
  }
  s.final_done = in.u64() != 0;
  s.cross_done = in.u64() != 0;
  for (Role role : {Role::striker, Role::goalkeeper}) {
    ens_.agents[int(role)].clear();
    ens_.paths[int(role)].clear();
    for (int i = 0; i < n; ++i) {
      ens_.paths[int(role)].push_back(in.str());
      ens_.agents[int(role)].push_back(agent_from(in.bytes(), ens_.paths[int(role)].back()));
    }
  }
  return s;
}

OpponentChoice LeagueRun::share_choice(const OpponentChoice& c) {
  if (!comm_.distributed()) return c;
  ByteWriter w;
  if (root())
    for (int i = 0; i < cfg_.ensemble; ++i)
      w.u64(uint64_t(c.striker_opponents[size_t(i)])),
          w.u64(uint64_t(c.goalkeeper_opponents[size_t(i)]));
  comm_.broadcast(w.out());
  ByteReader in(w.out(), "the chosen opponents from rank 0");
  OpponentChoice out;
  for (int i = 0; i < cfg_.ensemble; ++i)
    out.striker_opponents.push_back(int(in.u64())),
        out.goalkeeper_opponents.push_back(int(in.u64()));
  return out;
}

void LeagueRun::write_matrix(const std::string& folder, int iteration, const TournamentResult& r,
                             const std::vector<std::string>& sn,
                             const std::vector<std::string>& gn) {
  fs::create_directories(path(folder));
  json j;
  j["iteration"] = iteration;
  j["episodes_per_pair"] = r.episodes_per_pair;
  j["strikers"] = sn;
  j["goalkeepers"] = gn;
  std::string csv =
      "striker,goalkeeper,mean_return,goal_rate,goal_rate_lo,goal_rate_hi,behind_striker_rate,"
      "mean_episode_steps,episodes\n";
  json pairs = json::array(), ret = json::array(), goal = json::array();
  for (int i = 0; i < r.strikers; ++i) {
    json rr = json::array(), gr = json::array();
    for (int k = 0; k < r.goalkeepers; ++k) {
      const EpisodeTally& t = r.at(i, k);
      json p = pair_summary(t);
      const double lo = p["goal_rate_ci95"][0], hi = p["goal_rate_ci95"][1];
      p["striker"] = i;
      p["goalkeeper"] = k;
      pairs.push_back(p);
      rr.push_back(t.mean_return(Role::striker));
      gr.push_back(t.goal_rate());
      csv += fmt::format("{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{}\n", i, k,
                         t.mean_return(Role::striker), t.goal_rate(), lo, hi,
                         t.behind_striker_rate(), t.mean_episode_steps(), t.episodes);
    }
    ret.push_back(rr);
    goal.push_back(gr);
  }
  j["pairs"] = pairs;
  j["striker_return"] = ret;
  j["goal_rate"] = goal;
  write_text_atomic(path(folder + "/matrix.json"), j.dump(2) + "\n");
  write_text_atomic(path(folder + "/matrix.csv"), csv);
}

// All 2n agents of an iteration train at once, each against its opponent frozen: one batch,
// one match per learner (strikers' matches first), the updates in parallel. Each match has
// its own frozen opponent policy, its sampling stream seeded from (league seed, iteration,
// match): a match's draws do not depend on which other matches share its batch, so a
// distributed league (each rank a contiguous block of the matches, its batch numbered as in
// the whole one) trains the same agents as one process.
bool LeagueRun::train(int iteration, const OpponentChoice& choice) {
  const int n = cfg_.ensemble, E = cfg_.train.num_envs, T = cfg_.train.n_steps_per_env;
  const int L = 2 * n;
  report("train", iteration, L);
  const auto split = blocks(L);
  const auto [b, e] = split[size_t(comm_.rank())];
  if (comm_.distributed() && comm_.split_by_speed() && root() && progress_) {
    std::string s;
    for (size_t q = 0; q < split.size(); ++q)
      s += fmt::format("{}rank {}: {} ({})", q ? ", " : "", q, split[q].second - split[q].first,
                       !speeds_measured_ ? std::string("not measured yet")
                                         : fmt::format("{:.0f} samples/s", speeds_[q]));
    fmt::print(stderr, "foos league: iteration {}, learners per rank by measured speed: {}\n",
               iteration, s);
  }
  const auto train_start = Clock::now();
  const int M = e - b;  // this rank's learners: matches [b, e) of the whole batch
  std::vector<std::unique_ptr<Policy>> opponents;
  std::vector<std::unique_ptr<Learner>> learners;
  std::vector<Match> matches;
  const PpoConfig ppo = make_ppo_config(agent_train_config(Role::striker, ""));
  for (int j = 0; j < M; ++j) {
    const int k = b + j;
    const Role role = k < n ? Role::striker : Role::goalkeeper;
    const int i = k < n ? k : k - n;
    learners.push_back(std::make_unique<Learner>(ens_.agents[int(role)][size_t(i)], role, j, j * E,
                                                 E, T, ppo, cfg_.train.gamma,
                                                 cfg_.train.gae_lambda));
    // the opponent as it entered the iteration, frozen (sampled unless
    // opponent_deterministic)
    const Role opp_role = role == Role::striker ? Role::goalkeeper : Role::striker;
    const int o = role == Role::striker ? choice.striker_opponents[size_t(i)]
                                        : choice.goalkeeper_opponents[size_t(i)];
    opponents.push_back(std::make_unique<AgentPolicy>(
        ens_.agents[int(opp_role)][size_t(o)], ens_.paths[int(opp_role)][size_t(o)],
        derive_seed(cfg_.seed, SeedUse::league_frozen, uint64_t(iteration) * 1000 + uint64_t(k)),
        cfg_.train.opponent_deterministic));
    Match m{j * E, E, nullptr, nullptr};
    (role == Role::striker ? m.striker : m.goalkeeper) = learners.back()->policy();
    (role == Role::striker ? m.goalkeeper : m.striker) = opponents.back().get();
    matches.push_back(m);
  }
  std::vector<std::string> csv(size_t(M), kProgressCsvHeader);
  if (M > 0) {
    BatchEnv env(env_cfg_, M * E,
                 derive_seed(cfg_.seed, SeedUse::league_train, uint64_t(iteration)), cfg_.threads,
                 b * E);
    EpisodeRunner runner(env, matches);
    runner.reset();
    for (auto& l : learners) l->first_observation(runner.obs(l->role()));
    AlignedVector<float> final_obs[kNumRoles];
    for (int r = 0; r < kNumRoles; ++r)
      final_obs[r].assign(size_t(M) * E * env.obs_dim(Role(r)), 0.0f);
    std::vector<PpoMetrics> metrics(static_cast<size_t>(M));
    const auto phase_start = Clock::now();
    auto each = [&](auto&& f) {
      arena_.execute([&] { tbb::parallel_for(0, M, [&](int j) { f(*learners[size_t(j)], j); }); });
    };
    for (int rollout = 0; rollout < cfg_.rollouts_per_iteration; ++rollout) {
      if (stopped()) return false;
      fault_point(fmt::format("train:{}:{}", iteration, rollout));
      slow_point();
      runner.clear_tallies();
      double sim_s = 0, inference_s = 0;
      for (int t = 0; t < T; ++t) {
        const auto t0 = Clock::now();
        for (auto& l : learners) l->begin_step(t);
        runner.act();
        const auto t1 = Clock::now();
        StepOutputs out;
        for (int r = 0; r < kNumRoles; ++r) out.final_obs[r] = final_obs[r].data();
        runner.step(out);
        const auto t2 = Clock::now();
        each([&](Learner& l, int) { l.end_step(t, runner, final_obs[int(l.role())].data()); });
        sim_s += std::chrono::duration<double>(t2 - t1).count();
        inference_s += std::chrono::duration<double>(t1 - t0).count() + seconds_since(t2);
      }
      const auto u0 = Clock::now();
      each([&](Learner& l, int j) {
        l.finish_collection();
        metrics[size_t(j)] = l.update();
      });
      const double update_s = seconds_since(u0);
      timing_.sim_s += sim_s, timing_.inference_s += inference_s, timing_.update_s += update_s;
      for (int j = 0; j < M; ++j) {
        Learner& l = *learners[size_t(j)];
        RolloutReport r;
        r.samples = l.agent().samples;
        r.rollouts = l.agent().rollouts;
        r.rollout_samples = int64_t(T) * E;
        r.wall_s = seconds_since(phase_start);
        r.episodes = runner.tally(j);
        r.ep_rew_mean = l.ep_rew_mean();
        r.ep_len_mean = l.ep_len_mean();
        r.ppo = metrics[size_t(j)];
        // the batch's split, shared by its learners
        r.sim_s = sim_s / M, r.inference_s = inference_s / M, r.update_s = update_s / M;
        csv[size_t(j)] += progress_csv_row(r, l.role());
      }
      // progress counts the whole league's learners (the ranks train in lockstep)
      samples_done_ += int64_t(L) * T * E;
      timing_.samples += int64_t(L) * T * E;
      report("train", iteration, L);
    }
  }
  // the iteration's agents and their progress: from every rank to rank 0, and the agents
  // from rank 0 to every rank
  std::vector<std::string> csv_all(static_cast<size_t>(L));
  auto place = [&](int k, Agent a) {
    ens_.agents[k < n ? int(Role::striker) : int(Role::goalkeeper)][size_t(k < n ? k : k - n)] =
        std::move(a);
  };
  if (!comm_.distributed()) {
    for (int k = 0; k < L; ++k)
      place(k, learners[size_t(k)]->agent()), csv_all[size_t(k)] = csv[size_t(k)];
  } else {
    report("train results", iteration, L);
    const double train_s = seconds_since(train_start);
    ByteWriter w;
    w.f64(M > 0 ? double(M) * cfg_.rollouts_per_iteration * T * E / std::max(train_s, 1e-9) : 0.0);
    for (int j = 0; j < M; ++j) {
      w.bytes(agent_bytes(learners[size_t(j)]->agent(), learners[size_t(j)]->role()));
      w.str(csv[size_t(j)]);
    }
    const auto all = comm_.gather(w.out());
    ByteWriter agents;
    std::vector<double> speeds = speeds_;
    for (size_t q = 0; q < all.size(); ++q) {  // rank 0 only
      ByteReader in(all[q], fmt::format("the agents trained by rank {}", q));
      if (const double v = in.f64(); v > 0) speeds[q] = v;  // a rank without learners keeps its
      const auto [qb, qe] = split[q];
      for (int k = qb; k < qe; ++k) {
        agents.bytes(in.bytes());
        csv_all[size_t(k)] = in.str();
      }
    }
    for (double v : speeds) agents.f64(v);
    comm_.broadcast(agents.out());
    ByteReader in(agents.out(), "the trained agents from rank 0");
    for (int k = 0; k < L; ++k)
      place(k,
            agent_from(in.bytes(), fmt::format("trained agent {} of iteration {}", k, iteration)));
    for (double& v : speeds_) v = in.f64();
    speeds_measured_ = true;
  }
  std::vector<std::string> opp[kNumRoles];
  for (int i = 0; i < n; ++i) {
    opp[int(Role::striker)].push_back(
        ens_.paths[int(Role::goalkeeper)][size_t(choice.striker_opponents[size_t(i)])]);
    opp[int(Role::goalkeeper)].push_back(
        ens_.paths[int(Role::striker)][size_t(choice.goalkeeper_opponents[size_t(i)])]);
  }
  save_agents(iteration, opp);
  if (!root()) return true;
  const std::string progress_dir = fmt::format("iter-{}/progress", iteration);
  fs::create_directories(path(progress_dir));
  for (int k = 0; k < L; ++k) {
    const Role role = k < n ? Role::striker : Role::goalkeeper;
    write_text_atomic(
        path(fmt::format("{}/{}-{}.csv", progress_dir, role_name(role), k < n ? k : k - n)),
        csv_all[size_t(k)]);
  }
  return true;
}

void LeagueRun::cross_iteration() {
  // every iteration's agents, from their files, and the scripted baselines
  std::vector<std::unique_ptr<Policy>> s, g;
  std::vector<std::string> sn, gn;
  std::vector<int> si, gi;  // iteration of each entry (-1: scripted)
  // distributed: rank 0 sends every file's bytes
  ByteWriter files;
  if (comm_.distributed() && root())
    for (int k = 0; k <= cfg_.iterations; ++k)
      for (Role role : {Role::striker, Role::goalkeeper})
        for (int i = 0; i < cfg_.ensemble; ++i)
          files.bytes(read_file_bytes(path(league_agent_path(k, role, i))));
  comm_.set_phase("cross-iteration agents");
  comm_.broadcast(files.out());
  ByteReader in(files.out(), "the agents of every iteration from rank 0");
  for (int k = 0; k <= cfg_.iterations; ++k)
    for (Role role : {Role::striker, Role::goalkeeper})
      for (int i = 0; i < cfg_.ensemble; ++i) {
        const std::string rel = league_agent_path(k, role, i);
        std::unique_ptr<Policy> p;
        if (!comm_.distributed()) {
          p = make_agent_policy(path(rel), role, env_cfg_, 0, true);
        } else {
          const std::vector<uint8_t> b = in.bytes();
          const AgentCheckpoint ck = parse_agent_checkpoint(b.data(), b.size(), path(rel));
          expect_observation_spec(ck, role_name(role), channels_, obs_dim_[int(role)], path(rel));
          p = std::make_unique<AgentPolicy>(from_checkpoint(ck, path(rel)), path(rel), 0, true);
        }
        (role == Role::striker ? s : g).push_back(std::move(p));
        (role == Role::striker ? sn : gn).push_back(rel);
        (role == Role::striker ? si : gi).push_back(k);
      }
  s.push_back(std::make_unique<ScriptedPolicy>(ScriptedKind::tracker, cfg_.seed));
  sn.push_back("tracker");
  si.push_back(-1);
  for (ScriptedKind k : {ScriptedKind::idle, ScriptedKind::tracker}) {
    g.push_back(std::make_unique<ScriptedPolicy>(k, cfg_.seed));
    gn.push_back(scripted_kind_name(k));
    gi.push_back(-1);
  }
  const TournamentResult r =
      sweep(cfg_.iterations + 1, "cross-iteration", cfg_.cross_episodes_per_pair, s, g);
  if (!root()) return;
  write_matrix("cross", cfg_.iterations + 1, r, sn, gn);
  std::vector<int64_t> goals, games;
  for (const EpisodeTally& t : r.pairs) goals.push_back(t.goals), games.push_back(t.episodes);
  const std::vector<double> rating = bradley_terry_ratings(goals, games, r.strikers, r.goalkeepers);
  json j;
  j["strikers"] = json::array();
  j["goalkeepers"] = json::array();
  for (int i = 0; i < r.strikers; ++i)
    j["strikers"].push_back(
        {{"name", sn[size_t(i)]}, {"iteration", si[size_t(i)]}, {"rating", rating[size_t(i)]}});
  for (int k = 0; k < r.goalkeepers; ++k)
    j["goalkeepers"].push_back({{"name", gn[size_t(k)]},
                                {"iteration", gi[size_t(k)]},
                                {"rating", rating[size_t(r.strikers + k)]}});
  json mean = json::array();
  for (int k = 0; k <= cfg_.iterations; ++k) {
    double ms = 0, mg = 0;
    for (int i = 0; i < cfg_.ensemble; ++i) {
      ms += rating[size_t(k * cfg_.ensemble + i)];
      mg += rating[size_t(r.strikers + k * cfg_.ensemble + i)];
    }
    mean.push_back({{"iteration", k},
                    {"striker_rating", ms / cfg_.ensemble},
                    {"goalkeeper_rating", mg / cfg_.ensemble}});
  }
  j["iteration_mean_rating"] = mean;
  j["rating_scale"] =
      "Bradley-Terry on goals, Elo scale: P(striker scores) = 1 / (1 + 10^((R_g - R_s) / 400)); "
      "goalkeepers' mean 0";
  write_text_atomic(path("cross/ratings.json"), j.dump(2) + "\n");
}

LeagueTiming LeagueRun::run(bool resume) {
  const int n = cfg_.ensemble, N = cfg_.iterations;
  // rank 0 reads or starts the folder; the others get its state by message
  Resumed st;  // st.swept: the sweep of iteration done + 1, when completed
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
  }
  comm_.set_phase("start (the league state from rank 0)");
  st = share_state(st);
  std::optional<OpponentChoice>& swept = st.swept;
  samples_done_ = samples_at_start_ =
      int64_t(2) * n * st.done * cfg_.rollouts_per_iteration * cfg_.train.rollout_transitions();
  for (int k = st.done + 1; k <= N; ++k) {
    if (!swept) {
      const TournamentResult r = sweep(k, "sweep", cfg_.episodes_per_pair, frozen(Role::striker),
                                       frozen(Role::goalkeeper));
      OpponentChoice c;
      if (root()) {
        c = strongest_opponents(cfg_.selection == "goal_rate" ? r.goal_rate() : r.striker_return(),
                                n, n);
        const std::string folder = fmt::format("iter-{}", k);
        write_matrix(folder, k, r, ens_.paths[int(Role::striker)],
                     ens_.paths[int(Role::goalkeeper)]);
        json o;
        o["striker_opponents"] = c.striker_opponents;
        o["goalkeeper_opponents"] = c.goalkeeper_opponents;
        for (int i = 0; i < n; ++i) {
          o["strikers"].push_back(
              {{"agent", ens_.paths[int(Role::striker)][size_t(i)]},
               {"opponent",
                ens_.paths[int(Role::goalkeeper)][size_t(c.striker_opponents[size_t(i)])]}});
          o["goalkeepers"].push_back(
              {{"agent", ens_.paths[int(Role::goalkeeper)][size_t(i)]},
               {"opponent",
                ens_.paths[int(Role::striker)][size_t(c.goalkeeper_opponents[size_t(i)])]}});
        }
        write_text_atomic(path(folder + "/opponents.json"), o.dump(2) + "\n");
      }
      c = share_choice(c);
      fault_point(fmt::format("sweep:{}", k));
      if (root()) save_league(k - 1, &r, &c);
      swept = c;
      if (stopped()) return timing_;
    }
    if (!train(k, *swept)) return timing_;
    if (root()) save_league(k, nullptr, nullptr);
    swept.reset();
    if (stopped()) return timing_;
  }
  if (!st.final_done) {
    const TournamentResult r = sweep(N + 1, "final sweep", cfg_.episodes_per_pair,
                                     frozen(Role::striker), frozen(Role::goalkeeper));
    if (root())
      write_matrix("final", N + 1, r, ens_.paths[int(Role::striker)],
                   ens_.paths[int(Role::goalkeeper)]);
  }
  if (stopped()) return timing_;
  if (cfg_.cross_episodes_per_pair > 0 && !st.cross_done) cross_iteration();
  comm_.set_phase("done");
  timing_.total_s = seconds_since(start_);
  return timing_;
}

}  // namespace

LeagueTiming run_league(const LeagueConfig& cfg, const std::string& dir, bool resume,
                        const std::function<void(const LeagueProgress&)>& progress,
                        const std::atomic<bool>* stop) {
  MpiWorld& comm = MpiWorld::world();
  LeagueConfig c = cfg;
  if (comm.rank() == 0) {
    if (resume) {
      const std::string p = (fs::path(dir) / "config.json").string();
      if (!fs::exists(p))
        throw LeagueConfigError(
            fmt::format("--resume {}: no config.json there; is it a league folder?", dir));
      c = load_league_config(p, league_preset("quick"));
    }
    validate(c, resume ? dir + "/config.json" : "league config");
  }
  if (comm.distributed()) {
    // rank 0's config (its config.json on a resume) for every rank, threads per rank included
    comm.set_phase("start (the config from rank 0)");
    const std::string text = league_config_to_json(c);
    std::vector<uint8_t> b(text.begin(), text.end());
    comm.broadcast(b);
    if (comm.rank() != 0)
      c = parse_league_config(std::string(b.begin(), b.end()), "the league config from rank 0",
                              league_preset("quick"));
  }
  LeagueRun run(c, dir, progress, stop);
  return run.run(resume);
}

}  // namespace foos
