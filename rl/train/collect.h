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
