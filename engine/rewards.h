// Reward and observation encodings of the paper, shared by the step and the tests.
#pragma once

#include <cmath>

#include "engine/table.h"
#include "kernels/lanes.h"

namespace foos {

// The encodings are templates over the lane type (kernels/lanes.h): float for one
// environment, FloatW for a chunk; both evaluate the same operations in the same order.

// Ball x mapped to [-1, 1]: goal line -1, striker rod +1 (paper, 4.1).
template <class F>
inline F encode_ball_x(const TableDesc& t, F x) {
  return 2.0f * x / t.striker.x - 1.0f;
}
// Ball z mapped to [-1, 1] over the field width; the mouth spans |Z| <= goal_width / field_width.
template <class F>
inline F encode_ball_z(const TableDesc& t, F z) {
  return z / t.half_width();
}

// psi_striker = (psi_x + psi_z) / 2 with psi_x = -0.5 X + 0.5 and
// psi_z = min(-k |Z| + k, 1), k = 1.36 (eqs. 1 to 3).
template <class F>
inline F psi_striker(const RewardDesc& r, F X, F Z) {
  F psi_x = -0.5f * X + 0.5f;
  F psi_z = lanes::vmin(-r.psi_z_slope * lanes::vabs(Z) + r.psi_z_slope, lanes::splat<F>(1.0f));
  return 0.5f * (psi_x + psi_z);
}
// psi_goalkeeper = 0.5 X + 0.5 (eq. 6).
template <class F>
inline F psi_goalkeeper(F X) {
  return 0.5f * X + 0.5f;
}

// The potential the striker's shaping uses: eq. 1 in the striker task, eq. 8 in the game
// (psi'_striker = (psi_striker - psi_goalkeeper) / 2; the goalkeeper's is its negative, eq. 7).
template <class F>
inline F striker_potential(const TableDesc& t, const RewardDesc& r, Task task, F x, F z) {
  F X = encode_ball_x(t, x), Z = encode_ball_z(t, z);
  F ps = psi_striker(r, X, Z);
  return task == Task::striker ? ps : 0.5f * (ps - psi_goalkeeper(X));
}

}  // namespace foos
