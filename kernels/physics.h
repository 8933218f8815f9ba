// The physics kernels of one sub-step, templated over the lane type (kernels/lanes.h):
// F = float is the scalar reference, F = FloatW steps kLanes environments at once.
//
// The pipeline of a sub-step (see docs/engine.md for the derivations):
//   motor_substep       rods: velocity command through an acceleration limit, travel stops
//   apply_ball_forces   gravity and air drag
//   ContactSolver       figures, then field, corner ramps, walls, goal mouth (posts,
//                       crossbar): normal, separation, surface velocity and target normal
//                       velocity of each contact (a foot that pins the ball against the
//                       field stops on it), then its sequential impulses: normal
//                       (non-penetration, speculative) and Coulomb friction with spin;
//                       contacts that cannot act are skipped (exactly); then restitution
//                       on the contacts that carried load
//   roll_resist         rolling resistance and drilling-spin decay on the field
//   integrate_ball      p += v h (plus the bounces' move back to the surface, restitute)
#pragma once

#include "kernels/lanes.h"

// The small kernels are inlined into their callers, so a chunk's lanes stay in registers.
// ContactSolver's two passes (figures, statics) stay separate functions: inlined into the
// chunk loop they spilled registers and measured slower. So does the rare squeeze solve
// (squeeze_solve, 0.5 % of the figure contacts). None takes a lane value by value.
#define FOOS_INLINE inline __attribute__((always_inline))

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
  float ramp_length;              // m, d of the ramp's foot line, where it meets the field
  float ramp_inv_norm;            // 1 / sqrt(1 + slope^2)
  float rod_height, reach, figure_radius;
  float wall_e, wall_mu, field_mu, field_mu_static, figure_e, figure_mu;
  float restitution_threshold, slop, baumgarte;
  float rest_speed;
  float nip_cos;       // cos(2 atan(min(field static friction, figure friction))) (pin_rod)
  float nip_cos_wall;  // cos(2 atan(min(wall friction, figure friction))): the same at a wall
  float pinch_mu;      // min(field static, wall and figure friction): a ball jammed in a corner
  int iterations;
  float lever_pad;     // m, sqrt(2) r: |lever|_1 <= |a_x| + |a_y| + lever_pad (ContactSolver)
  bool cull_contacts;  // skip contacts that cannot act (exact; off only to test that it is)
  // rods: goalkeeper = 0, striker = 1
  float rod_x[kRods];
  float travel[kRods];
  int figures[kRods];  // 0 when the rod is absent (empty goal)
  float figure_z[kRods][kMaxFiguresPerRod];
  float lat_speed, lat_dv, ang_speed, ang_dv;  // limits and per-sub-step velocity steps
  // What a command of 1 asks for (motor_substep): the table's speed above (false: every
  // lane's own limit clips it), or every lane's own limit (true: randomize.command_scale
  // `limit`). The same on a fixed table, whose lanes have the table's limits.
  bool commands_at_limit;
};

// The constants that may differ from one environment to the next, lane by lane: the
// materials' coefficients and the rods' limits, drawn per episode from the config's
// `randomize` ranges (engine/randomize.cpp). A fixed table gives every lane StepParams'
// values (of_table). The kernels do the same arithmetic either way, so a lane's result
// depends only on its own values, never on whether its neighbours share them.
template <class F>
struct LaneParams {
  F field_mu, field_mu_static, wall_e, wall_mu, figure_e, figure_mu;
  F roll_dv;                          // m/s, rolling_deceleration h
  F nip_cos, nip_cos_wall, pinch_mu;  // derived from the frictions as in StepParams
  F lat_speed, lat_dv, ang_speed, ang_dv;

  static LaneParams of_table(const StepParams& p) {
    auto s = [](float x) { return splat<F>(x); };
    return {s(p.field_mu),  s(p.field_mu_static), s(p.wall_e),    s(p.wall_mu),      s(p.figure_e),
            s(p.figure_mu), s(p.roll_dv),         s(p.nip_cos),   s(p.nip_cos_wall), s(p.pinch_mu),
            s(p.lat_speed), s(p.lat_dv),          s(p.ang_speed), s(p.ang_dv)};
  }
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

// The geometry of one contact in one sub-step (computed where it is solved, never stored).
template <class F>
struct Contact {
  F nx, ny, nz;     // unit normal from the surface towards the ball centre
  F s;              // separation (m): distance from surface to ball surface, < 0 when overlapping
  F ux, uy, uz;     // velocity of the surface at the contact point (m/s)
  F target;         // lower bound on the relative normal velocity after the solve (m/s)
  F vn0;            // relative normal velocity before this sub-step's forces (m/s)
  F e;              // restitution
  F mu, mu_static;  // sliding and static friction coefficients
  bool two_mu = false;  // mu_static applies below the slip speed (the field and ramps)
};

// What the restitution pass needs of a contact that was solved (ContactSolver::restitute).
template <class F>
struct Bounce {
  F nx, ny, nz, ux, uy, uz;  // normal and surface velocity, as solved
  F s, target;               // separation and target normal velocity, as solved
  F loaded;  // 1 where it carried normal impulse (one iteration; kMulti reads the accumulator)
  F may;     // 1 where it also approached faster than the threshold before the sub-step
  F t_hit;   // time of impact where it bounced from s > 0, else -1 (restitute)
  F e;       // restitution
};

// The impulses a contact has accumulated in this sub-step's solve.
template <class F>
struct Impulse {
  F lambda;         // normal impulse (N s)
  F ptx, pty, ptz;  // friction impulse (N s)
};

// A static plane a foot can squeeze the ball against (ContactSolver::opposing_plane), per
// lane: unit normal m (into the table), the ball's separation from it, n . m for the foot's
// normal n, and the cosine of the plane's nip angle.
template <class F>
struct Plane {
  F mx, my, mz, s, cm, nip_cos;
};

// The two static planes a foot squeezes the ball against most (a corner: the field and a
// wall), per lane; cm = 2 where there is none.
template <class F>
struct Pinch {
  Plane<F> first, second;
};

// Rod servo (domain.md, "Motor model"): v <- v + clamp(target - v, -a h, a h);
// x <- x + v h with the travel stops zeroing the velocity; the angle wraps to [-pi, pi).
// The target is cmd times the table's speed s, clipped at the lane's limit vmax: a servo
// tracks the speed it is asked for and saturates at its own limit, so a randomised limit
// changes only the commands that ask for more than it. The clip is on the command,
// |cmd| <= vmax / s, so that the target stays one product, as before. With
// commands_at_limit, s is vmax itself: the limit scales every command. On a fixed table
// vmax = s, vmax / s = 1 exactly, |cmd| <= 1 already, and the clip changes no bit.
template <class F>
FOOS_INLINE void motor_substep(const StepParams& p, const LaneParams<F>& k, int rod,
                               RodLanes<F>& r) {
  const F lat_scale = p.commands_at_limit ? k.lat_speed : splat<F>(p.lat_speed);
  const F ang_scale = p.commands_at_limit ? k.ang_speed : splat<F>(p.ang_speed);
  const F lat_max = k.lat_speed / lat_scale, ang_max = k.ang_speed / ang_scale;
  const F cmd_lat = vclamp(r.cmd_lat, -lat_max, lat_max);
  const F cmd_ang = vclamp(r.cmd_ang, -ang_max, ang_max);
  F dv = vclamp(cmd_lat * lat_scale - r.latv, -k.lat_dv, k.lat_dv);
  r.latv = r.latv + dv;
  F lat = r.lat + r.latv * p.h;
  F travel = splat<F>(p.travel[rod]);
  auto at_stop = vabs(lat) >= travel;
  r.lat = vclamp(lat, -travel, travel);
  r.latv = select(at_stop, splat<F>(0.0f), r.latv);
  F dw = vclamp(cmd_ang * ang_scale - r.angv, -k.ang_dv, k.ang_dv);
  r.angv = r.angv + dw;
  r.ang = wrap_angle(r.ang + r.angv * p.h);
}

// Closest point of a figure's capsule axis to the ball centre at (ax, ay, dz) from the rod
// axis point A, the foot along d = (sin a, -cos a, 0): q = A + t d, t = clamp(a . d, 0,
// reach); n = (c - q) / |c - q| (from the figure towards the ball), dist = |c - q|.
template <class F>
FOOS_INLINE void capsule_closest(float reach, F sin_a, F cos_a, F ax, F ay, F dz, F& nx, F& ny,
                                 F& nz, F& dist) {
  F t = vclamp(ax * sin_a - ay * cos_a, 0.0f, reach);
  F dx = ax - t * sin_a, dy = ay + t * cos_a;
  dist = vsqrt(dx * dx + dy * dy + dz * dz);
  F inv = 1.0f / vmax(dist, splat<F>(1e-9f));
  nx = dx * inv;
  ny = dy * inv;
  nz = dz * inv;
}

// Where a foot turning from angle a0 to a1 (its lateral offset fixed, the ball centre at
// (ax, ay, dz) from the rod axis point) meets the ball: an angle from a0 whose separation
// is still >= 0, next to the first one below it (s0 = s(a0) >= 0 > s1 = s(a1); a0 itself
// if s0 < 0), with the capsule normal n and the separation s_lo there. n, sin_lo and
// cos_lo come in for a0 (its sin and cos) and go out for the angle returned.
// Regula falsi with the Illinois modification on s, which is smooth along the sweep: each
// step replaces the end of the bracket with the same sign as the secant's root, and halves
// the kept end's value when the same end is kept twice in a row, so both ends close in;
// 4 steps from a bracket of at most 0.31 rad. The angle returned is the bracket's outer
// end, never inside the ball.
template <class F>
FOOS_INLINE F meeting_angle(const StepParams& p, F a0, F s0, F a1, F s1, F ax, F ay, F dz, F& nx,
                            F& ny, F& nz, F& sin_lo, F& cos_lo, F& s_lo) {
  const float radii = p.r + p.figure_radius;
  F lo = a0, hi = a1, flo = s0, fhi = s1;
  F side = splat<F>(0.0f);  // +1 after the outer end moved, -1 after the inner end moved
  for (int it = 0; it < 4; ++it) {
    // the secant's root, kept inside the bracket (s0 may be a hair below 0, within the
    // slop, and then both ends are negative)
    F x = hi - fhi * (hi - lo) / vmin(fhi - flo, splat<F>(-1e-12f));
    x = vclamp(x, vmin(lo, hi), vmax(lo, hi));
    F sn, cs, mx, my, mz, dist;
    vsincos(wrap_angle(x), sn, cs);
    capsule_closest(p.reach, sn, cs, ax, ay, dz, mx, my, mz, dist);
    F fx = dist - radii;
    auto outer = fx >= 0.0f;
    // Illinois: the end kept for the second time in a row has its value halved
    fhi = select(mand(outer, side > 0.0f), 0.5f * fhi, fhi);
    flo = select(mand(mnot(outer), side < 0.0f), 0.5f * flo, flo);
    lo = select(outer, x, lo);
    flo = select(outer, fx, flo);
    s_lo = select(outer, fx, s_lo);
    hi = select(outer, hi, x);
    fhi = select(outer, fhi, fx);
    nx = select(outer, mx, nx);
    ny = select(outer, my, ny);
    nz = select(outer, mz, nz);
    sin_lo = select(outer, sn, sin_lo);
    cos_lo = select(outer, cs, cos_lo);
    side = select(outer, splat<F>(1.0f), splat<F>(-1.0f));
  }
  return lo;
}

template <class F>
FOOS_INLINE void apply_ball_forces(const StepParams& p, BallLanes<F>& b) {
  b.vy = b.vy - p.gravity * p.h;
  b.vx = b.vx * p.drag_factor;
  b.vy = b.vy * p.drag_factor;
  b.vz = b.vz * p.drag_factor;
}

// Target normal velocity of a contact in the solve (Box2D v3 speculative contacts):
//   s > 0:   vn >= -s / h            the ball may close the gap this sub-step, no further;
//   s <= 0:  vn >= -baumgarte min(s + slop, 0) / h   pushes out an overlap beyond the slop.
// Restitution is not part of the target: it is a pass of its own after the solve
// (ContactSolver::restitute), as Box2D v3's b2ApplyRestitution.
template <class F>
FOOS_INLINE F contact_target(const StepParams& p, F s) {
  return select(s > 0.0f, -s * p.inv_h, -p.baumgarte * vmin(s + p.slop, splat<F>(0.0f)) * p.inv_h);
}

// Sequential impulses on one contact of a sphere against a kinematic surface.
// Normal: the lever is along n, so the effective mass is m and vn = (v - u) . n.
// Friction: vt = (v - u - r w x n) minus its normal part; effective mass of a solid sphere
// m_t = 1 / (1/m + r^2 / I) = 2m/7; the accumulated impulse is clamped to the cone
// |P_t| <= mu lambda; it changes v by P_t / m and w by (-r n) x P_t / I.
template <class F>
FOOS_INLINE void solve_contact(const StepParams& p, BallLanes<F>& b, const Contact<F>& c,
                               Impulse<F>& acc) {
  F rvx = b.vx - c.ux, rvy = b.vy - c.uy, rvz = b.vz - c.uz;
  F vn = rvx * c.nx + rvy * c.ny + rvz * c.nz;
  F lambda_new = vmax(acc.lambda + (c.target - vn) * p.mass, splat<F>(0.0f));
  F dl = (lambda_new - acc.lambda) * p.inv_mass;
  acc.lambda = lambda_new;
  b.vx = b.vx + dl * c.nx;
  b.vy = b.vy + dl * c.ny;
  b.vz = b.vz + dl * c.nz;
  // Friction. With no normal load and no accumulated friction impulse in any lane the cone
  // is |P_t| <= 0 and the update is exactly zero: skip it (bit-safe, see canonical_zeros).
  auto loaded =
      mor(acc.lambda > 0.0f, (acc.ptx * acc.ptx + acc.pty * acc.pty + acc.ptz * acc.ptz) > 0.0f);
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
  // static friction holds a contact that barely slips (only the field's two coefficients
  // differ; figures and walls skip the slip speed)
  F limit = c.mu * acc.lambda;
  if (c.two_mu) {
    F slip = vsqrt(tx * tx + ty * ty + tz * tz);
    limit = select(slip < p.rest_speed, c.mu_static, c.mu) * acc.lambda;
  }
  F ax = acc.ptx - p.mass_t * tx, ay = acc.pty - p.mass_t * ty, az = acc.ptz - p.mass_t * tz;
  F mag = vsqrt(ax * ax + ay * ay + az * az);
  F scale = select(mag > limit, limit / vmax(mag, splat<F>(1e-12f)), splat<F>(1.0f));
  ax = ax * scale;
  ay = ay * scale;
  az = az * scale;
  F dx = ax - acc.ptx, dy = ay - acc.pty, dz = az - acc.ptz;
  acc.ptx = ax;
  acc.pty = ay;
  acc.ptz = az;
  b.vx = b.vx + dx * p.inv_mass;
  b.vy = b.vy + dy * p.inv_mass;
  b.vz = b.vz + dz * p.inv_mass;
  // dw = (-r n) x dP / I = -(r / I) (n x dP)
  b.wx = b.wx - p.r_over_inertia * (c.ny * dz - c.nz * dy);
  b.wy = b.wy - p.r_over_inertia * (c.nz * dx - c.nx * dz);
  b.wz = b.wz - p.r_over_inertia * (c.nx * dy - c.ny * dx);
}

template <class F>
FOOS_INLINE F speed_l1(const BallLanes<F>& b) {
  return vabs(b.vx) + vabs(b.vy) + vabs(b.vz);
}

// The contact solve of one sub-step. Each contact's geometry (normal, separation, surface
// velocity, target) is computed where it is solved and never stored: with one iteration
// (the default) the whole solve stays in registers. Figures first, the table's planes last:
// when a kinematic foot squeezes the ball against the field or a wall, the last word is the
// static surface's, so the ball squirts out past the foot (overlapping it briefly, corrected
// by the next sub-steps) and never through the table.
//
// Skipping idle contacts (exact). With zero accumulated impulse a contact acts only if
// target > vn. For s > 0 the target is -s / h (restitution is not in the target). Since
// |vn| <= |v - u|_2 <= |v|_1 + |u|_1, a contact with
//   s >= h (|v|_1 + |u|_1) (1 + 1e-3) + 1e-6 m
// (v the velocity when the contact is visited, u its surface speed bound, the margin
// covering rounding) gives exactly zero impulse in that lane. The solver evaluates a cheap
// lower bound `gap <= s` first and skips the contact when the bound clears that reach in
// every lane of the chunk; skipping and solving a zero impulse leave the same bits
// (canonical_zeros), so no lane depends on its neighbours. The restitution pass visits
// only contacts that carried normal impulse, which a skipped contact never does.
// kMulti keeps the accumulated impulses across solver_iterations > 1.
//
// Restitution (restitute, after the last pass; Box2D v3's b2ApplyRestitution). A contact
// bounces where it carried normal impulse in this sub-step's solve and its approach speed
// is above the threshold, vn0 < -restitution_threshold, vn0 = (v0 - u) . n measured with
// the velocity v0 before this sub-step's gravity: the gravity a resting or landing ball
// gains in the sub-step is not reflected, so a bouncing ball's impact speed falls by e per
// bounce and it comes to rest.
//
// The contacts bounce one after the other, in the order they were solved, as a sequence
// of collisions: the approach velocity a starts at v0, and a bounce on contact i, with
// an = (a - u) . n < -threshold, raises the current normal velocity to -e an and reflects
// the approach, a += -(1 + e) an n, so the contacts after it see the ball leaving it:
//   dl = max(-e an - vn, 0),  v += dl n.
// Two contacts met in one sub-step (a post and the end wall in a corner) then never both
// reflect the same approach: after the wall's bounce the post's approach is the reflected
// velocity, usually separating. Against static surfaces each reflection scales a normal
// component by e <= 1, so the bounces never add energy. In the lanes that bounced, the
// loaded figures' solve targets are then imposed again and then every static surface's,
// loaded or not (the last word: no bounce carries the ball through the table), and a ball
// that bounced off a contact s > 0 away is moved back to turn at its surface.
template <class F, bool kMulti>
class ContactSolver {
 public:
  // v0: the ball's velocity before this sub-step's forces (apply_ball_forces)
  ContactSolver(const StepParams& p, const LaneParams<F>& k, BallLanes<F>& b, RodLanes<F>* rods,
                F v0x, F v0y, F v0z)
      : p_(p),
        k_(k),
        b_(b),
        rods_(rods),
        v0x_(v0x),
        v0y_(v0y),
        v0z_(v0z),
        ax_(v0x),
        ay_(v0y),
        az_(v0z) {
    for (bool& t : touched_) t = false;
    for (bool& t : kept_) t = false;
    for (bool& t : have_trig_) t = false;
    if constexpr (kMulti)
      for (auto& a : acc_) a = Impulse<F>{zero(), zero(), zero(), zero()};
  }

  // After the last pass: restitution on the contacts that carried load (see above).
  FOOS_INLINE void restitute() {
    if (!any_bounce_) return;
    // in the order of the solve: figures, then the static surfaces
    F bounced = zero();
    for (int i = kStaticContacts; i < kMaxContacts; ++i)
      if (kept_[i]) bounced = vmax(bounced, bounce(i));
    for (int i = 0; i < kStaticContacts; ++i)
      if (kept_[i]) bounced = vmax(bounced, bounce(i));
    // The last word. A bounce can drive the ball into another contact: a foot stamping on
    // the ball bounces it into the field, and the field's bounce sends it back up into the
    // foot. In the lanes that bounced, every figure's solve target is imposed again, then
    // every static surface's, as in the solve, so the ball never ends in the table.
    auto again = bounced > 0.0f;
    if (!any_lane(again)) return;
    // every figure that was solved, loaded or not: a bounce off the wall behind the ball
    // must not send it into a foot that is still coming (its end-pose bound)
    for (int i = kStaticContacts; i < kMaxContacts; ++i)
      if (kept_[i]) impose(i, again);
    // every static surface, loaded in the solve or not: a bounce may have sent the ball
    // at one the solve let go (same geometry and targets, normal impulse only)
    last_word_ = mask_to_float(again);
    in_last_word_ = true;
    statics();
    in_last_word_ = false;
    // The planes of the table's box and the figures, and the ramps where their plane is the
    // table's surface: its point nearest the ball, c - (s + r) n, lies above the field (the
    // plane runs on below it); not the posts and the crossbar. Only the contact the ball
    // met first turns it (the earliest time of impact): after that impact it moves with
    // its new velocity, and two turns in one sub-step would carry it through a surface
    // (the lid and a foot both turning it moved it 20 mm up through the lid).
    auto turns = [&](int i) {
      if (!kept_[i] || i == 8 || i == 9 || i == 10) return splat<F>(0.0f) != 0.0f;
      const Bounce<F>& c = bounce_[i];
      if (i == 1 || i == 2) return mand(b_.py - (c.s + p_.r) * c.ny >= 0.0f, c.t_hit >= 0.0f);
      return c.t_hit >= 0.0f;
    };
    F first = splat<F>(kFar);
    for (int i = 0; i < kMaxContacts; ++i)
      if (kept_[i]) first = select(turns(i), vmin(first, bounce_[i].t_hit), first);
    for (int i = 0; i < kMaxContacts; ++i)
      if (kept_[i]) turn_back(i, mand(turns(i), bounce_[i].t_hit == first));
  }

  template <class M>
  FOOS_INLINE void impose(int i, M lanes) {
    const Bounce<F>& c = bounce_[i];
    auto on = lanes;
    F vn = (b_.vx - c.ux) * c.nx + (b_.vy - c.uy) * c.ny + (b_.vz - c.uz) * c.nz;
    F dl = select(on, vmax(c.target - vn, zero()), zero());
    b_.vx = b_.vx + dl * c.nx;
    b_.vy = b_.vy + dl * c.ny;
    b_.vz = b_.vz + dl * c.nz;
  }

  FOOS_INLINE auto loaded(int i) const {
    if constexpr (kMulti)
      return acc_[i].lambda > 0.0f;
    else
      return bounce_[i].loaded > 0.0f;
  }

  // Position correction (m) from the bounces, added after integrate_ball.
  F dpx = splat<F>(0.0f), dpy = splat<F>(0.0f), dpz = splat<F>(0.0f);

  // The bounce of kept contact i (see above); returns 1 in the lanes that bounced.
  FOOS_INLINE F bounce(int i) {
    Bounce<F>& c = bounce_[i];
    auto may = mand(c.may > 0.0f, loaded(i));
    F an = (ax_ - c.ux) * c.nx + (ay_ - c.uy) * c.ny + (az_ - c.uz) * c.nz;
    auto hit = mand(may, an < -p_.restitution_threshold);
    F vn = (b_.vx - c.ux) * c.nx + (b_.vy - c.uy) * c.ny + (b_.vz - c.uz) * c.nz;
    F dl = select(hit, vmax(-c.e * an - vn, zero()), zero());
    b_.vx = b_.vx + dl * c.nx;
    b_.vy = b_.vy + dl * c.ny;
    b_.vz = b_.vz + dl * c.nz;
    // the approach reflects too: the next contact sees the ball leaving this one
    F da = select(hit, -(1.0f + c.e) * an, zero());
    ax_ = ax_ + da * c.nx;
    ay_ = ay_ + da * c.ny;
    az_ = az_ + da * c.nz;
    // the time of impact of a contact s > 0 away, -1 where it did not bounce (turn_back)
    c.t_hit = select(mand(hit, c.s > 0.0f), vmin(c.s / vmax(-an, splat<F>(1e-6f)), splat<F>(p_.h)),
                     splat<F>(-1.0f));
    return mask_to_float(hit);
  }

  // A contact s > 0 away is met at t = s / -an into the sub-step; the ball leaves it at its
  // final relative normal velocity vn' for the rest, so it ends vn' (h - t) from it, not
  // s + vn' h: move it back by s + vn' t, and it turns at the surface instead of s before it.
  // A figure is already at its pose at the end of the sub-step (motor_substep runs first),
  // where the ball ends s + (vn' + u . n) h - back from it: back is capped so that stays
  // >= 0 (and a ball the last word stopped against the surface is not moved into it).
  template <class M>
  FOOS_INLINE void turn_back(int i, M lanes) {
    const Bounce<F>& c = bounce_[i];
    F vn = (b_.vx - c.ux) * c.nx + (b_.vy - c.uy) * c.ny + (b_.vz - c.uz) * c.nz;
    F un = c.ux * c.nx + c.uy * c.ny + c.uz * c.nz;
    F back = vmin(c.s + vn * c.t_hit, c.s + (vn + un) * p_.h);
    back = select(mand(lanes, c.t_hit >= 0.0f), vmax(back, zero()), zero());
    dpx = dpx - back * c.nx;
    dpy = dpy - back * c.ny;
    dpz = dpz - back * c.nz;
  }

  // One sequential-impulse pass over every contact.
  FOOS_INLINE void pass() {
    figures();
    statics();
  }

  // After the last pass: the rods' contact flags and the field's load.
  void finish() {
    if constexpr (kMulti)
      for (int i = 0; i < kMaxContacts; ++i)
        if (touched_[i]) record(i, acc_[i]);
  }

  // Normal impulse the field carried (rolling resistance applies while it is positive).
  F field_lambda = splat<F>(0.0f);

 private:
  static F zero() { return splat<F>(0.0f); }
  static int figure_slot(int rod, int f) { return kStaticContacts + rod * kMaxFiguresPerRod + f; }

  // How far (m) a contact whose surface moves at |u|_1 <= u can act in the rest of the solve.
  FOOS_INLINE F reach(F u) const { return (speed_l1(b_) + u) * (p_.h * 1.001f) + 1e-6f; }
  FOOS_INLINE bool may_act(int i, F gap, F u) const {
    return !p_.cull_contacts || touched_[i] || any_lane(gap < reach(u));
  }

  FOOS_INLINE void solve(int i, const Contact<F>& c) {
    auto fast = c.vn0 < -p_.restitution_threshold;
    if constexpr (kMulti) {
      solve_contact(p_, b_, c, acc_[i]);
      // a figure's geometry follows the velocity (figure_contact): the last pass's counts;
      // the load is read from the accumulator in restitute
      keep(i, c, splat<F>(1.0f), mask_to_float(fast));
    } else {
      Impulse<F> a{zero(), zero(), zero(), zero()};
      solve_contact(p_, b_, c, a);
      record(i, a);
      auto loaded = a.lambda > 0.0f;
      // restitute needs a static surface only where it may bounce (its last word runs over
      // all of them anyway), a figure wherever it was solved: a bounce off a wall or the
      // field may send the ball back at a foot that carried no load in the solve
      auto may = mand(fast, loaded);
      if (i >= kStaticContacts || any_lane(may))
        keep(i, c, mask_to_float(loaded), mask_to_float(may));
    }
    touched_[i] = true;
  }

  FOOS_INLINE void keep(int i, const Contact<F>& c, F loaded, F may) {
    Bounce<F>& k = bounce_[i];
    k.nx = c.nx, k.ny = c.ny, k.nz = c.nz, k.ux = c.ux, k.uy = c.uy, k.uz = c.uz, k.s = c.s;
    k.target = c.target;
    k.loaded = loaded;
    k.may = may;
    k.e = c.e;
    kept_[i] = true;
    any_bounce_ = any_bounce_ || any_lane(may > 0.0f);
  }

  FOOS_INLINE void record(int i, const Impulse<F>& a) {
    if (i == 0) {
      field_lambda = a.lambda;
    } else if (i >= kStaticContacts) {
      F& flag = rods_[(i - kStaticContacts) / kMaxFiguresPerRod].contact;
      flag = vmax(flag, mask_to_float(a.lambda > 0.0f));
    }
  }

  // A static surface through the ball's contact point with normal n and separation s.
  FOOS_INLINE void static_surface(int i, F nx, F ny, F nz, F s, const F& mu, const F& mu_static,
                                  bool two_mu) {
    if (in_last_word_) {
      F vn = b_.vx * nx + b_.vy * ny + b_.vz * nz;
      F dl = select(last_word_ > 0.0f, vmax(contact_target(p_, s) - vn, zero()), zero());
      b_.vx = b_.vx + dl * nx;
      b_.vy = b_.vy + dl * ny;
      b_.vz = b_.vz + dl * nz;
      return;
    }
    Contact<F> c;
    c.nx = nx, c.ny = ny, c.nz = nz, c.s = s;
    c.ux = c.uy = c.uz = zero();
    c.target = contact_target(p_, s);
    c.vn0 = v0x_ * nx + v0y_ * ny + v0z_ * nz;
    c.e = k_.wall_e;
    c.mu = mu, c.mu_static = mu_static, c.two_mu = two_mu;
    solve(i, c);
  }
  // A plane: the separation is exact and cheap, so it is its own bound.
  FOOS_INLINE void plane(int i, float nx, float ny, float nz, F s, const F& mu, const F& mu_static,
                         bool two_mu = false) {
    if (may_act(i, s, zero()))
      static_surface(i, splat<F>(nx), splat<F>(ny), splat<F>(nz), s, mu, mu_static, two_mu);
  }

  // Capsule of one figure: segment from the rod axis point A = (x_rod, rod_height, z) along
  // the foot direction d = (sin a, -cos a, 0) for `reach`, radius figure_radius. The closest
  // point q = A + t d with t = clamp((c - A) . d, 0, reach); normal n = (c - q) / |c - q|.
  // The surface velocity at the ball's contact point c - r n is the rod's lateral velocity
  // plus omega z x l = omega (-l_y, l_x, 0), lever l = (c - A) - r n. With a = c - A,
  // |l_x| + |l_y| <= |a_x| + |a_y| + sqrt(2) r, so
  // |u|_1 <= |v_lateral| + |omega| (|a_x| + |a_y| + sqrt(2) r), the bound the skipping uses.
  //
  // Figures of one rod sit apart along z, so in most sub-steps at most one of them, the
  // one nearest the ball laterally, can reach it in each lane. When every lane's second
  // nearest figure is out of reach, also at the speed the nearest one's impulse can leave,
  // only the nearest is solved (the others give exactly zero impulse wherever they are
  // visited, so their order does not matter); otherwise all of them are, in order.
  void figures() {
    const float gap_x_off = p_.reach + p_.figure_radius + p_.r;
    const float gap_z_off = p_.figure_radius + p_.r;
    for (int r = 0; r < kRods; ++r) {
      const int nfig = p_.figures[r];
      if (nfig == 0) continue;
      const RodLanes<F>& rod = rods_[r];
      F ax = b_.px - p_.rod_x[r], ay = b_.py - p_.rod_height;
      F u = vabs(rod.latv) + vabs(rod.angv) * ((vabs(ax) + vabs(ay) + p_.lever_pad) * 1.0001f);
      // |c - q| >= |(ax, ay)| - reach >= |ax| - reach for every figure of the rod
      F gap_x = vabs(ax) - gap_x_off;
      bool rod_touched = false;
      for (int f = 0; f < nfig; ++f) rod_touched |= touched_[figure_slot(r, f)];
      if (p_.cull_contacts && !rod_touched && !any_lane(gap_x < reach(u))) continue;
      // the capsule lies in the plane z = its figure's z: |c - q| >= |dz|
      if (!kMulti && p_.cull_contacts && nfig > 1) {
        F dz_near = b_.pz - (rod.lat + p_.figure_z[r][0]);
        F adz_near = vabs(dz_near), adz_second = splat<F>(kFar);
        for (int f = 1; f < nfig; ++f) {
          F dz = b_.pz - (rod.lat + p_.figure_z[r][f]);
          F adz = vabs(dz);
          auto nearer = adz < adz_near;
          adz_second = select(nearer, adz_near, vmin(adz_second, adz));
          dz_near = select(nearer, dz, dz_near);
          adz_near = select(nearer, adz, adz_near);
        }
        F gap_second = vmax(gap_x, adz_second - gap_z_off);
        if (!any_lane(gap_second < reach(u))) {
          if (!any_lane(vmax(gap_x, adz_near - gap_z_off) < reach(u))) continue;
          // The figures after the nearest one meet the velocity its impulse leaves (an
          // overlap push-out can speed the ball up). That impulse changes v by
          // dl = max(target - vn, 0) along n and by at most mu dl across (the friction
          // cone), so |v'|_1 <= |v|_1 + sqrt(3) (1 + mu) dl. Only if the other figures stay
          // out of reach at that speed is the nearest one solved alone.
          const Contact<F> c = figure_contact(r, ax, ay, dz_near);
          F vn = (b_.vx - c.ux) * c.nx + (b_.vy - c.uy) * c.ny + (b_.vz - c.uz) * c.nz;
          F dv = vmax(c.target - vn, splat<F>(0.0f)) * (1.7321f * (1.0f + k_.figure_mu) * 1.001f);
          F speed = speed_l1(b_) + dv;
          if (!any_lane(gap_second < (speed + u) * (p_.h * 1.001f) + 1e-6f)) {
            solve(figure_slot(r, 0), c);
            continue;
          }
        }
      }
      for (int f = 0; f < nfig; ++f) {
        const int i = figure_slot(r, f);
        F dz = b_.pz - (rod.lat + p_.figure_z[r][f]);
        if (may_act(i, vmax(gap_x, vabs(dz) - gap_z_off), u))
          solve(i, figure_contact(r, ax, ay, dz));
      }
    }
  }

  // Closest point of the capsule axis to the ball centre at (ax, ay, dz) from the rod axis
  // point: q = A + t d, t = clamp(a . d, 0, reach); n = (c - q) / |c - q|, dist = |c - q|.
  FOOS_INLINE void capsule_normal(F sin_a, F cos_a, F ax, F ay, F dz, F& nx, F& ny, F& nz,
                                  F& dist) const {
    capsule_closest(p_.reach, sin_a, cos_a, ax, ay, dz, nx, ny, nz, dist);
  }

  // The capsule contact of a figure of rod r at lateral offset dz = c_z - z_figure from the
  // ball (ax, ay: the ball centre relative to the rod axis).
  FOOS_INLINE Contact<F> figure_contact(int r, F ax, F ay, F dz) {
    const RodLanes<F>& rod = rods_[r];
    if (!have_trig_[r]) {
      vsincos(rod.ang, sin_[r], cos_[r]);
      have_trig_[r] = true;
    }
    F sin_a = sin_[r], cos_a = cos_[r];  // a pinned rod's below
    const float radii = p_.r + p_.figure_radius;
    Contact<F> c;
    capsule_normal(sin_a, cos_a, ax, ay, dz, c.nx, c.ny, c.nz, c.s);
    c.s = c.s - radii;
    // A foot that moved into the ball in this sub-step (it turns up to angular_speed h =
    // 0.31 rad, 20 mm at the ball's lever, and is 22 mm thick) may have its closest point
    // above the ball or past its centre: that normal pushes the ball into the field or on
    // through the foot. Where the ball overlaps (s < 0), the normal is taken from the foot's
    // pose at the start of the sub-step (angle a - omega h, lateral - v_lateral h), the side
    // the foot came from, and the separation is the distance along it that takes the ball
    // out of the foot: with p = (c - q) . n0 and |c - q| the end pose's closest point,
    // depth = sqrt(R^2 - (|c - q|^2 - p^2)) - p (= R - |c - q| when n0 is the end pose's
    // normal, as for a rod at rest).
    auto deep = c.s < 0.0f;
    if (any_lane(deep)) {
      F sd, cd;
      vsincos(vclamp(rod.angv * p_.h, -3.14159265f, 3.14159265f), sd, cd);
      F sin0 = sin_a * cd - cos_a * sd, cos0 = cos_a * cd + sin_a * sd;  // a - omega h
      F dz0 = dz + rod.latv * p_.h;
      F nx0, ny0, nz0, dist0;
      capsule_normal(sin0, cos0, ax, ay, dz0, nx0, ny0, nz0, dist0);
      // A foot that turned into a ball lying on the field from outside it (the start
      // angle, at the end pose's lateral offset, clear of it but for the slop: a rod the
      // ball stopped in the sub-step before starts there), deep enough to push it onto
      // the field: where they met (meeting_angle). Inside the nip angle the ball stops the
      // rod there (pin_rod; docs/engine.md, "Figures: a foot the ball stops"), and the
      // contact is the one at that pose. Outside it the ball squirts out: the normal is
      // the one where they met, not the start pose's, which for a fast tip sweeping over
      // the ball's top points nearly straight down. (A foot that moved in sideways, was in
      // the ball at the start, or hits it in the air keeps the start pose's normal.)
      F nxm, nym, nzm, dist0m;
      capsule_normal(sin0, cos0, ax, ay, dz, nxm, nym, nzm, dist0m);
      // The static plane the ball lies against (within the overlap's depth) that the start
      // pose's normal opposes most: the field, or a wall (opposing_plane).
      const F touch = p_.slop - c.s;
      const Pinch<F> pl = opposing_plane(
          nxm, nym, nzm, [&](F s_k, F cm_k, F) { return mand(s_k <= touch, cm_k < 0.0f); });
      auto turning_in =
          mand(mand(deep, pl.first.cm < 0.0f), mand(c.s + radii<dist0m, vabs(rod.angv)> 0.0f));
      auto meet = mand(turning_in, dist0m - radii >= -p_.slop);
      // A foot that moves deeper into a ball it presses against a plane inside the nip
      // angle (or into a corner, nipped), and was not stopped where it turned into it
      // (meet): it was already in the ball at its start pose (it sank in while the ball was
      // in the air), or slid in sideways. The rod stops where it started the sub-step,
      // angle and lateral offset.
      const Pinch<F> pl0 = opposing_plane(
          nx0, ny0, nz0, [&](F s_k, F cm_k, F) { return mand(s_k <= touch, cm_k < 0.0f); });
      auto stuck = mand(mand(deep, mnot(meet)), nipped(pl0, nx0, ny0, nz0));
      stuck =
          mand(stuck, mand(c.s + radii < dist0, mor(vabs(rod.angv) > 0.0f, vabs(rod.latv) > 0.0f)));
      if (any_lane(mor(meet, stuck))) {
        F sin_m = sin0, cos_m = cos0, s_m = dist0m - radii;
        const F a0 = rod.ang - rod.angv * p_.h;
        F am =
            meeting_angle(p_, a0, s_m, rod.ang, c.s, ax, ay, dz, nxm, nym, nzm, sin_m, cos_m, s_m);
        // the planes the normal where they met opposes
        const Pinch<F> plm = opposing_plane(
            nxm, nym, nzm, [&](F s_k, F cm_k, F) { return mand(s_k <= touch, cm_k < 0.0f); });
        auto pin = mand(meet, nipped(plm, nxm, nym, nzm));
        if (any_lane(stuck)) {
          am = select(stuck, a0, am);
          nxm = select(stuck, nx0, nxm), nym = select(stuck, ny0, nym),
          nzm = select(stuck, nz0, nzm);
          sin_m = select(stuck, sin0, sin_m), cos_m = select(stuck, cos0, cos_m);
          s_m = select(stuck, dist0 - radii, s_m);
          dz = select(stuck, dz0, dz);
          pin_lateral(r, stuck);
          pin = mor(pin, stuck);
        }
        if (any_lane(pin)) {
          pin_rod(r, pin, am, sin_m, cos_m);
          sin_a = sin_[r], cos_a = cos_[r];
          c.nx = select(pin, nxm, c.nx);
          c.ny = select(pin, nym, c.ny);
          c.nz = select(pin, nzm, c.nz);
          c.s = select(pin, s_m, c.s);
          deep = mand(deep, mnot(pin));
        }
        auto met = mand(meet, mnot(pin));
        nx0 = select(met, nxm, nx0);
        ny0 = select(met, nym, ny0);
        nz0 = select(met, nzm, nz0);
        dist0 = select(met, splat<F>(1.0f), dist0);
      }
      F dist = c.s + radii;
      F pn = dist * (c.nx * nx0 + c.ny * ny0 + c.nz * nz0);
      F depth = vsqrt(vmax(radii * radii - (dist * dist - pn * pn), zero())) - pn;
      auto use0 = mand(deep, dist0 > 1e-6f);
      c.nx = select(use0, nx0, c.nx);
      c.ny = select(use0, ny0, c.ny);
      c.nz = select(use0, nz0, c.nz);
      c.s = select(use0, -depth, c.s);
    }
    F lx = ax - p_.r * c.nx, ly = ay - p_.r * c.ny;
    c.ux = -rod.angv * ly;
    c.uy = rod.angv * lx;
    c.uz = rod.latv;
    // Where the ball will meet the figure (time of impact). The figure is already at its pose
    // at the end of the sub-step and moves no further in it, so the ball meets it along its
    // own path c + w tau, w = v (a foot that has not reached the ball does not push it). The
    // separation along that path is convex in tau (the
    // distance to a convex set), so Newton steps from tau = 0 stay before the first root:
    // tau <- tau + s(tau) / -(w . n(tau)). Two steps place the contact where the ball meets
    // the capsule, or show that it passes by (the slope turns positive, or tau reaches h).
    // The contact is then the tangent plane there: normal n(tau), separation of the ball
    // from that plane s(tau) - tau (w . n(tau)) (<= the true separation; the capsule lies
    // behind the plane, so no tunnelling). The plane bounds vn as a speculative contact
    // would, and a ball that passes the figure gets no impulse. Only lanes whose tangent at
    // tau = 0 meets the surface within the sub-step (s > 0, s + h w . n < 0) are moved.
    // Skipping stays exact: the plane acts only if s(tau) + (h - tau) w . n(tau) < 0, and
    // s(tau) >= s - tau |w|, so only if s < h |w| <= h |v|_1, inside the same reach. (The
    // plane's target is the end-pose bound below, -s / h - u . n, which acts exactly where
    // s + h v . n < 0.)
    F wx = b_.vx, wy = b_.vy, wz = b_.vz;
    F wn = wx * c.nx + wy * c.ny + wz * c.nz;
    auto probe = mand(c.s > 0.0f, c.s + wn * p_.h < 0.0f);
    if (any_lane(probe)) {
      F tau = zero(), sep = c.s, nx = c.nx, ny = c.ny, nz = c.nz;
      for (int it = 0; it < 2; ++it) {
        auto closing = wn < 0.0f;
        F step = select(closing, sep / vmax(-wn, splat<F>(1e-9f)), zero());
        tau = vmin(tau + step, splat<F>(p_.h));
        capsule_normal(sin_a, cos_a, ax + wx * tau, ay + wy * tau, dz + wz * tau, nx, ny, nz, sep);
        sep = sep - radii;
        wn = wx * nx + wy * ny + wz * nz;
      }
      c.nx = select(probe, nx, c.nx);
      c.ny = select(probe, ny, c.ny);
      c.nz = select(probe, nz, c.nz);
      c.s = select(probe, sep - tau * wn, c.s);
    }
    // The figure is already at its pose at the end of the sub-step (motor_substep runs
    // first), so the ball must also end outside that pose: s + (v . n) h >= 0, i.e.
    // (v - u) . n >= -s / h - u . n. For s > 0 it is the only bound: the relative one,
    // (v - u) . n >= -s / h, would push a ball that a foot approaching at u . n > s / h has
    // not reached, at the foot's speed (a bounce at a distance). In an overlap it is taken
    // with the push-out target and pushes the ball all the way out of the foot's end pose,
    // which the baumgarte fraction alone would not do against a foot that moves in 20 mm
    // per sub-step. Skipping keeps its reach: for s > 0 it acts only if
    // s < -h v . n <= h |v|_1.
    F un = c.ux * c.nx + c.uy * c.ny + c.uz * c.nz;
    F end_pose = -c.s * p_.inv_h - un;
    c.target = select(c.s > 0.0f, end_pose, vmax(contact_target(p_, c.s), end_pose));
    // a foot that squeezes the ball against a static plane (squeeze)
    auto held = squeeze(c);
    // a squeezed ball does not bounce off J / |J|, which is no surface's normal
    c.vn0 =
        select(held, zero(), (v0x_ - c.ux) * c.nx + (v0y_ - c.uy) * c.ny + (v0z_ - c.uz) * c.nz);
    c.e = k_.figure_e;
    c.mu = c.mu_static = k_.figure_mu;
    return c;
  }

  // A foot that squeezes the ball against a static plane (the field or a wall, normal m,
  // n . m < 0), outside the plane's nip angle (pin_rod stops the rod inside it), so that
  // the foot's impulse alone would drive the ball through the plane: both contacts act
  // at once (docs/engine.md, "Figures: a foot that squeezes the ball"). With the foot's
  // demand a = T - (v - u) . n, the plane's b = T_m - v . m (T_m its speculative target)
  // and c = n . m, the impulses (per unit mass) that meet both targets exactly,
  //   l_n + c l_m = a,  c l_n + l_m = b,
  //   l_n = (a - c b) / (1 - c^2),  l_m = (b - c a) / (1 - c^2),
  // are both positive there (the plane binds: b > c a). Their sum J = l_n n + l_m m is
  // solved as one contact along J / |J| with the target that gives exactly J, so the ball
  // leaves along the plane, out of the foot's way, whether it lay on the plane or flew
  // at it (the plane's own solve after it then has nothing left to do). Outside the nip
  // angle 1 - c^2 >= sin^2(2 atan(mu)) bounds the squirt (docs/engine.md). Contact c
  // becomes that solve in the lanes returned.
  FOOS_INLINE auto squeeze(Contact<F>& c) const {
    F vn = (b_.vx - c.ux) * c.nx + (b_.vy - c.uy) * c.ny + (b_.vz - c.uz) * c.nz;
    const F push = vmax(c.target - vn, zero());
    // Most of the time the foot's push alone violates no plane in any lane: a cheap test
    // of the axis-aligned planes (and the crossbar's neighbourhood) skips the rest, which
    // stays out of line so that its registers do not weigh on every figure contact.
    Mask<F> held = splat<F>(0.0f) != 0.0f;
    if (any_lane(push > 0.0f) && any_lane(squeezes(c.nx, c.ny, c.nz, push))) squeeze_solve(c, held);
    return held;
  }

  __attribute__((noinline)) void squeeze_solve(Contact<F>& c, Mask<F>& out) const {
    F vn = (b_.vx - c.ux) * c.nx + (b_.vy - c.uy) * c.ny + (b_.vz - c.uz) * c.nz;
    const F demand = c.target - vn;
    const F push = vmax(demand, zero());
    // the planes the ball could reach in this sub-step; the first must bind
    const F reach = (speed_l1(b_) + push) * p_.h + p_.slop;
    const Pinch<F> pl = opposing_plane(c.nx, c.ny, c.nz, [&](F s_k, F cm_k, F) {
      return mand(mand(cm_k < 0.0f, s_k < reach), demand > 0.0f);
    });
    const Plane<F>& p1 = pl.first;
    const F v1 = b_.vx * p1.mx + b_.vy * p1.my + b_.vz * p1.mz;
    auto held = mand(mand(p1.cm < 0.0f, v1 + push * p1.cm < contact_target(p_, p1.s)),
                     mnot(nipped(pl, c.nx, c.ny, c.nz)));
    if (any_lane(held)) {
      const F cm = select(held, p1.cm, zero());
      const F bm = contact_target(p_, p1.s) - v1;
      const F inv_den = 1.0f / (1.0f - cm * cm);
      F ln = (demand - cm * bm) * inv_den, lm = (bm - cm * demand) * inv_den;
      F jx = ln * c.nx + lm * p1.mx, jy = ln * c.ny + lm * p1.my, jz = ln * c.nz + lm * p1.mz;
      // In a corner the second plane may bind too: then all three targets are met exactly,
      // l_n n + l_1 m1 + l_2 m2 with the Gram system [1 c1 c2; c1 1 c12; c2 c12 1] l =
      // (a, b1, b2) (Cramer's rule; the ball leaves along the corner's edge, which
      // nipped() found to be open).
      const Plane<F>& p2 = pl.second;
      const F v2 = b_.vx * p2.mx + b_.vy * p2.my + b_.vz * p2.mz;
      const F b2 = contact_target(p_, p2.s) - v2;
      auto three = mand(mand(held, p2.cm < 0.0f), jx * p2.mx + jy * p2.my + jz * p2.mz < b2);
      if (any_lane(three)) {
        const F c1 = cm, c2 = select(three, p2.cm, zero());
        const F c12 = select(three, p1.mx * p2.mx + p1.my * p2.my + p1.mz * p2.mz, zero());
        const F det = 1.0f + 2.0f * c1 * c2 * c12 - c1 * c1 - c2 * c2 - c12 * c12;
        three = mand(three, det > 1e-3f);
        const F id = 1.0f / vmax(det, splat<F>(1e-3f));
        const F a = demand;
        const F l0 = ((1.0f - c12 * c12) * a + (c2 * c12 - c1) * bm + (c1 * c12 - c2) * b2) * id;
        const F l1 = ((c2 * c12 - c1) * a + (1.0f - c2 * c2) * bm + (c1 * c2 - c12) * b2) * id;
        const F l2 = ((c1 * c12 - c2) * a + (c1 * c2 - c12) * bm + (1.0f - c1 * c1) * b2) * id;
        jx = select(three, l0 * c.nx + l1 * p1.mx + l2 * p2.mx, jx);
        jy = select(three, l0 * c.ny + l1 * p1.my + l2 * p2.my, jy);
        jz = select(three, l0 * c.nz + l1 * p1.mz + l2 * p2.mz, jz);
      }
      const F jn = vsqrt(jx * jx + jy * jy + jz * jz);
      const F inv = 1.0f / vmax(jn, splat<F>(1e-12f));
      const F dx = jx * inv, dy = jy * inv, dz_ = jz * inv;
      // the foot's tangent plane lies s / (n . d) away along d, n . d = demand / |J| > 0
      const F nd = vmax(c.nx * dx + c.ny * dy + c.nz * dz_, splat<F>(0.1f));
      const F vd = (b_.vx - c.ux) * dx + (b_.vy - c.uy) * dy + (b_.vz - c.uz) * dz_;
      c.target = select(held, vd + jn, c.target);
      c.s = select(held, c.s / nd, c.s);
      c.nx = select(held, dx, c.nx);
      c.ny = select(held, dy, c.ny);
      c.nz = select(held, dz_, c.nz);
    }
    out = held;
  }

  // Among the static planes a foot can squeeze the ball against, the two, per lane, whose
  // normals m the foot's normal n opposes most (least n . m) among those `in_range(s, n . m,
  // v . m)` accepts; cm = 2 (no plane) where there are fewer. The planes: the field y = 0
  // (where no corner ramp covers it), the goal end wall x = 0 beside the mouth, the side
  // walls z = +-w/2, the lid at wall height and the crossbar's tangent plane at the ball,
  // with their nip angles' cosines. The far wall, the ramps and the posts (behind the end
  // wall's plane from every foot) lie out of every figure's reach.
  template <class InRange>
  FOOS_INLINE Pinch<F> opposing_plane(F nx, F ny, F nz, InRange in_range) const {
    const F far = splat<F>(kFar);
    const Plane<F> none{zero(), zero(), zero(), far, splat<F>(2.0f), k_.nip_cos};
    Pinch<F> best{none, none};
    auto consider = [&](F mx, F my, F mz, F s_k, F cm_k, F vm_k, const F& nip_cos) {
      const auto in = in_range(s_k, cm_k, vm_k);
      if (!any_lane(in)) return;  // most planes are out of range in every lane
      const auto first = mand(in, cm_k < best.first.cm);
      const auto second = mand(mand(in, mnot(first)), cm_k < best.second.cm);
      const Plane<F> k{mx, my, mz, s_k, cm_k, nip_cos};
      best.second = pick(first, best.first, pick(second, k, best.second));
      best.first = pick(first, k, best.first);
    };
    const BallLanes<F>& b = b_;
    const F o = zero(), one = splat<F>(1.0f);
    consider(o, one, o, field_separation(), ny, b.vy, k_.nip_cos);
    auto in_mouth_z = vabs(b.pz) < p_.goal_half_width;
    auto in_mouth = mand(in_mouth_z, b.py < p_.goal_height);
    consider(one, o, o, select(in_mouth, far, b.px - p_.r), nx, b.vx, k_.nip_cos_wall);
    consider(o, o, -one, (p_.half_width - b.pz) - p_.r, -nz, -b.vz, k_.nip_cos_wall);
    consider(o, o, one, (b.pz + p_.half_width) - p_.r, nz, b.vz, k_.nip_cos_wall);
    // the lid at wall height that closes the table's volume (a foot turning up reaches
    // above it)
    consider(o, -one, o, (p_.ceiling - b.py) - p_.r, -ny, -b.vy, k_.nip_cos_wall);
    // the crossbar (the edge x = 0, y = goal_height across the mouth): its tangent plane
    // at the ball, normal from the edge towards the ball centre
    if (any_lane(mand(in_mouth_z, b.px < p_.reach + p_.figure_radius + 2.0f * p_.r))) {
      F ex = b.px, ey = b.py - p_.goal_height;
      F dist = vsqrt(ex * ex + ey * ey);
      F inv = 1.0f / vmax(dist, splat<F>(1e-9f));
      F mx = ex * inv, my = ey * inv;
      consider(mx, my, o, select(in_mouth_z, dist - p_.r, far), nx * mx + ny * my,
               b.vx * mx + b.vy * my, k_.nip_cos_wall);
    }
    return best;
  }

  // Whether the foot's push `push` along n alone would drive the ball through a static
  // plane in some lane (a superset of the lanes opposing_plane's squeeze test accepts):
  // v + push n against the field, the end wall, the side walls and the lid, and any lane
  // near the crossbar.
  FOOS_INLINE auto squeezes(F nx, F ny, F nz, F push) const {
    const BallLanes<F>& b = b_;
    const F wx = b.vx + push * nx, wy = b.vy + push * ny, wz = b.vz + push * nz;
    auto in_mouth_z = vabs(b.pz) < p_.goal_half_width;
    auto in_mouth = mand(in_mouth_z, b.py < p_.goal_height);
    auto any = mand(ny < 0.0f, wy < contact_target(p_, field_separation()));
    any = mor(any, mand(mand(nx < 0.0f, mnot(in_mouth)), wx < contact_target(p_, b.px - p_.r)));
    any = mor(any, mand(nz > 0.0f, -wz < contact_target(p_, (p_.half_width - b.pz) - p_.r)));
    any = mor(any, mand(nz < 0.0f, wz < contact_target(p_, (b.pz + p_.half_width) - p_.r)));
    any = mor(any, mand(ny > 0.0f, -wy < contact_target(p_, (p_.ceiling - b.py) - p_.r)));
    any = mor(any, mand(in_mouth_z, b.px < p_.reach + p_.figure_radius + 2.0f * p_.r));
    return mand(push > 0.0f, any);  // the foot pushes in the first place
  }

  template <class M>
  static Plane<F> pick(M m, const Plane<F>& a, const Plane<F>& b) {
    return {select(m, a.mx, b.mx), select(m, a.my, b.my), select(m, a.mz, b.mz),
            select(m, a.s, b.s),   select(m, a.cm, b.cm), select(m, a.nip_cos, b.nip_cos)};
  }

  // Whether a foot pushing along -n is stopped by the static surfaces it squeezes the ball
  // against (the nip, pin_rod): one plane whose normal m lies within its nip angle of -n
  // (-n . m >= cos(2 atan(mu))), or the corner of two planes (the field and a wall, two
  // walls) that -n points into: the ball could leave only along the corner's edge
  // e = m1 x m2 / |m1 x m2|, and friction holds it when the push's part along e is within
  // the friction angle of the rest, |n . e| <= mu |n - (n . e) e| (mu the smallest friction
  // of the two surfaces and the figure).
  FOOS_INLINE auto nipped(const Pinch<F>& p, F nx, F ny, F nz) const {
    const Plane<F>& a = p.first;
    const Plane<F>& b = p.second;
    const F ca = nx * a.mx + ny * a.my + nz * a.mz, cb = nx * b.mx + ny * b.my + nz * b.mz;
    F ex = a.my * b.mz - a.mz * b.my, ey = a.mz * b.mx - a.mx * b.mz,
      ez = a.mx * b.my - a.my * b.mx;
    const F el = vsqrt(ex * ex + ey * ey + ez * ez);
    const F ne = (nx * ex + ny * ey + nz * ez) / vmax(el, splat<F>(1e-6f));
    const F rest = vsqrt(vmax(1.0f - ne * ne, zero()));
    auto corner = mand(mand(ca < 0.0f, cb < 0.0f), mand(el > 0.1f, vabs(ne) <= k_.pinch_mu * rest));
    return mor(mand(ca < 0.0f, -ca >= a.nip_cos), corner);
  }

  // Rod r back at its lateral offset of the start of the sub-step, at rest sideways, in the
  // lanes of `pin` (a ball it slid into against a plane stops it).
  template <class M>
  FOOS_INLINE void pin_lateral(int r, M pin) {
    RodLanes<F>& rod = rods_[r];
    rod.lat = select(pin, rod.lat - rod.latv * p_.h, rod.lat);
    rod.latv = select(pin, zero(), rod.latv);
  }

  // The ball stops a rod that pins it against the field (docs/engine.md, "Figures: a foot
  // the ball stops"). Rods are kinematic, but a foot coming down on top of a ball that
  // lies on the field squeezes it between two surfaces. With the figure's push along n
  // (from the foot towards the ball centre) and the field's along +y, the ball is held
  // (nipped) when the two forces can balance inside both friction cones: a body under two
  // contact forces is in equilibrium only if both act along the chord between the contact
  // points, which on a sphere makes the same angle, half the angle phi between +y and -n,
  // with both normals. So the ball is nipped when phi / 2 <= atan(mu) for the smaller
  // (static) coefficient of the field and the figure, phi <= 2 atan(mu) (22.6 degrees for
  // 0.2): it cannot squirt out, and the rod cannot turn further; a real foot stops on the
  // ball (how players pin it). figure_contact finds where the foot met the ball in this
  // sub-step (meeting_angle) and, if the normal there is inside the nip angle, pins rod r
  // in those lanes: at that angle (sin and cos given), at rest, its figure touching the
  // ball; later contacts of this rod see that pose. The same holds against a wall, and in
  // a corner (nipped). The lateral motion is pinned apart (pin_lateral).
  template <class M>
  FOOS_INLINE void pin_rod(int r, M pin, F a, F sin_a, F cos_a) {
    RodLanes<F>& rod = rods_[r];
    rod.ang = select(pin, wrap_angle(a), rod.ang);
    rod.angv = select(pin, zero(), rod.angv);
    rod.contact = select(pin, splat<F>(1.0f), rod.contact);
    sin_[r] = select(pin, sin_a, sin_[r]);
    cos_[r] = select(pin, cos_a, cos_[r]);
  }

  // The ball's separation from the field y = 0 where the field is the table's surface: its
  // contact point, straight below the centre, lies beyond the corner ramps' foot lines
  // (d >= ramp_length along a corner's diagonal); closer to a corner the ramp covers it (a
  // ball falling there meets the ramp, and must not bounce off the field plane underneath,
  // as it did when the field was solved first). kFar where a ramp covers it.
  FOOS_INLINE F field_separation() const {
    F s = b_.py - p_.r;
    if (p_.ramp_height <= 0.0f) return s;
    const float k = 0.70710678f;
    F d = vmin(b_.px + (p_.half_width - b_.pz), b_.px + (p_.half_width + b_.pz)) * k;
    return select(d < p_.ramp_length, splat<F>(kFar), s);
  }

  // Index layout: 0 field, 1-2 corner ramps, 3-4 side walls, 5 goal end wall, 6 far end
  // wall, 7 ceiling, 8-9 posts, 10 crossbar, 11-13 inside of the goal.
  void statics() {
    const BallLanes<F>& b = b_;
    const F far = splat<F>(kFar);
    const F& wmu = k_.wall_mu;
    // corner ramps at (0, +-w/2): plane y = H - slope d, d = (x + w/2 -+ z) / sqrt 2 the
    // distance from the corner along the diagonal into the field. Its normal is
    // (slope ux, 1, slope uz) / sqrt(1 + slope^2) with u the diagonal direction.
    const bool ramps = p_.ramp_height > 0.0f;
    const float k = 0.70710678f;
    F d_pos = (b.px + (p_.half_width - b.pz)) * k;  // corner z = +w/2, u = (k, 0, -k)
    F d_neg = (b.px + (p_.half_width + b.pz)) * k;  // corner z = -w/2, u = (k, 0, +k)
    plane(0, 0, 1, 0, field_separation(), k_.field_mu, k_.field_mu_static, true);
    F s_pos = (b.py - p_.ramp_height + p_.ramp_slope * d_pos) * p_.ramp_inv_norm - p_.r;
    F s_neg = (b.py - p_.ramp_height + p_.ramp_slope * d_neg) * p_.ramp_inv_norm - p_.r;
    // Most sub-steps the ball is clear of everything but the field in every lane: one
    // lower bound for the separations of all the other surfaces, min(side walls
    // w/2 - |z| - r, far wall, ceiling, ramps, and x - r, which bounds the end wall, posts,
    // crossbar and the inside of the goal), skips them all at once.
    bool touched = false;  // accumulated impulses from an earlier pass must be revisited
    if constexpr (kMulti)
      for (int i = 1; i < kStaticContacts; ++i) touched |= touched_[i];
    if (p_.cull_contacts && !touched) {
      F gap = vmin(vmin(p_.half_width - vabs(b.pz), b.px), p_.field_length - b.px);
      gap = vmin(gap, p_.ceiling - b.py) - p_.r;
      if (ramps) gap = vmin(gap, vmin(s_pos, s_neg));
      if (!any_lane(gap < reach(zero()))) return;
    }
    if (ramps) {
      float nxz = p_.ramp_slope * k * p_.ramp_inv_norm, ny = p_.ramp_inv_norm;
      plane(1, nxz, ny, -nxz, s_pos, k_.field_mu, k_.field_mu_static, true);
      plane(2, nxz, ny, nxz, s_neg, k_.field_mu, k_.field_mu_static, true);
    }
    // side walls z = +-w/2
    plane(3, 0, 0, -1, (p_.half_width - b.pz) - p_.r, wmu, wmu);
    plane(4, 0, 0, 1, (b.pz + p_.half_width) - p_.r, wmu, wmu);
    // goal end wall x = 0, open where the ball centre is inside the mouth
    auto in_mouth_z = vabs(b.pz) < p_.goal_half_width;
    auto in_mouth = mand(in_mouth_z, b.py < p_.goal_height);
    plane(5, 1, 0, 0, select(in_mouth, far, b.px - p_.r), wmu, wmu);
    // far end wall and ceiling close the table volume
    plane(6, -1, 0, 0, (p_.field_length - b.px) - p_.r, wmu, wmu);
    plane(7, 0, -1, 0, (p_.ceiling - b.py) - p_.r, wmu, wmu);
    // goal posts: vertical edges (x = 0, z = +-g); distance in the x-z plane >= max(|dx|, |dz|)
    for (int side = 0; side < 2; ++side) {
      float zpost = side == 0 ? p_.goal_half_width : -p_.goal_half_width;
      F dx = b.px, dz = b.pz - zpost;
      if (!may_act(8 + side, vmax(vabs(dx), vabs(dz)) - p_.r, zero())) continue;
      F dist = vsqrt(dx * dx + dz * dz);
      F inv = 1.0f / vmax(dist, splat<F>(1e-9f));
      static_surface(8 + side, dx * inv, zero(), dz * inv, dist - p_.r, wmu, wmu, false);
    }
    // crossbar: horizontal edge (x = 0, y = goal_height) across the mouth
    {
      F dx = b.px, dy = b.py - p_.goal_height;
      if (may_act(10, select(in_mouth_z, vmax(vabs(dx), vabs(dy)) - p_.r, far), zero())) {
        F dist = vsqrt(dx * dx + dy * dy);
        F inv = 1.0f / vmax(dist, splat<F>(1e-9f));
        static_surface(10, dx * inv, dy * inv, zero(), select(in_mouth_z, dist - p_.r, far), wmu,
                       wmu, false);
      }
    }
    // inside the goal (ball centre behind the goal line): its sides z = +-g and roof y = h
    // keep a ball that entered through the mouth from leaving it sideways or upwards
    auto inside_goal = b.px < 0.0f;
    plane(11, 0, 0, -1, select(inside_goal, (p_.goal_half_width - b.pz) - p_.r, far), wmu, wmu);
    plane(12, 0, 0, 1, select(inside_goal, (b.pz + p_.goal_half_width) - p_.r, far), wmu, wmu);
    plane(13, 0, -1, 0, select(inside_goal, (p_.goal_height - b.py) - p_.r, far), wmu, wmu);
  }

  const StepParams& p_;
  const LaneParams<F>& k_;
  BallLanes<F>& b_;
  RodLanes<F>* rods_;
  const F v0x_, v0y_, v0z_;  // ball velocity before this sub-step's forces (restitution)
  bool touched_[kMaxContacts];
  F ax_, ay_, az_;  // the approach velocity, as the bounces so far left it (restitute)
  // the contacts that may bounce (kept_), by slot
  Bounce<F> bounce_[kMaxContacts];
  bool kept_[kMaxContacts];
  bool any_bounce_ = false;
  bool in_last_word_ = false;  // restitute's pass over the static surfaces
  F last_word_;                // 1 in the lanes it applies to
  bool have_trig_[kRods];
  F sin_[kRods], cos_[kRods];
  Impulse<F> acc_[kMulti ? kMaxContacts : 1];
};

// Rolling resistance on the field (contact 0 carried load): the horizontal velocity loses
// rolling_deceleration h in magnitude, and the horizontal spin is scaled by the same factor
// so a rolling ball stays rolling (v = w x r n). Spin about the vertical decays.
template <class F>
FOOS_INLINE void roll_resist(const StepParams& p, const LaneParams<F>& lp, BallLanes<F>& b,
                             F field_lambda) {
  auto loaded = field_lambda > 0.0f;
  F speed = vsqrt(b.vx * b.vx + b.vz * b.vz);
  F k = vmax(speed - lp.roll_dv, splat<F>(0.0f)) / vmax(speed, splat<F>(1e-12f));
  k = select(loaded, k, splat<F>(1.0f));
  b.vx = b.vx * k;
  b.vz = b.vz * k;
  b.wx = b.wx * k;
  b.wz = b.wz * k;
  b.wy = b.wy * select(loaded, splat<F>(p.spin_factor), splat<F>(1.0f));
}

template <class F>
FOOS_INLINE void integrate_ball(const StepParams& p, BallLanes<F>& b) {
  b.px = b.px + b.vx * p.h;
  b.py = b.py + b.vy * p.h;
  b.pz = b.pz + b.vz * p.h;
}

// x + 0 turns -0 into +0 and leaves every other value alone. A contact that is not solved
// and one solved with a zero impulse then leave bit-identical states (v + (-0) can flip the
// sign of a zero velocity), so skipping never depends on which lanes share a chunk.
template <class F>
FOOS_INLINE void canonical_zeros(BallLanes<F>& b) {
  for (F* x : {&b.px, &b.py, &b.pz, &b.vx, &b.vy, &b.vz, &b.wx, &b.wy, &b.wz}) *x = *x + 0.0f;
}

// One full sub-step of the ball and both rods, with each lane's own parameters k.
template <class F>
FOOS_INLINE void substep(const StepParams& p, const LaneParams<F>& k, BallLanes<F>& b,
                         RodLanes<F>* rods) {
  for (int r = 0; r < kRods; ++r)
    if (p.figures[r] > 0) motor_substep(p, k, r, rods[r]);
  const F v0x = b.vx, v0y = b.vy, v0z = b.vz;  // before gravity: the approach restitution sees
  apply_ball_forces(p, b);
  F field_lambda, dpx, dpy, dpz;
  if (p.iterations == 1) {
    ContactSolver<F, false> solver(p, k, b, rods, v0x, v0y, v0z);
    solver.pass();
    solver.restitute();
    field_lambda = solver.field_lambda;
    dpx = solver.dpx, dpy = solver.dpy, dpz = solver.dpz;
  } else {
    ContactSolver<F, true> solver(p, k, b, rods, v0x, v0y, v0z);
    for (int it = 0; it < p.iterations; ++it) solver.pass();
    solver.finish();
    solver.restitute();
    field_lambda = solver.field_lambda;
    dpx = solver.dpx, dpy = solver.dpy, dpz = solver.dpz;
  }
  roll_resist(p, k, b, field_lambda);
  integrate_ball(p, b);
  b.px = b.px + dpx;
  b.py = b.py + dpy;
  b.pz = b.pz + dpz;
  canonical_zeros(b);
}

// The same on a fixed table (every lane has the table's parameters).
template <class F>
FOOS_INLINE void substep(const StepParams& p, BallLanes<F>& b, RodLanes<F>* rods) {
  substep(p, LaneParams<F>::of_table(p), b, rods);
}

}  // namespace foos::kernels
