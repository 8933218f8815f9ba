#include "rl/train/collect.h"

#include "rl/files/clock.h"

namespace foos {

Collection::Collection(EpisodeRunner& runner, std::vector<Learner*> learners)
    : runner_(runner), learners_(std::move(learners)) {
  const BatchEnv& env = runner_.env();
  zero_copy_ = learners_.size() == 1 && learners_[0]->begin() == 0 &&
               learners_[0]->buffer().E == env.num_envs();
  for (Role r : {Role::goalkeeper, Role::striker})
    final_obs_[int(r)].assign(size_t(env.num_envs()) * env.obs_dim(r), 0.0f);
}

RolloutReport rollout_report(const Learner& l, const EpisodeTally& episodes) {
  RolloutReport r;
  r.samples = l.agent().samples;
  r.rollouts = l.agent().rollouts;
  r.rollout_samples = int64_t(l.buffer().T) * l.buffer().E;
  r.episodes = episodes;
  r.ep_rew_mean = l.ep_rew_mean();
  r.ep_len_mean = l.ep_len_mean();
  return r;
}

CollectTiming Collection::rollout(int T, const EachLearner& each) {
  CollectTiming timing;
  runner_.clear_tallies();
  for (int t = 0; t < T; ++t) {
    const auto t0 = Clock::now();
    for (Learner* l : learners_) l->begin_step(t);
    runner_.act();
    const auto t1 = Clock::now();
    StepOutputs out;
    if (zero_copy_) {
      out = learners_[0]->slot_outputs(t);
      const Role r = learners_[0]->role();
      out.final_obs[int(r)] = final_obs_[int(r)].data();
    } else {
      for (int r = 0; r < kNumRoles; ++r) out.final_obs[r] = final_obs_[r].data();
    }
    runner_.step(out);
    const auto t2 = Clock::now();
    each([&](Learner& l, int) { l.end_step(t, runner_, final_obs_[int(l.role())].data()); });
    timing.sim_s += seconds_between(t1, t2);
    timing.inference_s += seconds_between(t0, t1) + seconds_since(t2);
  }
  const auto t0 = Clock::now();
  each([&](Learner& l, int) { l.finish_collection(); });
  timing.inference_s += seconds_since(t0);
  return timing;
}

}  // namespace foos
