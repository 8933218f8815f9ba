// Evaluation of a striker or goalkeeper over a fixed number of episodes, with frozen
// normalisers: a learned agent or a scripted policy on one rod, the opponent rod scripted,
// a frozen agent or absent.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "engine/env.h"
#include "engine/scripted_policy.h"
#include "rl/agents/agent.h"
#include "rl/agents/policy_spec.h"
#include "rl/config/train_config.h"

namespace foos {

struct EvalResult {
  int64_t episodes = 0;
  double mean_return = 0;  // raw rewards of the evaluated rod
  double goal_rate = 0, behind_striker_rate = 0, mean_episode_steps = 0;
};

// Plays `episodes` episodes (the first episodes/E of each of E = min(episodes, 256)
// environments, so that the count does not depend on episode lengths) of env config `cfg`
// with `player` on role `role` and `opponent` on the other rod (none: idle or absent as cfg
// says). Statistics are those of `role`.
EvalResult evaluate(const EnvConfig& cfg, Role role, const PolicySpec& player,
                    const PolicySpec& opponent, int episodes, uint64_t seed, int threads);

// The evaluation of a training run (foos train --eval-episodes, DIR/eval.json): the learned
// agent (deterministic and sampled) and the scripted tracker on the same rod, against each
// baseline opponent: the striker against an empty goal and the tracker goalkeeper, the
// goalkeeper against the tracker striker. Returns {opponent: {player: {episodes,
// mean_return, goal_rate, behind_striker_rate, mean_episode_steps}}}; `log` gets one
// readable line per entry.
nlohmann::json evaluate_run(const TrainConfig& cfg, const Agent& agent, int episodes,
                            const std::function<void(const std::string&)>& log = {});

}  // namespace foos
