// The batch state: nothing but arrays, one lane per environment (like MuJoCo's mjData,
// for E environments at once). Every array has `padded` entries, a multiple of the chunk
// width (BatchEnv::chunk_lanes()); lanes past num_envs are simulated but never read.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "engine/table.h"

namespace foos {

using LaneF = Eigen::Array<float, Eigen::Dynamic, 1>;    // one float per environment
using LaneI = Eigen::Array<int32_t, Eigen::Dynamic, 1>;  // one int per environment
using LaneU = Eigen::Array<uint32_t, Eigen::Dynamic, 1>;

struct RodState {
  LaneF lateral;      // m, offset from the centred position, |lateral| <= travel
  LaneF lateral_vel;  // m/s
  LaneF angle;        // rad, wrapped to [-pi, pi); 0 = figures upright (feet down),
                      // positive rotates the feet towards +x (towards the striker end)
  LaneF angular_vel;  // rad/s
  LaneF cmd_lateral;  // command in [-1, 1] (fraction of lateral_speed)
  LaneF cmd_angular;  // command in [-1, 1] (fraction of angular_speed)
  LaneF contact;      // 1 if a figure of this rod touched the ball during the last step
  void resize(int n);
};

struct BatchState {
  int padded = 0;
  // ball
  LaneF px, py, pz;  // m, ball centre
  LaneF vx, vy, vz;  // m/s
  LaneF wx, wy, wz;  // rad/s, angular velocity
  RodState rod[kNumRoles];
  // episode bookkeeping
  LaneI episode_step;  // control steps since the episode started
  LaneU episode;    // episodes started in this environment (0-based); spawn side alternates with it
  LaneF rest_time;  // s the ball has been at rest out of reach
  LaneF potential;  // psi of the current state from the striker's view (eq. 1 or 8)
  LaneI events;     // Event bits of the last step
  void resize(int n);
};

}  // namespace foos
