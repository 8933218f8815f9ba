// The PPO update of Stable-Baselines3 2.x (training.md, "PPO semantics to match") and GAE.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "rl/config/train_config.h"
#include "rl/nets/actor_critic.h"
#include "rl/nets/adam.h"
#include "rl/nets/minibatch.h"
#include "rl/nets/rng.h"
#include "rl/train/self_imitation.h"

namespace foos {

// Logged per update, under SB3's names (train/...).
struct PpoMetrics {
  double policy_gradient_loss = 0, value_loss = 0, entropy_loss = 0;
  double approx_kl = 0, clip_fraction = 0, loss = 0, explained_variance = 0;
  double learning_rate = 0, clip_range = 0, clip_range_vf = 0, std = 0;
  double grad_norm = 0;   // mean global gradient norm before clipping
  int64_t n_updates = 0;  // total epochs run so far (SB3 counts one per epoch)
  int epochs_run = 0;
  int minibatches = 0;
  bool early_stopped = false;
};

// Gathered minibatch buffers, sized once.
struct PpoScratch {
  Minibatch mb;
  std::vector<uint32_t> perm;
};

// n_epochs passes over the rollout, each with a fresh permutation and contiguous minibatches
// (the last one shorter when minibatch_size does not divide N). The rollout is flattened in
// [n_steps][num_envs] order (N = n_steps * num_envs steps), its observations normalised as
// the policy saw them, continuous actions unclipped, every per-step array given. n_updates
// is the running total, incremented once per epoch as SB3 does. The actor and the critic
// update as two TBB tasks when cfg.threads > 1.
PpoMetrics ppo_update(ActorCritic<float>& net, Adam& adam, Rng& rng, const StepRows& rollout,
                      const TrainConfig& cfg, PpoScratch& scratch, int64_t& n_updates);
// The loss's settings of a training config (clip ranges, coefficients, normalisation).
PpoLossConfig ppo_loss_config(const TrainConfig& cfg);

// GAE over a [T][E] rollout (SB3's compute_returns_and_advantage):
//   delta_t = r_t + gamma V_{t+1} (1 - done_t) - V_t,
//   A_t = delta_t + gamma lambda (1 - done_t) A_{t+1},  R_t = A_t + V_t,
// with V_T = last_values. done_t = the episode ended at step t (terminated or truncated); the
// truncation bootstrap gamma V(final_obs) must already be in r_t.
void compute_gae(int T, int E, const float* rewards, const float* values, const uint8_t* done,
                 const float* last_values, double gamma, double lambda, float* advantages,
                 float* returns);

// The "infinite bootstrap" of training.md: r_e += gamma V(final_obs_e) where the episode was
// truncated by the time limit and not terminated in the same step.
void add_truncation_bootstrap(int E, float* rewards, const uint8_t* terminated,
                              const uint8_t* truncated, const float* final_values, double gamma);

// 1 - Var(y - y_pred) / Var(y) (population variances; NaN when Var(y) = 0, as SB3).
double explained_variance(const float* y_pred, const float* y, int n);

}  // namespace foos
