// Helpers for the physics tests: one environment placed by hand, stepped with fixed commands.
#pragma once

#include <cmath>
#include <vector>

#include "engine/env.h"

namespace foos::test {

// A config whose episodes never end on their own (no rest rule, long time limit), so a
// test can watch the physics for as long as it likes. Goals and behind-striker still end.
inline EnvConfig physics_config(bool keeper = true) {
  EnvConfig cfg;
  cfg.table.time_limit = 3600.0f;
  cfg.table.rest_time = 3600.0f;
  cfg.goalkeeper_present = keeper;
  return cfg;
}

struct Ball {
  float x, y, z, vx = 0, vy = 0, vz = 0, wx = 0, wy = 0, wz = 0;
};

inline void place_ball(BatchEnv& env, int i, const Ball& b) {
  BatchState& s = env.mutable_state();
  s.px[i] = b.x, s.py[i] = b.y, s.pz[i] = b.z;
  s.vx[i] = b.vx, s.vy[i] = b.vy, s.vz[i] = b.vz;
  s.wx[i] = b.wx, s.wy[i] = b.wy, s.wz[i] = b.wz;
}

inline void place_rod(BatchEnv& env, int i, Role r, float lateral, float angle,
                      float lateral_vel = 0, float angular_vel = 0) {
  RodState& rs = env.mutable_state().rod[int(r)];
  rs.lateral[i] = lateral, rs.angle[i] = angle, rs.lateral_vel[i] = lateral_vel,
  rs.angular_vel[i] = angular_vel;
}

inline void command(BatchEnv& env, Role r, float lateral, float angular) {
  std::vector<float> c(size_t(env.num_envs()) * 2);
  for (int i = 0; i < env.num_envs(); ++i) c[2 * i] = lateral, c[2 * i + 1] = angular;
  env.set_commands(r, 0, env.num_envs(), c.data());
}

inline float speed(const EnvSnapshot& s) {
  return std::sqrt(s.ball_vel[0] * s.ball_vel[0] + s.ball_vel[1] * s.ball_vel[1] +
                   s.ball_vel[2] * s.ball_vel[2]);
}

// Distance from the ball centre to the axis segment of figure f of rod r.
inline float figure_distance(const TableDesc& t, const EnvSnapshot& s, Role r, int f) {
  const RodDesc& rod = t.rod(r);
  float a = s.rod_angle[int(r)];
  float dx = std::sin(a), dy = -std::cos(a);
  float ax = s.ball_pos[0] - rod.x, ay = s.ball_pos[1] - t.rod_height;
  float az = s.ball_pos[2] - (rod.figure_offsets[f] + s.rod_lateral[int(r)]);
  float tt = std::fmin(std::fmax(ax * dx + ay * dy, 0.0f), t.figure_reach);
  float ex = ax - tt * dx, ey = ay - tt * dy;
  return std::sqrt(ex * ex + ey * ey + az * az);
}

}  // namespace foos::test
