#include "rl/agents/agent_policy.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "rl/agents/agent_checkpoint.h"
#include "rl/files/checkpoint_io.h"
#include "rl/nets/seeds.h"

namespace foos {

namespace {
ActionKind kind_of(const Agent& a) {
  return a.spec().net.head == HeadKind::multi_discrete ? ActionKind::bins : ActionKind::continuous;
}
}  // namespace

ActionKind AgentPolicy::action_kind() const {
  return kind_of(frozen_.agent());
}

void AgentPolicy::act(const ActRequest& req, int32_t* bins, float* actions) {
  const int D = req.env.obs_dim(req.role);
  if (D != frozen_.obs_dim())
    throw std::invalid_argument(fmt::format("{}: the {} rod observes {} values, the agent {}",
                                            name_, role_name(req.role), D, frozen_.obs_dim()));
  if (action_kind() == ActionKind::bins)
    frozen_.act(req.obs, req.rows, bins, nullptr);
  else
    frozen_.act(req.obs, req.rows, nullptr, actions);
}

ActionKind LearnerPolicy::action_kind() const {
  return kind_of(agent_);
}

void LearnerPolicy::act(const ActRequest& req, int32_t* bins, float* actions) {
  const int n = req.rows;
  if (action_kind() == ActionKind::bins) {
    agent_.net.act(req.obs, n, agent_.rng, false, bins_, nullptr, logp_, values_);
    std::copy(bins_, bins_ + size_t(n) * agent_.spec().net.action_components(), bins);
  } else {
    agent_.net.act(req.obs, n, agent_.rng, false, nullptr, raw_actions_, logp_, values_);
    // the unclipped sample stays in the rollout; the batch gets it clipped
    const size_t k = size_t(n) * agent_.spec().net.action_components();
    for (size_t i = 0; i < k; ++i) actions[i] = std::clamp(raw_actions_[i], -1.0f, 1.0f);
  }
}

}  // namespace foos
