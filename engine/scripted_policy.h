// Scripted policies for either rod: the baselines every learned result is compared with.
//   idle:    centred and upright (commands drive the rod back to lateral 0, angle 0)
//   random:  a uniformly random action of the configured action space every step
//   tracker: follows the ball laterally with the nearest figure and kicks when the ball
//            is within reach in front of the rod
// They read the true batch state and write commands in [-1, 1], so they drive a rod
// through BatchEnv::set_commands exactly as a trained policy's actions would.
#pragma once

#include <cstdint>
#include <string>

#include "engine/env.h"

namespace foos {

enum class ScriptedKind : int { idle = 0, random = 1, tracker = 2 };

bool is_scripted_policy_name(const std::string& name);          // "idle", "random", "tracker"
ScriptedKind scripted_kind_from_name(const std::string& name);  // throws std::invalid_argument
const char* scripted_kind_name(ScriptedKind k);

// Commands [count][2] (lateral, angular) for environments [begin, begin + count) of rod r.
// `random` draws from a counter-based stream keyed by (seed, env, episode, episode step,
// rod), with env numbered from the batch's first_env, so it too is independent of batch
// size, threads and where in a larger batch the environment sits.
void scripted_commands(ScriptedKind kind, Role r, const BatchEnv& env, int begin, int count,
                       uint64_t seed, float* commands);

// Convenience: computes and applies the commands for all environments of rod r.
void apply_scripted(ScriptedKind kind, Role r, BatchEnv& env, uint64_t seed);

}  // namespace foos
