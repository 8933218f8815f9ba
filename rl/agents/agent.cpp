#include "rl/agents/agent.h"

#include <algorithm>

namespace foos {

Agent::Agent(const AgentSpec& spec, uint64_t seed)
    : net(spec.net),
      adam(net.num_params()),
      obs_norm(spec.net.obs_dim, spec.obs_norm, spec.obs_clip),
      ret_norm(spec.num_envs, spec.reward_norm, spec.gamma, spec.reward_clip),
      rng(seed, 0),
      spec_(spec) {
  net.init(rng, spec.ortho_init);
}

FrozenPolicy::FrozenPolicy(Agent agent, uint64_t seed, bool deterministic)
    : agent_(std::move(agent)), rng_(seed, 1), deterministic_(deterministic) {
  agent_.obs_norm.set_frozen(true);
}

void FrozenPolicy::act(const float* raw_obs, int E, int32_t* bins, float* commands) {
  const int D = obs_dim();
  obs_.assign(raw_obs, raw_obs + size_t(E) * D);
  agent_.obs_norm.normalize(obs_.data(), E);
  agent_.net.act(obs_.data(), E, rng_, deterministic_, bins, commands, nullptr, nullptr);
  if (commands)
    for (size_t i = 0; i < size_t(E) * agent_.net.spec().action_dim; ++i)
      commands[i] = std::clamp(commands[i], -1.0f, 1.0f);
}

}  // namespace foos
