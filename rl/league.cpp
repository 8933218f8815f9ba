#include "rl/league.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "rl/agent_checkpoint.h"
#include "rl/agent_policy.h"
#include "rl/checkpoint_io.h"
#include "rl/episode_runner.h"
#include "rl/file_io.h"
#include "rl/learner.h"
#include "rl/stats.h"
#include "rl/train_progress.h"
#include "rl/trainer.h"

namespace foos {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// SplitMix64 (Steele, Lea, Flood 2014): independent seeds for each use of the league seed.
uint64_t mix(uint64_t seed, uint64_t a, uint64_t b = 0) {
  uint64_t z = seed + 0x9e3779b97f4a7c15ull * (1 + a) + 0xbf58476d1ce4e5b9ull * (1 + b);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
enum SeedUse : uint64_t { kSeedAgent = 1, kSeedSweep, kSeedTrain, kSeedCross, kSeedFrozen };

// Fault injection for the tests of resume (docs/league.md): with FOOS_LEAGUE_KILL_AT set to
// a point's name ("sweep:K" after the sweep of iteration K wrote its matrix, "train:K:R"
// before rollout R of iteration K's training), the process kills itself there with SIGKILL,
// as a crash or kill -9 would.
void fault_point(const std::string& where) {
  static const char* at = std::getenv("FOOS_LEAGUE_KILL_AT");
  if (at && where == at) std::raise(SIGKILL);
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
        stop_(stop),
        env_cfg_(league_env_config(cfg_)),
        arena_(cfg_.threads) {
    for (Channel c : env_cfg_.effective_channels()) channels_.push_back(channel_name(c));
    const BatchEnv probe(env_cfg_, 1, 0, 1);  // observation sizes depend on table and channels
    for (Role r : {Role::goalkeeper, Role::striker}) obs_dim_[int(r)] = probe.obs_dim(r);
    const int n = cfg_.ensemble;
    samples_total_ = int64_t(2) * n * cfg_.iterations * cfg_.rollouts_per_iteration *
                     cfg_.train.rollout_transitions();
  }

  LeagueTiming run(bool resume);

 private:
  std::string path(const std::string& rel) const { return (fs::path(dir_) / rel).string(); }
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
  const std::atomic<bool>* stop_;
  EnvConfig env_cfg_;
  std::vector<std::string> channels_;
  int obs_dim_[kNumRoles] = {0, 0};
  tbb::task_arena arena_;
  Ensemble ens_;
  LeagueTiming timing_;
  int64_t samples_total_ = 0, samples_done_ = 0, samples_at_start_ = 0;
  Clock::time_point start_ = Clock::now();
};

void LeagueRun::report(const std::string& phase, int iteration, int agents) {
  if (!progress_) return;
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
  return Agent(spec, mix(cfg_.seed, kSeedAgent, uint64_t(int(role) * 1000 + index)));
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
      fs::create_directories(fs::path(path(rel)).parent_path());
      const std::string opp = opponents ? opponents[r][size_t(i)] : "";
      save_agent_checkpoint(checkpoint_of(ens_.agents[r][size_t(i)], role, opp), path(rel));
      ens_.paths[r].push_back(rel);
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
  opt.seed =
      mix(cfg_.seed, phase == "cross-iteration" ? kSeedCross : kSeedSweep, uint64_t(iteration));
  opt.threads = cfg_.threads;
  TournamentResult r = run_tournament(env_cfg_, raw(strikers), raw(goalkeepers), opt);
  timing_.sweep_s += r.seconds;
  return r;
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
// one match per learner (strikers' matches first), the frozen opponents acting once per step
// over every match they play in, the updates in parallel.
bool LeagueRun::train(int iteration, const OpponentChoice& choice) {
  const int n = cfg_.ensemble, E = cfg_.train.num_envs, T = cfg_.train.n_steps_per_env;
  const int L = 2 * n;
  report("train", iteration, L);
  // the opponents as they entered the iteration, frozen (sampled unless
  // opponent_deterministic), one policy per distinct agent
  std::map<std::pair<int, int>, std::unique_ptr<Policy>> opponents;
  auto opponent = [&](Role role, int index) -> Policy* {
    auto& p = opponents[{int(role), index}];
    if (!p)
      p = std::make_unique<AgentPolicy>(
          ens_.agents[int(role)][size_t(index)], ens_.paths[int(role)][size_t(index)],
          mix(cfg_.seed, kSeedFrozen, uint64_t(iteration * 1000 + int(role) * 100 + index)),
          cfg_.train.opponent_deterministic);
    return p.get();
  };
  std::vector<std::unique_ptr<Learner>> learners;
  std::vector<Match> matches;
  const PpoConfig ppo = make_ppo_config(agent_train_config(Role::striker, ""));
  for (int k = 0; k < L; ++k) {
    const Role role = k < n ? Role::striker : Role::goalkeeper;
    const int i = k < n ? k : k - n;
    learners.push_back(std::make_unique<Learner>(ens_.agents[int(role)][size_t(i)], role, k, k * E,
                                                 E, T, ppo, cfg_.train.gamma,
                                                 cfg_.train.gae_lambda));
    Match m{k * E, E, nullptr, nullptr};
    if (role == Role::striker)
      m.striker = learners.back()->policy(),
      m.goalkeeper = opponent(Role::goalkeeper, choice.striker_opponents[size_t(i)]);
    else
      m.goalkeeper = learners.back()->policy(),
      m.striker = opponent(Role::striker, choice.goalkeeper_opponents[size_t(i)]);
    matches.push_back(m);
  }
  BatchEnv env(env_cfg_, L * E, mix(cfg_.seed, kSeedTrain, uint64_t(iteration)), cfg_.threads);
  EpisodeRunner runner(env, matches);
  runner.reset();
  for (auto& l : learners) l->first_observation(runner.obs(l->role()));
  AlignedVector<float> final_obs[kNumRoles];
  for (int r = 0; r < kNumRoles; ++r)
    final_obs[r].assign(size_t(L) * E * env.obs_dim(Role(r)), 0.0f);
  std::vector<std::string> csv(size_t(L), kProgressCsvHeader);
  std::vector<PpoMetrics> metrics(static_cast<size_t>(L));
  const auto phase_start = Clock::now();
  auto each = [&](auto&& f) {
    arena_.execute([&] { tbb::parallel_for(0, L, [&](int k) { f(*learners[size_t(k)], k); }); });
  };
  for (int rollout = 0; rollout < cfg_.rollouts_per_iteration; ++rollout) {
    if (stopped()) return false;
    fault_point(fmt::format("train:{}:{}", iteration, rollout));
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
    each([&](Learner& l, int k) {
      l.finish_collection();
      metrics[size_t(k)] = l.update();
    });
    const double update_s = seconds_since(u0);
    timing_.sim_s += sim_s, timing_.inference_s += inference_s, timing_.update_s += update_s;
    for (int k = 0; k < L; ++k) {
      Learner& l = *learners[size_t(k)];
      RolloutReport r;
      r.samples = l.agent().samples;
      r.rollouts = l.agent().rollouts;
      r.rollout_samples = int64_t(T) * E;
      r.wall_s = seconds_since(phase_start);
      r.episodes = runner.tally(k);
      r.ep_rew_mean = l.ep_rew_mean();
      r.ep_len_mean = l.ep_len_mean();
      r.ppo = metrics[size_t(k)];
      // the batch's split, shared by its learners
      r.sim_s = sim_s / L, r.inference_s = inference_s / L, r.update_s = update_s / L;
      csv[size_t(k)] += progress_csv_row(r, l.role());
    }
    samples_done_ += int64_t(L) * T * E;
    timing_.samples += int64_t(L) * T * E;
    report("train", iteration, L);
  }
  // the iteration's agents, their files and progress
  for (int k = 0; k < L; ++k) {
    const Role role = learners[size_t(k)]->role();
    ens_.agents[int(role)][size_t(k < n ? k : k - n)] = learners[size_t(k)]->agent();
  }
  std::vector<std::string> opp[kNumRoles];
  for (int i = 0; i < n; ++i) {
    opp[int(Role::striker)].push_back(
        ens_.paths[int(Role::goalkeeper)][size_t(choice.striker_opponents[size_t(i)])]);
    opp[int(Role::goalkeeper)].push_back(
        ens_.paths[int(Role::striker)][size_t(choice.goalkeeper_opponents[size_t(i)])]);
  }
  save_agents(iteration, opp);
  const std::string progress_dir = fmt::format("iter-{}/progress", iteration);
  fs::create_directories(path(progress_dir));
  for (int k = 0; k < L; ++k) {
    const Role role = learners[size_t(k)]->role();
    write_text_atomic(
        path(fmt::format("{}/{}-{}.csv", progress_dir, role_name(role), k < n ? k : k - n)),
        csv[size_t(k)]);
  }
  return true;
}

void LeagueRun::cross_iteration() {
  // every iteration's agents, from their files, and the scripted baselines
  std::vector<std::unique_ptr<Policy>> s, g;
  std::vector<std::string> sn, gn;
  std::vector<int> si, gi;  // iteration of each entry (-1: scripted)
  for (int k = 0; k <= cfg_.iterations; ++k)
    for (Role role : {Role::striker, Role::goalkeeper})
      for (int i = 0; i < cfg_.ensemble; ++i) {
        const std::string rel = league_agent_path(k, role, i);
        auto p = make_agent_policy(path(rel), role, env_cfg_, 0, true);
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
  int done = 0;                         // iterations completed
  std::optional<OpponentChoice> swept;  // the sweep of iteration done + 1, when completed
  if (!resume) {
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
  } else {
    const LeagueCheckpoint l = load_league_checkpoint(league_file());
    load_members(l);
    done = l.iteration;
    if (!l.striker_opponents.empty()) {
      swept = OpponentChoice{l.striker_opponents, l.goalkeeper_opponents};
      if (int(swept->striker_opponents.size()) != n || int(swept->goalkeeper_opponents.size()) != n)
        throw CheckpointError(
            fmt::format("{}: its chosen opponents do not match the ensemble", league_file()));
    }
    samples_done_ = samples_at_start_ =
        int64_t(2) * n * done * cfg_.rollouts_per_iteration * cfg_.train.rollout_transitions();
  }
  for (int k = done + 1; k <= N; ++k) {
    if (!swept) {
      const TournamentResult r = sweep(k, "sweep", cfg_.episodes_per_pair, frozen(Role::striker),
                                       frozen(Role::goalkeeper));
      const OpponentChoice c = strongest_opponents(
          cfg_.selection == "goal_rate" ? r.goal_rate() : r.striker_return(), n, n);
      const std::string folder = fmt::format("iter-{}", k);
      write_matrix(folder, k, r, ens_.paths[int(Role::striker)], ens_.paths[int(Role::goalkeeper)]);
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
      fault_point(fmt::format("sweep:{}", k));
      save_league(k - 1, &r, &c);
      swept = c;
      if (stopped()) return timing_;
    }
    if (!train(k, *swept)) return timing_;
    save_league(k, nullptr, nullptr);
    swept.reset();
    if (stopped()) return timing_;
  }
  if (!fs::exists(path("final/matrix.json"))) {
    const TournamentResult r = sweep(N + 1, "final sweep", cfg_.episodes_per_pair,
                                     frozen(Role::striker), frozen(Role::goalkeeper));
    write_matrix("final", N + 1, r, ens_.paths[int(Role::striker)],
                 ens_.paths[int(Role::goalkeeper)]);
  }
  if (stopped()) return timing_;
  if (cfg_.cross_episodes_per_pair > 0 && !fs::exists(path("cross/ratings.json")))
    cross_iteration();
  timing_.total_s = seconds_since(start_);
  return timing_;
}

}  // namespace

LeagueTiming run_league(const LeagueConfig& cfg, const std::string& dir, bool resume,
                        const std::function<void(const LeagueProgress&)>& progress,
                        const std::atomic<bool>* stop) {
  LeagueConfig c = cfg;
  if (resume) {
    const std::string p = (fs::path(dir) / "config.json").string();
    if (!fs::exists(p))
      throw LeagueConfigError(
          fmt::format("--resume {}: no config.json there; is it a league folder?", dir));
    c = load_league_config(p, league_preset("quick"));
  }
  validate(c, resume ? dir + "/config.json" : "league config");
  LeagueRun run(c, dir, progress, stop);
  return run.run(resume);
}

}  // namespace foos
