// The episode runner: the one loop that plays policies over a BatchEnv and counts what
// happens. Training (its learner and opponent), evaluation, foos play, foos sim and the
// league's tournament are all callers.
//
// A batch is split into matches: slices of environments, each bound to a striker policy
// and a goalkeeper policy (or none: an empty goal). One policy may play in many matches (a
// round-robin tournament puts every striker against every goalkeeper in one batch): at
// every step each policy acts once, on all the environments it plays, its observations
// gathered into one block when they are not contiguous. One step reads as its phases:
//   act    every policy computes its actions (the policies in parallel, on the batch's
//          threads: each writes its own environments); the runner applies them
//   step   BatchEnv::step writes observations, rewards, flags and events
//   tally  per-environment returns and lengths; ended episodes go into their match's
//          EpisodeTally and into ended()
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "engine/env.h"
#include "rl/agents/policy.h"
#include "rl/nets/aligned.h"

namespace foos {

// Environments [begin, begin + count) played by these policies (not owned; null: no policy
// drives that rod, which holds its last command, or is absent as the config says: an
// empty goal).
// The policies are indexed by Role, in the engine's order (goalkeeper, striker) that
// reset() and act() take too; a match is built by naming each rod:
//   Match(0, E).set(Role::striker, s).set(Role::goalkeeper, g)
struct Match {
  Match(int begin, int count) : begin(begin), count(count) {}
  Match& set(Role r, Policy* p) {
    policy[int(r)] = p;
    return *this;
  }
  Policy* of(Role r) const { return policy[int(r)]; }

  int begin = 0, count = 0;
  Policy* policy[kNumRoles] = {nullptr, nullptr};
};

// An episode that ended in the last step.
struct EndedEpisode {
  int env = 0;
  int match = 0;
  uint8_t events = 0;
  double returns[kNumRoles] = {0, 0};  // raw rewards summed over the episode, per rod
  int32_t steps = 0;                   // control steps of the episode
};

struct RunnerOptions {
  // Count only the first episodes_per_env episodes of every environment (0: all), so that
  // a count does not depend on episode lengths; quota_met() says when all are in.
  int episodes_per_env = 0;
  // Keep StepOutputs::final_snapshots of ended episodes (replays, traces).
  bool final_snapshots = false;
};

class EpisodeRunner {
 public:
  // The matches must not overlap and must lie inside the batch; environments in no match
  // are stepped with their rods holding still, and never counted.
  EpisodeRunner(BatchEnv& env, std::vector<Match> matches, RunnerOptions opt = {});

  // Starts fresh episodes (BatchEnv::reset) and writes the first observations, into the
  // runner's buffers or obs[r] where given.
  void reset(float* obs_goalkeeper = nullptr, float* obs_striker = nullptr);
  // Rewrites the runner's observation buffers from the current state (after
  // BatchEnv::import_state).
  void write_observations();

  // Phase act: every policy acts on its environments. obs[r]: the observations role r's
  // policies see (null: the runner's, written by the last reset or step).
  void act(const float* obs_goalkeeper = nullptr, const float* obs_striker = nullptr);
  // Phases step and tally. Outputs given in `into` are written there (a rollout's slots);
  // the rest go to the runner's buffers. Rewards are always computed for both rods.
  void step(const StepOutputs& into = {});
  // act() then step() on the runner's buffers.
  void play_step() {
    act();
    step();
  }

  // Every environment in a match has counted its episodes_per_env episodes.
  bool quota_met() const { return remaining_ == 0; }
  int64_t steps() const { return steps_; }  // lockstep batch steps since construction
  const EpisodeTally& tally(int match) const { return tallies_[size_t(match)]; }
  EpisodeTally total() const;
  void clear_tallies();
  // Raw rewards of every counted environment step (ended episode or not), per match.
  double reward_sum(int match, Role r) const { return reward_sums_[size_t(match)][int(r)]; }
  const std::vector<EndedEpisode>& ended() const { return ended_; }

  // The last step's outputs (wherever they were written).
  const float* obs(Role r) const { return cur_.obs[int(r)]; }
  const float* reward(Role r) const { return cur_.reward[int(r)]; }
  const uint8_t* terminated() const { return cur_.terminated; }
  const uint8_t* truncated() const { return cur_.truncated; }
  const uint8_t* events() const { return cur_.events; }
  const EnvSnapshot* final_snapshots() const { return cur_.final_snapshots; }

  // Running returns and lengths of the episodes in progress, per environment (a trainer
  // saves and restores them to resume bit-identically).
  std::vector<double>& episode_returns(Role r) { return ep_return_[int(r)]; }
  std::vector<int32_t>& episode_steps() { return ep_steps_; }

  BatchEnv& env() { return env_; }
  const BatchEnv& env() const { return env_; }
  const std::vector<Match>& matches() const { return matches_; }

 private:
  // One policy on one rod and every slice it plays, in match order, with its own scratch
  // (groups act in parallel).
  struct Group {
    Policy* policy;
    Role role;
    std::vector<EnvSlice> slices;
    std::vector<int> match_ids;
    int rows = 0;
    AlignedVector<float> gather_obs, actions;
    AlignedVector<int32_t> bins;
  };
  void act_group(Group& g, const float* const given[kNumRoles]);
  void tally_step();

  // below this many rows per step the policies act one after another (the hand-off to the
  // thread pool costs more than it saves)
  static constexpr int kParallelRows = 256;

  BatchEnv& env_;
  std::vector<Match> matches_;
  RunnerOptions opt_;
  std::vector<Group> groups_;
  std::vector<int> match_of_;  // [E] match index, -1 outside every match
  // the runner's buffers
  AlignedVector<float> obs_[kNumRoles], reward_[kNumRoles];
  struct Arena;  // the batch's threads, for the groups' act
  std::shared_ptr<Arena> arena_;
  int total_rows_ = 0;
  std::vector<uint8_t> terminated_, truncated_, events_;
  std::vector<EnvSnapshot> finals_;
  StepOutputs cur_;  // where the last step's outputs are
  // episode accounting
  std::vector<double> ep_return_[kNumRoles];
  std::vector<int32_t> ep_steps_, done_count_;
  std::vector<EpisodeTally> tallies_;
  std::vector<std::array<double, kNumRoles>> reward_sums_;
  std::vector<EndedEpisode> ended_;
  int remaining_ = 0;  // environments short of their quota
  int64_t steps_ = 0;
};

// A runner over all of `env` in which every environment plays its first episode, `striker`
// against `goalkeeper` (null: an empty goal), and counts that one alone; reset, so the
// first play_step() plays it (the search, its demonstrations and policy_sequences).
EpisodeRunner first_episode_runner(BatchEnv& env, Policy* striker, Policy* goalkeeper);

}  // namespace foos
