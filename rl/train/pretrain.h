// Imitation warm start (foos train --pretrain FILE): behaviour cloning of a fresh agent on
// foos plan's demonstrations (rl/search/demonstrations.h) before PPO takes over.
//
//   normaliser  VecNormalize's running statistics are updated with every demonstrated
//               observation (PPO then goes on updating them), so the cloned actor sees
//               the inputs it will see at the start of training
//   actor       minibatch Adam on the mean negative log-likelihood of the demonstrated
//               actions (the cross-entropy of each axis' categorical, or the Gaussian's)
//   critic      the same minibatches regress V onto the demonstrations' discounted returns
//               (gamma of the run), so the first PPO advantages are not those of a random
//               critic, which would undo the clone in the first updates
// Its Adam is its own (the run's optimiser starts fresh for PPO), and it draws its
// minibatch order from its own stream, so a run with --pretrain is as reproducible as one
// without. Demonstration steps are not learner samples: the agent's sample count stays 0.
#pragma once

#include <cstdint>
#include <string>

#include "rl/agents/agent.h"
#include "rl/config/train_config.h"
#include "rl/search/demonstrations.h"

namespace foos {

struct PretrainReport {
  int episodes = 0;
  int64_t steps = 0;  // demonstrated (observation, action) pairs
  int epochs = 0;
  double first_nll = 0, final_nll = 0;  // mean per step, over the last epoch
  double final_value_loss = 0;
  double accuracy = 0;  // fraction of steps whose mode equals the demonstrated action
                        // (every axis; multi_discrete), or 1 - mean |mean - action| / 2
  double wall_s = 0;
};

// Throws FileError naming `source` (the file) and the field when the demonstrations do not
// fit the agent: its role, observation channels and size, action space and bins.
void check_demonstrations(const Demonstrations& d, const Agent& agent, const std::string& source);

// The pretrain_* keys of `cfg` (epochs, learning rate, minibatch size), with its max_grad_norm,
// vf_coef (the critic's weight; 0 leaves the critic alone), gamma and seed.
PretrainReport pretrain_agent(Agent& agent, const Demonstrations& d, const TrainConfig& cfg);

}  // namespace foos
