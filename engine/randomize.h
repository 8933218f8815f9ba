// Per-environment physics and sensors: the parameters of one episode, drawn from the
// config's `randomize` and `sensors` intervals (docs/sim-to-real.md).
#pragma once

#include <array>
#include <cstdint>
#include <utility>

#include "engine/batch_state.h"
#include "engine/table.h"
#include "kernels/physics.h"

namespace foos {

// The limits [lo, hi] of a randomisable parameter: those of its table key (materials.*,
// motors.*), which its randomize.* range must keep to; the one list of them.
std::pair<double, double> random_param_limits(RandomParam p);

// The randomisable parameters, in RandomParam order, of a table description.
using PhysicsValues = std::array<float, kNumRandomParams>;
PhysicsValues physics_values(const TableDesc& t);

// The kernels' per-lane constants of a table with `v` for its randomisable parameters and
// sub-steps of h seconds (make_step_params derives the same ones from the table).
kernels::LaneParams<float> lane_params(const PhysicsValues& v, float h);

// The values of episode `episode` of environment `id`: each `randomize`d parameter drawn
// uniformly from its range, the others the table's. A pure function of its arguments.
PhysicsValues draw_physics(const EnvConfig& cfg, uint64_t seed, uint32_t id, uint32_t episode);

// Lane `lane` of `out` gets the kernels' constants k.
void store_lane_params(const kernels::LaneParams<float>& k, EpisodeParams& out, int lane);

// Writes lane `lane` of `out`: the physics of draw_physics and the sensors' draws.
void draw_episode(const EnvConfig& cfg, uint64_t seed, uint32_t id, uint32_t episode,
                  EpisodeParams& out, int lane);

}  // namespace foos
