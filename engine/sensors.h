// The sensors and actuators of a real table (the config's `sensors` section): a camera that
// sees the ball late, noisily and now and then not at all, and rods whose commands act late.
// The rods' own encoders stay exact. docs/sim-to-real.md describes the model.
#pragma once

#include <cstdint>

#include "engine/batch_state.h"
#include "engine/table.h"

namespace foos {

// Environment `lane` (numbered `id`) has just spawned: frame 0 of its episode is the ball
// where it was placed, as the camera sees it; the observation shows it.
void sensor_spawn(const EnvConfig& cfg, uint64_t seed, uint32_t id, BatchState& s, int lane);

// Before the physics of lanes [base, base + n): records the commands given for this step and
// sets the ones that act in it, those given act_latency steps ago (0 before the episode's
// first one arrives).
void sensor_commands(BatchState& s, int base, int n);

// After the physics of lanes [base, base + n) (episode_step already counts this step): this
// step's camera frame and the frame the observation shows, obs_latency steps old. Lane i
// is environment first_env + i, or first_env + (i mod env_period) (BatchEnv::env_id).
void sensor_frames(const EnvConfig& cfg, uint64_t seed, int first_env, int env_period,
                   BatchState& s, int base, int n);

}  // namespace foos
