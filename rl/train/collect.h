// The one rollout loop: every learner of a batch collects its rollout at once, each on its
// match of the episode runner. The trainer runs it with one learner, the league with all of
// its learners.
#pragma once

#include <functional>
#include <vector>

#include "rl/agents/episode_runner.h"
#include "rl/nets/aligned.h"
#include "rl/train/learner.h"

namespace foos {

// Where a rollout's time went: the batch's steps, and the learners' forward passes with
// the recording and the bootstrap around them.
struct CollectTiming {
  double sim_s = 0, inference_s = 0;
};

// One rollout of one learner, as progress.csv and the live progress give it.
struct RolloutReport {
  int64_t samples = 0;  // learner transitions so far
  int64_t rollouts = 0;
  int64_t rollout_samples = 0;  // transitions in this rollout (num_envs * n_steps_per_env)
  double wall_s = 0;            // training time so far (across resumes)
  EpisodeTally episodes;        // episodes that ended during this rollout (raw rewards)
  double ep_rew_mean = 0, ep_len_mean = 0;  // SB3 rollout/ep_*_mean: the last 100 episodes
  PpoMetrics ppo;
  double sim_s = 0, inference_s = 0, update_s = 0;  // this rollout's split
};

// A learner's report after its rollout: its counts, the episodes that ended during the
// rollout and its window's means; the caller adds the wall time, the PPO metrics and the
// split of the time.
RolloutReport rollout_report(const Learner& l, const EpisodeTally& episodes);

// Runs f(learner, index) for every learner of a collection: one after the other, or in
// parallel in the caller's task arena (the league).
using EachLearner = std::function<void(const std::function<void(Learner&, int)>&)>;

class Collection {
 public:
  // The learners play their matches of `runner`'s batch. One learner that plays the whole
  // batch has the steps write straight into its rollout slots (zero copies); several copy
  // their rows out of the runner's outputs.
  Collection(EpisodeRunner& runner, std::vector<Learner*> learners);

  // One rollout of T steps per environment:
  //   act        every learner's batched forward pass (sampled actions, log-probs and
  //              values into its rollout), then the opponents';
  //   step       the batch's step;
  //   record     each learner's slice of the outputs, done flags, the episode window,
  //              VecNormalize, and the truncation bootstrap r += gamma V(final_obs);
  // then each learner's collection finished (the values after the rollout, GAE).
  CollectTiming rollout(int T, const EachLearner& each);

  // The final observations of ended episodes, by rod ([E][D] rows of the whole batch).
  const float* final_obs(Role r) const { return final_obs_[int(r)].data(); }

 private:
  EpisodeRunner& runner_;
  std::vector<Learner*> learners_;
  bool zero_copy_;
  AlignedVector<float> final_obs_[kNumRoles];
};

}  // namespace foos
