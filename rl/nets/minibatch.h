// Minibatches: the rows of a batch of steps that a gradient step sees, gathered into
// contiguous buffers (PPO over a rollout, behaviour cloning over demonstrations,
// self-imitation over its store).
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

#include "rl/nets/actor_critic.h"
#include "rl/nets/aligned.h"

namespace foos {

// N steps as row-major arrays: observations [N][D], actions [N][K] (multi-discrete bins or
// continuous values), and per step the old log-probability, value, advantage and return
// (those not given are left out of the minibatch).
struct StepRows {
  int N = 0, D = 0, K = 0;
  const float* obs = nullptr;
  const int32_t* bins = nullptr;
  const float* values = nullptr;
  const float *logp = nullptr, *old_values = nullptr, *advantages = nullptr, *returns = nullptr;
};

class Minibatch {
 public:
  // Room for M rows of D observation values and K action components, discrete or not.
  void resize(int M, int D, int K, bool discrete) {
    D_ = D, K_ = K, discrete_ = discrete;
    obs_.resize(size_t(M) * D);
    if (discrete)
      bins_.resize(size_t(M) * K);
    else
      act_.resize(size_t(M) * K);
    logp_.resize(M), values_.resize(M), adv_.resize(M), ret_.resize(M);
  }

  // Row j's buffers, for a store that is not a set of flat arrays.
  float* obs(int j) { return &obs_[size_t(j) * D_]; }
  int32_t* bins(int j) { return &bins_[size_t(j) * K_]; }
  float* action(int j) { return &act_[size_t(j) * K_]; }
  float& ret(int j) { return ret_[size_t(j)]; }

  // Rows rows[0..M) of `src` into rows 0..M.
  template <class Index>
  void gather(const StepRows& src, const Index* rows, int M) {
    for (int j = 0; j < M; ++j) {
      const size_t i = size_t(rows[j]);
      std::memcpy(obs(j), src.obs + i * D_, sizeof(float) * D_);
      if (discrete_)
        std::memcpy(bins(j), src.bins + i * K_, sizeof(int32_t) * K_);
      else
        std::memcpy(action(j), src.values + i * K_, sizeof(float) * K_);
      if (src.logp) logp_[size_t(j)] = src.logp[i];
      if (src.old_values) values_[size_t(j)] = src.old_values[i];
      if (src.advantages) adv_[size_t(j)] = src.advantages[i];
      if (src.returns) ret_[size_t(j)] = src.returns[i];
    }
  }

  // The first M rows as the loss functions read them.
  MinibatchView<float> view(int M) const {
    MinibatchView<float> mb;
    mb.M = M;
    mb.obs = obs_.data();
    mb.act_bins = discrete_ ? bins_.data() : nullptr;
    mb.act_values = discrete_ ? nullptr : act_.data();
    mb.old_logp = logp_.data();
    mb.old_values = values_.data();
    mb.advantages = adv_.data();
    mb.returns = ret_.data();
    return mb;
  }

 private:
  int D_ = 0, K_ = 0;
  bool discrete_ = true;
  AlignedVector<float> obs_, act_, logp_, values_, adv_, ret_;
  AlignedVector<int32_t> bins_;
};

}  // namespace foos
