// Test helpers: the game's engine config and small untrained agents for either rod.
#pragma once

#include <cstdint>

#include "engine/env.h"
#include "rl/agents/agent.h"

namespace foos {

inline EnvConfig game() {
  EnvConfig cfg;
  cfg.task = Task::game;
  return cfg;
}

// An untrained [16] actor and critic for `role` of the game, initialised from `seed`.
inline Agent small_agent(Role role, uint64_t seed) {
  const EnvConfig cfg = game();
  BatchEnv probe(cfg, 1, 0, 1);
  AgentSpec spec;
  spec.role = role_name(role);
  for (Channel c : cfg.effective_channels()) spec.channels.push_back(channel_name(c));
  spec.net.obs_dim = probe.obs_dim(role);
  spec.net.actor_layers = spec.net.critic_layers = {16};
  return Agent(spec, seed);
}

}  // namespace foos
