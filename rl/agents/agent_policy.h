// Learned policies behind the policy interface (rl/agents/policy.h): a frozen agent (an opponent,
// evaluation, foos play, the league's tournament) and the learner that PPO trains.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "rl/agents/agent.h"
#include "rl/agents/policy.h"

namespace foos {

// A trained agent played frozen: its observation normaliser never updates; actions are the
// mode (argmax per axis, or the Gaussian mean) when `deterministic`, else sampled from its
// own random stream.
class AgentPolicy : public Policy {
 public:
  AgentPolicy(Agent agent, std::string name, uint64_t seed, bool deterministic)
      : name_(std::move(name)), frozen_(std::move(agent), seed, deterministic) {}
  std::string name() const override { return name_; }
  bool needs_observations() const override { return true; }
  ActionKind action_kind() const override;
  // Throws std::invalid_argument naming the policy when the rod's observation size differs
  // from the agent's.
  void act(const ActRequest& req, int32_t* bins, float* actions) override;
  std::vector<uint64_t> rng_state() const override { return frozen_.rng_state(); }
  void set_rng_state(const std::vector<uint64_t>& s) override { frozen_.set_rng_state(s); }
  const Agent& agent() const { return frozen_.agent(); }

 private:
  std::string name_;
  FrozenPolicy frozen_;
};

// The agent being trained: samples from the agent's own stream on its normalised
// observations (the trainer normalises them in place) and writes what PPO needs of each
// transition through the pointers of set_outputs (the current rollout step's slots).
class LearnerPolicy : public Policy {
 public:
  explicit LearnerPolicy(Agent& agent) : agent_(agent) {}
  std::string name() const override { return "learner"; }
  bool needs_observations() const override { return true; }
  ActionKind action_kind() const override;
  // Where the next act() writes: bins [rows][k] (multi_discrete) or the unclipped sampled
  // actions [rows][dim] (continuous; the batch gets them clipped), log-probabilities and
  // value estimates [rows].
  void set_outputs(int32_t* bins, float* raw_actions, float* logp, float* values) {
    bins_ = bins, raw_actions_ = raw_actions, logp_ = logp, values_ = values;
  }
  // The normalised observations the next act() reads ([rows][obs_dim]).
  void set_observations(const float* obs) { obs_ = obs; }
  const float* own_observations() const override { return obs_; }
  void act(const ActRequest& req, int32_t* bins, float* actions) override;

 private:
  Agent& agent_;
  int32_t* bins_ = nullptr;
  float *raw_actions_ = nullptr, *logp_ = nullptr, *values_ = nullptr;
  const float* obs_ = nullptr;
};

}  // namespace foos
