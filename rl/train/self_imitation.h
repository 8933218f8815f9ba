// Self-imitation learning (Oh, Guo, Singh, Lee 2018, "Self-Imitation Learning", ICML): the
// learner keeps the steps of its own recent episodes that paid off and, after every PPO
// update, takes a few extra gradient steps that pull the policy towards the actions of those
// steps where they did better than the critic expects (weight (R - V(s))+), and the critic up
// to their returns. An option against PPO settling on a habit (the striker's kick at once,
// docs/training.md): goals found by exploration on the hard spawns keep pulling after the
// policy has moved away from them.
//
// What is kept: the steps of every episode that ended in a terminal step (goal, ball behind
// the striker, ball at rest; truncated ones have no return) with a raw return above
// `min_return` (0.5: the striker's goals, worth 1, and not the balls pushed forward that came
// to rest, which the shaping pays a little for; measured in docs/training.md), with
// the raw observation (normalised with the learner's current statistics when replayed), the
// action and the discounted return R_t = r_t + gamma R_{t+1} of the rewards the learner was
// trained on. A first-in first-out store of `buffer_steps` steps.
#pragma once

#include <cstdint>
#include <deque>
#include <nlohmann/json.hpp>
#include <vector>

#include "rl/config/train_config.h"
#include "rl/nets/actor_critic.h"
#include "rl/nets/adam.h"
#include "rl/nets/minibatch.h"
#include "rl/nets/normalizer.h"
#include "rl/nets/rng.h"

namespace foos {

struct SilMetrics {
  double policy_loss = 0, value_loss = 0, positive_fraction = 0;
  int64_t buffer_steps = 0, episodes_added = 0;
};

class SelfImitation {
 public:
  SelfImitation() = default;
  // For E environments, observations of D floats, K action components.
  // The sil_* keys of `cfg`, with its minibatch_size, learning_rate, max_grad_norm and gamma.
  SelfImitation(const TrainConfig& cfg, int E, int D, int K, bool discrete);
  bool enabled() const { return cfg_.sil_updates > 0; }

  // One collection step of the E environments: the raw observations the actions were taken
  // at, the actions (bins or values, [E][K]), the rewards trained on, the raw rewards and the
  // done flags.
  void record(const float* raw_obs, const int32_t* bins, const float* values, const float* rewards,
              const float* raw_rewards, const uint8_t* terminated, const uint8_t* truncated);
  // The extra gradient steps after a PPO update (minibatches drawn uniformly with `rng`).
  SilMetrics update(ActorCritic<float>& net, Adam& adam, Rng& rng, const ObsNormalizer& norm);
  int64_t size() const { return int64_t(ret_.size()); }

  // Everything a bit-identical resume needs (the store and the open episodes), as JSON.
  nlohmann::json state() const;
  void restore(const nlohmann::json& j);

 private:
  struct Open {  // an episode still running, per environment
    std::vector<float> obs, act, rew;
    double raw_return = 0;
    // empties it and keeps the capacity: no allocation per episode in the step loop
    void clear() {
      obs.clear(), act.clear(), rew.clear();
      raw_return = 0;
    }
  };
  void close(Open& ep);
  TrainConfig cfg_;
  int E_ = 0, D_ = 0, K_ = 0;
  bool discrete_ = true;
  double gamma_ = 0.99;
  std::vector<Open> open_;
  std::deque<float> obs_, act_, ret_;  // the store: [steps][D], [steps][K], [steps]
  int64_t added_ = 0;
  Minibatch mb_;  // update scratch
};

}  // namespace foos
