// One agent learning with PPO on one match of a batch (rl/agents/episode_runner.h): its rollout
// storage, VecNormalize, the episode window, the truncation bootstrap, GAE and the update.
// The batch, the runner and the opponents belong to the caller: a Trainer drives one
// learner, a league drives 2n of them in one batch.
//
// Per collection step t, around the runner's act and step:
//   begin_step(t)      the learner's policy will sample into slot t, reading obs[t]
//   runner act, step   (the caller)
//   end_step(t)        record: its slice of the step's outputs into slot t (skipped where
//                      the step wrote straight into the slot), done flags, the episode
//                      window, VecNormalize of obs[t + 1], reward scaling; bootstrap:
//                      r += gamma V(final_obs) where the time limit cut an episode
// then finish_collection() (values of the last observations, GAE) and update().
#pragma once

#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include "rl/agents/agent.h"
#include "rl/agents/agent_policy.h"
#include "rl/agents/episode_runner.h"
#include "rl/train/obs_histogram.h"
#include "rl/train/ppo.h"
#include "rl/train/self_imitation.h"

namespace foos {

// Storage of one rollout of T steps of E environments, [T][E] order.
struct RolloutBuffer {
  int T = 0, E = 0, D = 0, K = 0;
  bool discrete = true;
  AlignedVector<float> obs;      // [(T + 1)][E][D], slot T = the observation after the rollout
  AlignedVector<int32_t> bins;   // [T][E][K] (multi_discrete)
  AlignedVector<float> actions;  // [T][E][K] (continuous, unclipped)
  AlignedVector<float> logp, values, rewards, advantages, returns;  // [T][E]
  std::vector<uint8_t> terminated, truncated, done, events;         // [T][E]
  AlignedVector<float> last_values;                                 // [E]
  void allocate(int T, int E, int D, int K, bool discrete);
  StepRows data() const;  // the rollout as ppo_update reads it
};

class Learner {
 public:
  // `agent` plays rod `role` of match `match`, environments [begin, begin + cfg.num_envs) of
  // the batch, rollouts of cfg.n_steps_per_env steps per environment, updated with cfg's PPO
  // (and self-imitation) settings.
  Learner(Agent agent, Role role, int match, int begin, const TrainConfig& cfg);
  Learner(const Learner&) = delete;  // its policy refers to its agent
  Learner& operator=(const Learner&) = delete;

  Agent& agent() { return agent_; }
  const Agent& agent() const { return agent_; }
  Policy* policy() { return &policy_; }
  Role role() const { return role_; }
  int match() const { return match_; }
  int begin() const { return begin_; }
  const RolloutBuffer& buffer() const { return buf_; }
  // Where to count the raw observations the learner is handed (first_observation, end_step;
  // before VecNormalize); null (the default): none are counted.
  void set_obs_histograms(ObsHistograms* h) { obs_hist_ = h; }

  // Slot t of the rollout, for a caller that has the batch's step write straight into it
  // (a learner that plays the whole batch).
  float* obs_slot(int t) { return &buf_.obs[size_t(t) * buf_.E * buf_.D]; }
  StepOutputs slot_outputs(int t);

  // The first observations: rows [begin, begin + E) of the batch's observations of the
  // learner's rod (copied into slot 0 unless they are there), then VecNormalize.reset()
  // (update with them, normalise them).
  void first_observation(const float* batch_obs);
  // The rollout's observations after a restore: the raw ones of the batch, normalised with
  // the (restored) statistics and not updating them.
  void restore_observation(const float* batch_obs);

  void begin_step(int t);
  // `final_obs`: the batch's final observations of the learner's rod ([E][D] rows of ended
  // episodes, StepOutputs::final_obs).
  void end_step(int t, const EpisodeRunner& runner, const float* final_obs);
  void finish_collection();
  // The PPO update on the collected rollout (run it inside the caller's task arena); then
  // the observation after the rollout starts the next one.
  PpoMetrics update();

  // The last-100 episode window of (raw return, length), SB3's ep_info_buffer.
  const std::deque<std::pair<double, double>>& window() const { return window_; }
  void set_window(std::deque<std::pair<double, double>> w) { window_ = std::move(w); }
  double ep_rew_mean() const;  // NaN while empty
  double ep_len_mean() const;

  // Self-imitation (the sil_* keys; off unless sil_updates > 0): its store, for the trainer
  // state.
  SelfImitation& self_imitation() { return sil_; }
  const SelfImitation& self_imitation() const { return sil_; }

 private:
  void record(int t, const EpisodeRunner& runner);
  void bootstrap(int t, const EpisodeRunner& runner, const float* final_obs);

  Agent agent_;
  LearnerPolicy policy_;
  Role role_;
  int match_, begin_;
  RolloutBuffer buf_;
  TrainConfig cfg_;
  PpoScratch scratch_;
  // per-step scratch of the bootstrap: the final observations of the episodes the time limit
  // cut, gathered, their values, scattered back per environment
  AlignedVector<float> boot_obs_, boot_val_, final_values_;
  std::vector<int32_t> boot_idx_;
  std::deque<std::pair<double, double>> window_;
  ObsHistograms* obs_hist_ = nullptr;
  SelfImitation sil_;
  std::vector<float> raw_obs_, raw_next_;  // raw observations of slots t and t + 1 (self-imitation)
};

}  // namespace foos
