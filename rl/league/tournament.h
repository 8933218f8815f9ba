// The round-robin tournament of the league (paper section 5.2): every striker against
// every goalkeeper, as one batched sweep. Pair (i, j) plays environments
// [(i G + j) P, (i G + j + 1) P) of one batch (G goalkeepers, P = ceil(m / 2) environments
// per pair), two episodes in each: the game's spawn side alternates with the episode, so
// every pair sees as many balls in front of the striker as in front of the goalkeeper.
// Every pair's environments draw the spawns and streams of environments 0 to P - 1
// (common random numbers, BatchEnv's env_period): every pair plays the same balls, so a
// difference between two pairs is the players', not the draw's, and a pair's result does
// not depend on the tournament it is part of or its place in it.
// The episode runner groups each policy's environments, so a policy acts once per step
// over all the pairs it plays.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/env.h"
#include "rl/agents/play_style.h"
#include "rl/agents/policy.h"

namespace foos {

struct TournamentOptions {
  int episodes_per_pair = 100;  // m; rounded up to an even number (two per environment)
  uint64_t seed = 1;            // the batch's seed: spawns and scripted random streams
  int threads = 0;
  // count the agents' play per pair and spawn class (rl/agents/play_style.h) into
  // TournamentResult::styles
  bool play_style = false;
};

struct TournamentResult {
  int strikers = 0, goalkeepers = 0;
  int episodes_per_pair = 0;        // as played (m rounded up to even)
  std::vector<EpisodeTally> pairs;  // [strikers][goalkeepers], row-major
  int64_t env_steps = 0;            // environment steps simulated, padding excluded
  RewardDesc reward;                // the game's rewards, for the event returns
  double control_hz = 60;           // the table's, for the play's times
  double seconds = 0;               // wall time of the sweep
  // [strikers][goalkeepers] like pairs, when TournamentOptions::play_style; else empty
  std::vector<PlayStyleByClass> styles;

  const EpisodeTally& at(int striker, int goalkeeper) const {
    return pairs[size_t(striker) * size_t(goalkeepers) + size_t(goalkeeper)];
  }
  // Row-major matrices over the pairs: the striker's mean raw return per episode (the
  // goalkeeper's is its negative in the zero-sum game), goal and behind-striker rates.
  std::vector<double> striker_return() const;
  std::vector<double> goal_rate() const;
  std::vector<double> behind_striker_rate() const;
  // the striker's mean return of the events alone (goals, balls behind it, fouls)
  std::vector<double> event_return() const;
};

// One pair's result as matrix.json and foos tournament --json give it: mean_return (the
// striker's, shaping included), event_return (the events' alone), goal_rate with
// goal_rate_ci95 (Wilson), behind_striker_rate, the foul rates by rod, mean_episode_steps,
// episodes.
nlohmann::json pair_summary(const EpisodeTally& t, const RewardDesc& reward);

// The sweep: all pairs in lockstep in one batch. Policies are not owned; null goalkeepers
// are refused (the game needs both rods). Throws std::invalid_argument for an empty side
// or m < 1.
TournamentResult run_tournament(const EnvConfig& cfg, const std::vector<Policy*>& strikers,
                                const std::vector<Policy*>& goalkeepers,
                                const TournamentOptions& opt);

// Pairs [pair_begin, pair_end) of the sweep (row-major: pair i G + j is striker i against
// goalkeeper j) in one batch: the tallies the whole sweep gives them, bit for bit, since
// every policy's actions on a row depend on that row alone (a rank's slice of the
// distributed league, docs/distributed.md).
// `pairs` holds the slice's pairs only; strikers and goalkeepers count the whole sweep's.
TournamentResult run_tournament_slice(const EnvConfig& cfg, const std::vector<Policy*>& strikers,
                                      const std::vector<Policy*>& goalkeepers,
                                      const TournamentOptions& opt, int pair_begin, int pair_end);

// The same pairs evaluated one after another, each in its own batch of P environments:
// with deterministic policies it gives the sweep's matrix exactly (the test of the sweep) at a
// pair's cost each time (the peer of foos bench tournament).
TournamentResult run_tournament_pairwise(const EnvConfig& cfg, const std::vector<Policy*>& strikers,
                                         const std::vector<Policy*>& goalkeepers,
                                         const TournamentOptions& opt);

// foos tournament and foos.tournament: the game with both rods on `cfg`'s table, every
// named player (parse_policy_spec: scripted, a mixture or a checkpoint, deterministic) made
// a policy on its rod and checked against it. Throws std::invalid_argument for "none" or
// an empty side (naming the side after `option_prefix`: "--" for the command's options),
// CheckpointError naming a checkpoint that does not fit.
TournamentResult run_named_tournament(EnvConfig cfg, const std::vector<std::string>& strikers,
                                      const std::vector<std::string>& goalkeepers,
                                      const TournamentOptions& opt,
                                      const std::string& option_prefix);
// What foos tournament --json prints: the names, episodes_per_pair, seconds and one
// pair_summary per pair (row-major, with its striker and goalkeeper).
nlohmann::json tournament_json(const TournamentResult& r, const std::vector<std::string>& strikers,
                               const std::vector<std::string>& goalkeepers);

// Every agent's k strongest opponents: those it did worst against, the strongest first.
// Striker i trains against the goalkeepers of the k lowest striker returns in row i;
// goalkeeper j against the strikers of the k highest striker returns in column j (the
// goalkeeper's lowest). Ties go to the lowest index. Agent a's opponents are entries
// [a k, (a + 1) k) of its side's list: with k = 1, one index per agent (the paper).
struct OpponentChoice {
  std::vector<int> striker_opponents;     // per striker: k goalkeeper indices
  std::vector<int> goalkeeper_opponents;  // per goalkeeper: k striker indices
};
// k <= goalkeepers and k <= strikers, else std::invalid_argument
OpponentChoice strongest_opponents(const std::vector<double>& striker_return, int strikers,
                                   int goalkeepers, int k = 1);

}  // namespace foos
