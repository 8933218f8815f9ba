// The league's run (rl/league/league.h), split by concern: the loop and its phases
// (league.cpp: sweep, select, train, save), the training phase (league_train.cpp), the files
// of the league folder (league_files.cpp) and what the ranks of a distributed league
// exchange (exchange.h). Internal to rl/league/.
#pragma once

#include <tbb/task_arena.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rl/agents/agent.h"
#include "rl/agents/policy.h"
#include "rl/agents/policy_spec.h"
#include "rl/files/checkpoint.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/clock.h"
#include "rl/league/exchange.h"
#include "rl/league/league.h"
#include "rl/league/tournament.h"
#include "rl/nets/seeds.h"
#include "rl/search/demonstrations.h"
#include "rl/train/learner.h"

namespace foos {

// A training phase of the league (LeagueRun::train): which of the batch's learners train, and
// how the phase is told apart from the others of its iteration.
struct TrainPhase {
  // the first `learners` of the batch's 2n (strikers first): n trains the strikers alone
  int learners = 0;
  // the seeds of the phase's batch and of its frozen opponents (derive_seed(league seed,
  // use, iteration) and (..., iteration 1000 + match)); an iteration's by default
  SeedUse batch_seed = SeedUse::league_train, frozen_seed = SeedUse::league_frozen;
  // its progress rows go after the iteration's (the learners' rollouts continue there)
  bool append_progress = false;
  std::string name = "train";   // the phase its progress shows
  std::string fault = "train";  // its fault points: FAULT:ITERATION:ROLLOUT (faults.h)
};

// The strikers' extra rollouts (the warm start's and the iterations'): the batch's first n
// learners alone, on the extra seeds, their progress after the phase before; fault points
// strikers:ITERATION:ROLLOUT.
inline TrainPhase strikers_alone_phase(int n, std::string name) {
  TrainPhase p;
  p.learners = n;
  p.batch_seed = SeedUse::league_extra_train;
  p.frozen_seed = SeedUse::league_extra_frozen;
  p.append_progress = true;
  p.name = std::move(name);
  p.fault = "strikers";
  return p;
}

class LeagueRun {
 public:
  LeagueRun(LeagueConfig cfg, std::string dir, std::unique_ptr<LeagueExchange> ranks,
            const std::function<void(const LeagueProgress&)>& progress,
            const std::atomic<bool>* stop);
  LeagueTiming run(bool resume);

 private:
  // phases (league.cpp)
  LeagueState start(bool resume);
  OpponentChoice select(int iteration);
  OpponentChoice select_from_pool(int iteration);
  std::vector<double> selection_matrix(const TournamentResult& r) const;
  // The opponent pool (LeagueConfig::opponent_pool "history", league.cpp): the candidates of
  // a role are indexed [the current ensemble (n), every earlier iteration's agents (n per
  // iteration, oldest first), the scripted ones (pool_scripted)]; indices below n are the
  // ensemble's whatever the pool.
  bool pooled() const { return cfg_.opponent_pool == "history"; }
  // each agent's opponents in the choice: its k strongest, then its h drawn ones
  int opponents_per_agent() const { return cfg_.strongest_opponents + cfg_.history_opponents; }
  // the choice's k strongest per agent (strongest_opponents) with h more drawn after them
  // from each agent's other candidates (S strikers, G goalkeepers; the ensemble's n agents)
  OpponentChoice with_history(const OpponentChoice& strongest, int S, int G, int iteration) const;
  void load_pool(int iteration);  // every rank: iterations 0 .. iteration - 2
  static const std::vector<ScriptedKind>& pool_scripted(Role role);
  int candidates(Role role) const;
  std::string candidate_name(Role role, int index) const;
  PolicySpec candidate_spec(Role role, int index) const;
  // the candidates past the ensemble, as policies
  std::vector<std::unique_ptr<Policy>> pool_players(Role role) const;
  // the training phase (league_train.cpp)
  struct Learners {
    std::vector<std::unique_ptr<Policy>> opponents;
    std::vector<std::unique_ptr<Learner>> learners;
    std::vector<Match> matches;
  };
  // `opponents`: one per learner, strikers' first; `rollouts` per learner
  // `table`: the game the batch plays (null: the league's; the warm start may spawn in
  // front of the striker only); `ppo`: the learners' settings (null: the league's train;
  // the warm start's warm_start_train, whose keys leave the agents and the batch alone)
  // `phase`: which learners train and how the phase is told apart (default: all of them,
  // an iteration's or the warm start's common phase)
  bool train(int iteration, const std::vector<PolicySpec>& opponents, int rollouts,
             const EnvConfig* table = nullptr, const TrainConfig* ppo = nullptr,
             const TrainPhase& phase = TrainPhase());
  std::vector<PolicySpec> chosen_opponents(const OpponentChoice& choice) const;
  Learners learners(int iteration, const std::vector<PolicySpec>& opponents, int b, int e,
                    const TrainConfig* ppo, SeedUse frozen_seed) const;
  // `learners`: how many of the 2n trained (the first); `append`: TrainPhase::append_progress
  void keep_trained(int iteration, const std::vector<PolicySpec>& opponents, const Learners& batch,
                    std::vector<std::string>& csv, double samples_per_s, int learners, bool append);
  // the warm start (warm_start.cpp): iteration 0's agents trained before the league
  bool warm_start();
  Demonstrations warm_start_demonstrations();
  // one closed-loop round of the warm start (warm_start_dagger_rounds; 1 is the first):
  // plays every clone from the warm start's spawns and, when `search`, appends to `demos`
  // what the search finds from the states it reached where it did not score. Returns the
  // round's report (each clone's spawns scored, the states searched and solved).
  nlohmann::json warm_start_closed_loop(int round, bool search, Demonstrations& demos);
  void final_sweep();
  // rank 0: the final agents' play (rl/agents/play_style.h) into final/play_style.json
  void final_play_style();
  void cross_iteration();
  TournamentResult sweep(int iteration, const std::string& phase, int episodes,
                         const std::vector<std::unique_ptr<Policy>>& strikers,
                         const std::vector<std::unique_ptr<Policy>>& goalkeepers);
  std::vector<std::unique_ptr<Policy>> frozen(Role role) const;
  void report(const std::string& phase, int iteration, int agents);

  // the agents (league.cpp)
  // `base`: the settings to start from (null: the league's train)
  TrainConfig agent_train_config(Role role, const std::string& opponent,
                                 const TrainConfig* base = nullptr) const;
  Agent fresh_agent(Role role, int index) const;
  AgentCheckpoint checkpoint_of(const Agent& a, Role role, const std::string& opponent) const;
  AgentCodec codec() const;

  // the folder (league_files.cpp)
  std::string path(const std::string& rel) const {
    return (std::filesystem::path(dir_) / rel).string();
  }
  std::string league_file() const { return path("league.league"); }
  void save_agents(int iteration, const std::vector<std::string>* opponents);
  void load_members(const LeagueCheckpoint& l);
  void save_league(int iteration, const TournamentResult* sweep, const OpponentChoice* choice);
  void write_matrix(const std::string& folder, int iteration, const TournamentResult& r,
                    const std::vector<std::string>& striker_names,
                    const std::vector<std::string>& goalkeeper_names);
  void write_opponents(int iteration, const OpponentChoice& c);
  void write_ratings(const TournamentResult& r, const std::vector<std::string>& sn,
                     const std::vector<int>& si, const std::vector<std::string>& gn,
                     const std::vector<int>& gi);
  // csv[k] for the first csv.size() learners; `append`: rows after the files' own
  void write_progress(int iteration, const std::vector<std::string>& csv, bool append);

  bool root() const { return ranks_->root(); }
  bool stopped() const { return stop_ && stop_->load(); }

  LeagueConfig cfg_;
  std::string dir_;
  const std::function<void(const LeagueProgress&)>& progress_;
  std::unique_ptr<LeagueExchange> ranks_;
  const std::atomic<bool>* stop_;
  EnvConfig env_cfg_;
  std::vector<std::string> channels_;
  int obs_dim_[kNumRoles] = {0, 0};
  tbb::task_arena arena_;
  Ensemble ens_;
  // the earlier iterations' agents of the opponent pool, [role][(iteration) n + i]
  struct Pool {
    int iteration = -1;  // the sweep it was loaded for
    std::vector<Agent> agents[kNumRoles];
    std::vector<std::string> paths[kNumRoles];
  } pool_;
  // rank 0, on a resume with a recorded choice: the candidates its indices range over
  // (the league file's striker_candidates, goalkeeper_candidates; 0: the ensemble)
  int resumed_candidates_[kNumRoles] = {0, 0};
  LeagueTiming timing_;
  int64_t samples_total_ = 0, samples_done_ = 0, samples_at_start_ = 0;
  Clock::time_point start_ = Clock::now();
};

}  // namespace foos
