// A PPO agent: actor-critic, optimiser, VecNormalize statistics, random stream and
// counters. Everything a checkpoint holds (rl/agents/agent_checkpoint.h converts both ways).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rl/nets/actor_critic.h"
#include "rl/nets/adam.h"
#include "rl/nets/normalizer.h"
#include "rl/nets/rng.h"

namespace foos {

struct AgentSpec {
  std::string role = "striker";       // "striker" or "goalkeeper"
  std::vector<std::string> channels;  // observation channel groups, in order
  NetSpec net;                        // obs_dim, head, layers
  bool ortho_init = true;
  bool obs_norm = true;
  double obs_clip = 10.0;
  bool reward_norm = false;
  double reward_clip = 10.0;
  double gamma = 0.99;  // of the return normaliser
  int num_envs = 1;     // of the return normaliser's accumulators
};

class Agent {
 public:
  Agent() = default;
  Agent(const AgentSpec& spec, uint64_t seed);

  const AgentSpec& spec() const { return spec_; }
  std::string action_space_name() const {
    return spec_.net.head == HeadKind::multi_discrete ? "multi_discrete" : "continuous";
  }

  ActorCritic<float> net;
  Adam adam;
  ObsNormalizer obs_norm;
  ReturnNormalizer ret_norm;
  Rng rng;
  int64_t samples = 0, rollouts = 0, updates = 0;
  double wall_s = 0;

 private:
  AgentSpec spec_;
};

// A trained agent played frozen (an opponent, or evaluation): its normaliser never updates.
class FrozenPolicy {
 public:
  FrozenPolicy(Agent agent, uint64_t seed, bool deterministic);
  const Agent& agent() const { return agent_; }
  int obs_dim() const { return agent_.net.spec().obs_dim; }
  // raw_obs [E][obs_dim] (not modified); writes bins [E][k] or commands [E][dim] clipped to
  // [-1, 1].
  void act(const float* raw_obs, int E, int32_t* bins, float* commands);
  std::vector<uint64_t> rng_state() const { return rng_.state(); }
  void set_rng_state(const std::vector<uint64_t>& s) { rng_.set_state(s); }

 private:
  Agent agent_;
  Rng rng_;
  bool deterministic_;
  AlignedVector<float> obs_;
};

}  // namespace foos
