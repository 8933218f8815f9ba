// Reward and observation encodings of the paper, shared by the step and the tests.
#pragma once

#include <cmath>

#include "engine/table.h"

namespace foos {

// Ball x mapped to [-1, 1]: goal line -1, striker rod +1 (paper, 4.1).
inline float encode_ball_x(const TableDesc& t, float x) {
  return 2.0f * x / t.striker.x - 1.0f;
}
// Ball z mapped to [-1, 1] over the field width; the mouth spans |Z| <= goal_width / field_width.
inline float encode_ball_z(const TableDesc& t, float z) {
  return z / t.half_width();
}

// psi_striker = (psi_x + psi_z) / 2 with psi_x = -0.5 X + 0.5 and
// psi_z = min(-k |Z| + k, 1), k = 1.36 (eqs. 1 to 3).
inline float psi_striker(const TableDesc& t, float X, float Z) {
  float psi_x = -0.5f * X + 0.5f;
  float psi_z = std::fmin(-t.psi_z_slope * std::fabs(Z) + t.psi_z_slope, 1.0f);
  return 0.5f * (psi_x + psi_z);
}
// psi_goalkeeper = 0.5 X + 0.5 (eq. 6).
inline float psi_goalkeeper(float X) {
  return 0.5f * X + 0.5f;
}

// The potential the striker's shaping uses: eq. 1 in the striker task, eq. 8 in the game
// (psi'_striker = (psi_striker - psi_goalkeeper) / 2; the goalkeeper's is its negative, eq. 7).
inline float striker_potential(const TableDesc& t, Task task, float x, float z) {
  float X = encode_ball_x(t, x), Z = encode_ball_z(t, z);
  float ps = psi_striker(t, X, Z);
  return task == Task::striker ? ps : 0.5f * (ps - psi_goalkeeper(X));
}

}  // namespace foos
