// The physics kernels of one sub-step, templated over the lane type (kernels/lanes.h):
// F = float is the scalar reference, F = FloatW steps kLanes environments at once.
//
// The pipeline of a sub-step (see docs/engine.md for the derivations):
//   motor_substep       rods: velocity command through an acceleration limit, travel stops
//   apply_ball_forces   gravity and air drag
//   build_contacts      field, corner ramps, walls, goal mouth (posts, crossbar), figures:
//                       normal, separation, surface velocity, target normal velocity
//   solve_contacts      sequential impulses: normal (non-penetration, restitution,
//                       speculative) and Coulomb friction with spin
//   roll_resist         rolling resistance and drilling-spin decay on the field
//   integrate_ball      p += v h
#pragma once

#include "kernels/lanes.h"

namespace foos::kernels {

using namespace foos::lanes;

inline constexpr int kMaxFiguresPerRod = 5;
inline constexpr int kRods = 2;
// field, 2 ramps, 2 side walls, goal end wall, far end wall, ceiling, 2 posts, crossbar,
// and the inside of the goal (2 side nets and the roof)
inline constexpr int kStaticContacts = 14;
inline constexpr int kMaxContacts = kStaticContacts + kRods * kMaxFiguresPerRod;
inline constexpr float kFar = 1.0e3f;  // separation of a contact switched off by a mask (m)

// Constants of a sub-step, derived once from the table description (engine/env.cpp).
struct StepParams {
  float h, inv_h;        // s, 1/s: sub-step length
  float r;               // m, ball radius
  float mass, inv_mass;  // kg, 1/kg
  float mass_t;          // kg, tangential effective mass of a solid sphere, 2m/7
  float r_over_inertia;  // 1/(kg m), r / I with I = 2/5 m r^2
  float gravity;         // m/s^2
  float drag_factor;     // 1 - linear_damping h
  float spin_factor;     // max(0, 1 - spin_damping h)
  float roll_dv;         // m/s, rolling_deceleration h
  float half_width, field_length, ceiling;
  float goal_half_width, goal_height;
  float ramp_height, ramp_slope;  // ramp plane y = H - slope d, d along the corner diagonal
  float ramp_inv_norm;            // 1 / sqrt(1 + slope^2)
  float rod_height, reach, figure_radius;
  float wall_e, wall_mu, field_mu, field_mu_static, figure_e, figure_mu;
  float restitution_threshold, slop, baumgarte;
  float rest_speed;
  int iterations;
  // rods: goalkeeper = 0, striker = 1
  float rod_x[kRods];
  float travel[kRods];
  int figures[kRods];  // 0 when the rod is absent (empty goal)
  float figure_z[kRods][kMaxFiguresPerRod];
  float lat_speed, lat_dv, ang_speed, ang_dv;  // limits and per-sub-step velocity steps
};

template <class F>
struct BallLanes {
  F px, py, pz, vx, vy, vz, wx, wy, wz;
};

template <class F>
struct RodLanes {
  F lat, latv, ang, angv;  // lateral offset (m), its velocity, angle (rad), its velocity
  F cmd_lat, cmd_ang;      // commands in [-1, 1]
  F contact;               // 1 once a figure of this rod touched the ball in this step
};

template <class F>
struct Contact {
  F nx, ny, nz;     // unit normal from the surface towards the ball centre
  F s;              // separation (m): distance from surface to ball surface, < 0 when overlapping
  F ux, uy, uz;     // velocity of the surface at the contact point (m/s)
  F target;         // lower bound on the relative normal velocity after the solve (m/s)
  F mu, mu_static;  // sliding and static friction coefficients
  F lambda;         // accumulated normal impulse (N s)
  F ptx, pty, ptz;  // accumulated friction impulse (N s)
};

// Rod servo (domain.md, "Motor model"): v <- v + clamp(cmd vmax - v, -a h, a h);
// x <- x + v h with the travel stops zeroing the velocity; the angle wraps to [-pi, pi).
template <class F>
inline void motor_substep(const StepParams& p, int rod, RodLanes<F>& r) {
  F dv = vclamp(r.cmd_lat * p.lat_speed - r.latv, -p.lat_dv, p.lat_dv);
  r.latv = r.latv + dv;
  F lat = r.lat + r.latv * p.h;
  F travel = splat<F>(p.travel[rod]);
  auto at_stop = vabs(lat) >= travel;
  r.lat = vclamp(lat, -travel, travel);
  r.latv = select(at_stop, splat<F>(0.0f), r.latv);
  F dw = vclamp(r.cmd_ang * p.ang_speed - r.angv, -p.ang_dv, p.ang_dv);
  r.angv = r.angv + dw;
  r.ang = wrap_angle(r.ang + r.angv * p.h);
}

template <class F>
inline void apply_ball_forces(const StepParams& p, BallLanes<F>& b) {
  b.vy = b.vy - p.gravity * p.h;
  b.vx = b.vx * p.drag_factor;
  b.vy = b.vy * p.drag_factor;
  b.vz = b.vz * p.drag_factor;
}

// Target normal velocity of a contact (Box2D v3 speculative contacts plus restitution):
//   s > 0:   vn >= -s / h            the ball may close the gap this sub-step, no further;
//   s <= 0:  vn >= -baumgarte min(s + slop, 0) / h   pushes out an overlap beyond the slop;
//   and if the ball hits this sub-step (s + vn0 h < 0) faster than the threshold,
//            vn >= -e vn0            it bounces with restitution e.
// vn0 is the relative normal velocity before the solve.
template <class F>
inline F contact_target(const StepParams& p, F s, F vn0, float e) {
  F spec =
      select(s > 0.0f, -s * p.inv_h, -p.baumgarte * vmin(s + p.slop, splat<F>(0.0f)) * p.inv_h);
  auto hits = mand(vn0 < -p.restitution_threshold, s + vn0 * p.h < 0.0f);
  return select(hits, vmax(spec, -e * vn0), spec);
}

template <class F>
inline void set_static(Contact<F>& c, const StepParams& p, const BallLanes<F>& b, F nx, F ny, F nz,
                       F s, float e, float mu, float mu_static) {
  c.nx = nx;
  c.ny = ny;
  c.nz = nz;
  c.s = s;
  c.ux = c.uy = c.uz = splat<F>(0.0f);
  F vn0 = b.vx * nx + b.vy * ny + b.vz * nz;
  c.target = contact_target(p, s, vn0, e);
  c.mu = splat<F>(mu);
  c.mu_static = splat<F>(mu_static);
  c.lambda = c.ptx = c.pty = c.ptz = splat<F>(0.0f);
}

// Capsule of one figure: segment from the rod axis point A = (x_rod, rod_height, z) along the
// foot direction d = (sin a, -cos a, 0) for `reach`, radius figure_radius. The closest point
// q = A + t d with t = clamp((c - A) . d, 0, reach); normal n = (c - q) / |c - q|.
// Surface velocity at the ball's contact point c - r n: the rod's lateral velocity plus
// omega z x (point - A) = omega (-(y - y_A), x - x_A, 0).
template <class F>
inline void figure_contact(Contact<F>& c, const StepParams& p, const BallLanes<F>& b, float rod_x,
                           F fig_z, F sin_a, F cos_a, F latv, F angv) {
  F ax = b.px - rod_x, ay = b.py - p.rod_height, az = b.pz - fig_z;
  F t = vclamp(ax * sin_a - ay * cos_a, 0.0f, p.reach);
  F dx = ax - t * sin_a, dy = ay + t * cos_a, dz = az;
  F dist = vsqrt(dx * dx + dy * dy + dz * dz);
  F inv = 1.0f / vmax(dist, splat<F>(1e-9f));
  c.nx = dx * inv;
  c.ny = dy * inv;
  c.nz = dz * inv;
  c.s = dist - p.r - p.figure_radius;
  // lever of the ball's contact point about the rod axis
  F lx = ax - p.r * c.nx, ly = ay - p.r * c.ny;
  c.ux = -angv * ly;
  c.uy = angv * lx;
  c.uz = latv;
  F vn0 = (b.vx - c.ux) * c.nx + (b.vy - c.uy) * c.ny + (b.vz - c.uz) * c.nz;
  c.target = contact_target(p, c.s, vn0, p.figure_e);
  c.mu = c.mu_static = splat<F>(p.figure_mu);
  c.lambda = c.ptx = c.pty = c.ptz = splat<F>(0.0f);
}

// Builds every contact of the ball; returns their number. Index layout: 0 field,
// then the static ones, then figures rod by rod (figure_first[rod] is the first index).
template <class F>
inline int build_contacts(const StepParams& p, const BallLanes<F>& b, const RodLanes<F>* rods,
                          Contact<F>* cs, int* figure_first, F radius, bool* active) {
  const F zero = splat<F>(0.0f), one = splat<F>(1.0f), far = splat<F>(kFar);
  const float e = p.wall_e;
  // field y = 0
  set_static(cs[0], p, b, zero, one, zero, b.py - p.r, e, p.field_mu, p.field_mu_static);
  // corner ramps at (0, +-w/2): plane y = H - slope d, d = (x + w/2 -+ z) / sqrt 2 the
  // distance from the corner along the diagonal into the field. Its normal is
  // (slope ux, 1, slope uz) / sqrt(1 + slope^2) with u the diagonal direction.
  {
    const float k = 0.70710678f;
    F d_pos = (b.px + (p.half_width - b.pz)) * k;  // corner z = +w/2, u = (k, 0, -k)
    F d_neg = (b.px + (p.half_width + b.pz)) * k;  // corner z = -w/2, u = (k, 0, +k)
    float nxz = p.ramp_slope * k * p.ramp_inv_norm, ny = p.ramp_inv_norm;
    F s_pos = (b.py - p.ramp_height + p.ramp_slope * d_pos) * p.ramp_inv_norm - p.r;
    F s_neg = (b.py - p.ramp_height + p.ramp_slope * d_neg) * p.ramp_inv_norm - p.r;
    if (p.ramp_height <= 0.0f) s_pos = s_neg = far;  // uniform: the same for every lane
    set_static(cs[1], p, b, splat<F>(nxz), splat<F>(ny), splat<F>(-nxz), s_pos, e, p.field_mu,
               p.field_mu_static);
    set_static(cs[2], p, b, splat<F>(nxz), splat<F>(ny), splat<F>(nxz), s_neg, e, p.field_mu,
               p.field_mu_static);
  }
  // side walls z = +-w/2
  set_static(cs[3], p, b, zero, zero, -one, (p.half_width - b.pz) - p.r, e, p.wall_mu, p.wall_mu);
  set_static(cs[4], p, b, zero, zero, one, (b.pz + p.half_width) - p.r, e, p.wall_mu, p.wall_mu);
  // goal end wall x = 0, open where the ball centre is inside the mouth
  auto in_mouth_z = vabs(b.pz) < p.goal_half_width;
  auto in_mouth = mand(in_mouth_z, b.py < p.goal_height);
  set_static(cs[5], p, b, one, zero, zero, select(in_mouth, far, b.px - p.r), e, p.wall_mu,
             p.wall_mu);
  // far end wall and ceiling close the table volume
  set_static(cs[6], p, b, -one, zero, zero, (p.field_length - b.px) - p.r, e, p.wall_mu, p.wall_mu);
  set_static(cs[7], p, b, zero, -one, zero, (p.ceiling - b.py) - p.r, e, p.wall_mu, p.wall_mu);
  // goal posts: vertical edges (x = 0, z = +-g); distance in the x-z plane
  for (int side = 0; side < 2; ++side) {
    float zpost = side == 0 ? p.goal_half_width : -p.goal_half_width;
    F dx = b.px, dz = b.pz - zpost;
    F dist = vsqrt(dx * dx + dz * dz);
    F inv = 1.0f / vmax(dist, splat<F>(1e-9f));
    set_static(cs[8 + side], p, b, dx * inv, zero, dz * inv, dist - p.r, e, p.wall_mu, p.wall_mu);
  }
  // crossbar: horizontal edge (x = 0, y = goal_height) across the mouth
  {
    F dx = b.px, dy = b.py - p.goal_height;
    F dist = vsqrt(dx * dx + dy * dy);
    F inv = 1.0f / vmax(dist, splat<F>(1e-9f));
    set_static(cs[10], p, b, dx * inv, dy * inv, zero, select(in_mouth_z, dist - p.r, far), e,
               p.wall_mu, p.wall_mu);
  }
  // inside the goal (ball centre behind the goal line): its sides z = +-g and roof y = h keep
  // a ball that entered through the mouth from leaving it sideways or upwards
  auto inside_goal = b.px < 0.0f;
  set_static(cs[11], p, b, zero, zero, -one,
             select(inside_goal, (p.goal_half_width - b.pz) - p.r, far), e, p.wall_mu, p.wall_mu);
  set_static(cs[12], p, b, zero, zero, one,
             select(inside_goal, (b.pz + p.goal_half_width) - p.r, far), e, p.wall_mu, p.wall_mu);
  set_static(cs[13], p, b, zero, -one, zero, select(inside_goal, (p.goal_height - b.py) - p.r, far),
             e, p.wall_mu, p.wall_mu);
  int n = kStaticContacts;
  for (int rod = 0; rod < kRods; ++rod) {
    figure_first[rod] = n;
    if (p.figures[rod] == 0) continue;
    F sin_a, cos_a;
    vsincos(rods[rod].ang, sin_a, cos_a);
    for (int f = 0; f < p.figures[rod]; ++f)
      figure_contact(cs[n++], p, b, p.rod_x[rod], rods[rod].lat + p.figure_z[rod][f], sin_a, cos_a,
                     rods[rod].latv, rods[rod].angv);
  }
  figure_first[kRods] = n;
  // Contacts beyond the lane's radius are switched off in that lane; a contact switched off
  // in every lane of the chunk is not solved at all (the same thing, cheaper).
  for (int i = 0; i < n; ++i) {
    auto near = cs[i].s < radius;
    cs[i].target = select(near, cs[i].target, splat<F>(-kFar * p.inv_h));
    active[i] = any_lane(near);
  }
  return n;
}

// The radius beyond which a contact cannot act in this sub-step. A contact acts only if
// vn = (v - u) . n < -s / h at some point of the solve. |v| during the solve is bounded by
// the ball's speed plus what the figures can impart, about (1 + e) (|v| + u), so with
// |v|_1 >= |v| and u the fastest figure point of this lane's rods, s > h (3 (|v|_1 + u) + 1)
// leaves the contact inactive. Each lane's radius depends on its own state only.
template <class F>
inline F contact_radius(const StepParams& p, const BallLanes<F>& b, const RodLanes<F>* rods) {
  F v = vabs(b.vx) + vabs(b.vy) + vabs(b.vz);
  const float lever = p.reach + p.figure_radius + 2 * p.r;
  F u = splat<F>(0.0f);
  for (int r = 0; r < kRods; ++r)
    if (p.figures[r] > 0) u = vmax(u, vabs(rods[r].latv) + vabs(rods[r].angv) * lever);
  return p.h * (3.0f * (v + u) + 1.0f) + p.slop;
}

// Sequential impulses on one contact of a sphere against a kinematic surface.
// Normal: the lever is along n, so the effective mass is m and vn = (v - u) . n.
// Friction: vt = (v - u - r w x n) minus its normal part; effective mass of a solid sphere
// m_t = 1 / (1/m + r^2 / I) = 2m/7; the accumulated impulse is clamped to the cone
// |P_t| <= mu lambda; it changes v by P_t / m and w by (-r n) x P_t / I.
template <class F>
inline void solve_contact(const StepParams& p, BallLanes<F>& b, Contact<F>& c) {
  F rvx = b.vx - c.ux, rvy = b.vy - c.uy, rvz = b.vz - c.uz;
  F vn = rvx * c.nx + rvy * c.ny + rvz * c.nz;
  F lambda_new = vmax(c.lambda + (c.target - vn) * p.mass, splat<F>(0.0f));
  F dl = (lambda_new - c.lambda) * p.inv_mass;
  c.lambda = lambda_new;
  b.vx = b.vx + dl * c.nx;
  b.vy = b.vy + dl * c.ny;
  b.vz = b.vz + dl * c.nz;
  // Friction. With no normal load and no accumulated friction impulse in any lane the cone
  // is |P_t| <= 0 and the update is exactly zero: skip it (bit-safe, see canonical_zeros).
  auto loaded = mor(c.lambda > 0.0f, (c.ptx * c.ptx + c.pty * c.pty + c.ptz * c.ptz) > 0.0f);
  if (!any_lane(loaded)) return;
  rvx = b.vx - c.ux;
  rvy = b.vy - c.uy;
  rvz = b.vz - c.uz;
  // contact point velocity adds w x (-r n)
  F cx = rvx - p.r * (b.wy * c.nz - b.wz * c.ny);
  F cy = rvy - p.r * (b.wz * c.nx - b.wx * c.nz);
  F cz = rvz - p.r * (b.wx * c.ny - b.wy * c.nx);
  F cn = cx * c.nx + cy * c.ny + cz * c.nz;
  F tx = cx - cn * c.nx, ty = cy - cn * c.ny, tz = cz - cn * c.nz;
  F slip = vsqrt(tx * tx + ty * ty + tz * tz);
  // static friction holds a contact that barely slips
  F mu = select(slip < p.rest_speed, c.mu_static, c.mu);
  F limit = mu * c.lambda;
  F ax = c.ptx - p.mass_t * tx, ay = c.pty - p.mass_t * ty, az = c.ptz - p.mass_t * tz;
  F mag = vsqrt(ax * ax + ay * ay + az * az);
  F scale = select(mag > limit, limit / vmax(mag, splat<F>(1e-12f)), splat<F>(1.0f));
  ax = ax * scale;
  ay = ay * scale;
  az = az * scale;
  F dx = ax - c.ptx, dy = ay - c.pty, dz = az - c.ptz;
  c.ptx = ax;
  c.pty = ay;
  c.ptz = az;
  b.vx = b.vx + dx * p.inv_mass;
  b.vy = b.vy + dy * p.inv_mass;
  b.vz = b.vz + dz * p.inv_mass;
  // dw = (-r n) x dP / I = -(r / I) (n x dP)
  b.wx = b.wx - p.r_over_inertia * (c.ny * dz - c.nz * dy);
  b.wy = b.wy - p.r_over_inertia * (c.nz * dx - c.nx * dz);
  b.wz = b.wz - p.r_over_inertia * (c.nx * dy - c.ny * dx);
}

// Figures first, the table's planes last: when a kinematic foot squeezes the ball against
// the field or a wall, the last word is the static surface's, so the ball squirts out past
// the foot (overlapping it briefly, corrected by the next sub-steps) and never through the
// table.
template <class F>
inline void solve_contacts(const StepParams& p, BallLanes<F>& b, Contact<F>* cs, int n,
                           const bool* active) {
  for (int it = 0; it < p.iterations; ++it) {
    for (int i = kStaticContacts; i < n; ++i)
      if (active[i]) solve_contact(p, b, cs[i]);
    for (int i = 0; i < kStaticContacts; ++i)
      if (active[i]) solve_contact(p, b, cs[i]);
  }
}

// Rolling resistance on the field (contact 0 carried load): the horizontal velocity loses
// rolling_deceleration h in magnitude, and the horizontal spin is scaled by the same factor
// so a rolling ball stays rolling (v = w x r n). Spin about the vertical decays.
template <class F>
inline void roll_resist(const StepParams& p, BallLanes<F>& b, const Contact<F>& field) {
  auto loaded = field.lambda > 0.0f;
  F speed = vsqrt(b.vx * b.vx + b.vz * b.vz);
  F k = vmax(speed - p.roll_dv, splat<F>(0.0f)) / vmax(speed, splat<F>(1e-12f));
  k = select(loaded, k, splat<F>(1.0f));
  b.vx = b.vx * k;
  b.vz = b.vz * k;
  b.wx = b.wx * k;
  b.wz = b.wz * k;
  b.wy = b.wy * select(loaded, splat<F>(p.spin_factor), splat<F>(1.0f));
}

template <class F>
inline void integrate_ball(const StepParams& p, BallLanes<F>& b) {
  b.px = b.px + b.vx * p.h;
  b.py = b.py + b.vy * p.h;
  b.pz = b.pz + b.vz * p.h;
}

// x + 0 turns -0 into +0 and leaves every other value alone. A contact that is not solved
// and one solved with a zero impulse then leave bit-identical states (v + (-0) can flip the
// sign of a zero velocity), so skipping never depends on which lanes share a chunk.
template <class F>
inline void canonical_zeros(BallLanes<F>& b) {
  for (F* x : {&b.px, &b.py, &b.pz, &b.vx, &b.vy, &b.vz, &b.wx, &b.wy, &b.wz}) *x = *x + 0.0f;
}

// One full sub-step of the ball and both rods.
template <class F>
inline void substep(const StepParams& p, BallLanes<F>& b, RodLanes<F>* rods) {
  for (int r = 0; r < kRods; ++r)
    if (p.figures[r] > 0) motor_substep(p, r, rods[r]);
  apply_ball_forces(p, b);
  Contact<F> cs[kMaxContacts];
  bool active[kMaxContacts];
  int first[kRods + 1];
  int n = build_contacts(p, b, rods, cs, first, contact_radius(p, b, rods), active);
  solve_contacts(p, b, cs, n, active);
  roll_resist(p, b, cs[0]);
  integrate_ball(p, b);
  canonical_zeros(b);
  for (int r = 0; r < kRods; ++r)
    for (int i = first[r]; i < first[r + 1]; ++i)
      rods[r].contact = vmax(rods[r].contact, mask_to_float(cs[i].lambda > 0.0f));
}

}  // namespace foos::kernels
