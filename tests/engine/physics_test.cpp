// The physics a player sees: rest, rolling, bounces, no tunnelling, figures that block,
// let the ball pass under, shoot and pin it, goals only through the mouth, corner ramps.
#include <gtest/gtest.h>

#include <array>

#include <cmath>

#include "engine/env.h"
#include "tests/engine/physics_util.h"

namespace foos::test {
namespace {

constexpr float kPi = 3.14159265f;

StepOutputs no_outputs() {
  return StepOutputs{};
}

TEST(Physics, BallAtRestStaysAtRest) {
  BatchEnv env(physics_config(), 1, 1);
  const float r = env.table().ball_radius;
  place_ball(env, 0, {0.24f, r, 0.05f});
  for (int t = 0; t < 600; ++t) env.step(no_outputs());
  EnvSnapshot s = env.snapshot(0);
  EXPECT_NEAR(s.ball_pos[0], 0.24f, 1e-6f);
  EXPECT_NEAR(s.ball_pos[1], r, 1e-4f);
  EXPECT_NEAR(s.ball_pos[2], 0.05f, 1e-6f);
  EXPECT_LT(speed(s), 1e-4f);
}

TEST(Physics, RollingBallSlowsDownAndStops) {
  BatchEnv env(physics_config(), 1, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius, v0 = 0.4f;
  // rolling without slip along +z: v = w x (r n) with n = +y gives w_x = v_z / r
  place_ball(env, 0, {0.24f, r, -0.2f, 0, 0, v0, v0 / r, 0, 0});
  float prev = v0;
  int stopped_at = -1;
  for (int k = 0; k < 300; ++k) {
    env.step(no_outputs());
    float v = speed(env.snapshot(0));
    EXPECT_LE(v, prev + 1e-4f) << "step " << k;  // never speeds up
    prev = v;
    if (v < 1e-3f && stopped_at < 0) stopped_at = k;
  }
  ASSERT_GE(stopped_at, 0) << "the ball never stopped";
  // v^2 / (2 a) with a = rolling_deceleration; time v / a
  float expected_distance = v0 * v0 / (2 * t.rolling_deceleration);
  float distance = env.snapshot(0).ball_pos[2] + 0.2f;
  EXPECT_NEAR(distance, expected_distance, 0.05f * expected_distance);
  EXPECT_NEAR(stopped_at / t.control_hz, v0 / t.rolling_deceleration, 0.1f);
}

TEST(Physics, WallBounceObeysRestitutionAndReflection) {
  BatchEnv env(physics_config(), 1, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius;
  const float vx = 0.6f, vz = 2.0f;
  // rolling ball heading for the +z side wall between the rods
  place_ball(env, 0, {0.20f, r, 0.20f, vx, 0, vz, vz / r, 0, -vx / r});
  bool bounced = false;
  EnvSnapshot before = env.snapshot(0);
  for (int k = 0; k < 60 && !bounced; ++k) {
    EnvSnapshot s0 = env.snapshot(0);
    env.step(no_outputs());
    EnvSnapshot s1 = env.snapshot(0);
    if (s1.ball_vel[2] < 0) bounced = true, before = s0;
  }
  ASSERT_TRUE(bounced);
  for (int k = 0; k < 3; ++k) env.step(no_outputs());  // let the contact settle
  EnvSnapshot after = env.snapshot(0);
  float e = -after.ball_vel[2] / before.ball_vel[2];
  EXPECT_NEAR(e, t.wall_restitution, 0.06f);
  // the tangential (x) velocity is kept up to wall friction and rolling loss
  EXPECT_NEAR(after.ball_vel[0], before.ball_vel[0], 0.25f * vx);
  // reflection angle: tan(out) = vx / |vz_out| = tan(in) / e
  float angle_in = std::atan2(before.ball_vel[0], before.ball_vel[2]);
  float angle_out = std::atan2(after.ball_vel[0], -after.ball_vel[2]);
  EXPECT_NEAR(std::tan(angle_out), std::tan(angle_in) / t.wall_restitution,
              0.3f * std::tan(angle_in) / t.wall_restitution);
  EXPECT_LE(after.ball_pos[2], t.half_width() - r + 1e-3f);
}

// A ball dropped onto the field bounces with impact speeds v0, e v0, e^2 v0, ... (v0 =
// sqrt(2 g h0)) until one is below restitution_threshold, and then rests. The flights take
// sqrt(2 h0 / g) + sum_k 2 e^k v0 / g < sqrt(2 h0 / g) + 2 v0 e / ((1 - e) g), so out of
// every rod's reach the `stopped` event fires within that plus rest_time (plus a control
// step for the rest clock to start and one for the events).
TEST(Physics, DroppedBallComesToRestAndStops) {
  EnvConfig cfg = physics_config(false);
  cfg.table.rest_time = EnvConfig{}.table.rest_time;
  BatchEnv env(cfg, 1, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius, h0 = 0.0125f, e = t.wall_restitution;
  ASSERT_GT(std::fabs(0.25f - t.striker.x), t.figure_reach + t.figure_radius + r);
  place_ball(env, 0, {0.25f, r + h0, 0.25f});
  const float g = t.gravity, v0 = std::sqrt(2 * g * h0);
  const float bound =
      std::sqrt(2 * h0 / g) + 2 * v0 * e / ((1 - e) * g) + t.rest_time + 2 / t.control_hz;
  uint8_t events = 0;
  StepOutputs out;
  out.events = &events;
  int stopped_at = -1;
  for (int k = 0; k < 300 && stopped_at < 0; ++k) {
    EnvSnapshot before = env.snapshot(0);
    env.step(out);
    if (events & kEventStopped) {
      stopped_at = k;
      EXPECT_LT(speed(before), t.rest_speed);
      EXPECT_NEAR(before.ball_pos[1], r, 1e-4f);
    }
  }
  ASSERT_GE(stopped_at, 0) << "the ball never came to rest";
  EXPECT_LE((stopped_at + 1) / t.control_hz, bound);
}

// Kinetic plus potential energy of the ball.
float energy(const TableDesc& t, const EnvSnapshot& s) {
  const float inertia = 0.4f * t.ball_mass * t.ball_radius * t.ball_radius;
  float w2 = s.ball_spin[0] * s.ball_spin[0] + s.ball_spin[1] * s.ball_spin[1] +
             s.ball_spin[2] * s.ball_spin[2];
  return 0.5f * t.ball_mass * speed(s) * speed(s) + 0.5f * inertia * w2 +
         t.ball_mass * t.gravity * s.ball_pos[1];
}

// A ball driven into the corner between a goal post and the end wall meets both in one
// sub-step. Each contact may reflect at most e times its own approach speed, so the bounce
// never adds energy: the ball's energy never grows, for shots from either side of each post
// at 30 to 60 degrees and 3 to 9 m/s.
TEST(Physics, PostAndEndWallTogetherDoNotCreateEnergy) {
  const int kN = 96;
  BatchEnv env(physics_config(false), kN, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius, g = 0.5f * t.goal_width;
  for (int i = 0; i < kN; ++i) {
    float side = i % 2 ? 1.0f : -1.0f;       // which post
    float out = (i / 2) % 2 ? 1.0f : -1.0f;  // aimed just outside or just inside the mouth
    float a = (30.0f + 30.0f * float((i / 4) % 6) / 5.0f) * kPi / 180.0f;
    float v = 3.0f + 6.0f * float(i / 24) / 3.0f;
    // the ball reaches x = r at z = aim, moving towards -x and towards the post
    float aim = side * (g + out * 0.3f * r), dir = out > 0 ? -side : side;
    float d = 0.06f;  // distance travelled to the aim point
    place_ball(env, i,
               {r + d * std::cos(a), r, aim - dir * d * std::sin(a), -v * std::cos(a), 0,
                dir * v * std::sin(a)});
  }
  std::vector<float> prev(kN);
  for (int i = 0; i < kN; ++i) prev[i] = energy(t, env.snapshot(i));
  std::vector<uint8_t> events(kN), ended(kN, 0);
  StepOutputs o;
  o.events = events.data();
  for (int k = 0; k < 8; ++k) {
    env.step(o);
    for (int i = 0; i < kN; ++i) {
      if (events[i]) ended[i] = 1;
      if (ended[i]) continue;
      float en = energy(t, env.snapshot(i));
      EXPECT_LE(en, prev[i] * (1 + 1e-5f) + 1e-7f) << "shot " << i << " step " << k;
      prev[i] = en;
    }
  }
}

// A ball fired past an upright figure at impact parameter b (its centre's offset from the
// figure's plane) meets the capsule where |c - q| = R = r + figure_radius, i.e. with the
// normal n = (sqrt(R^2 - b^2), 0, b) / R, and must bounce there and along that normal: the
// normal velocity becomes -e times the approach along n, the tangential one changes by no
// more than the friction cone allows, mu (1 + e) |vn|, and it turns at the surface, not a
// sub-step's travel before it. Every sub-step is observed (control_hz 480, 1 sub-step).
TEST(Physics, BallReboundsAtTheSurfaceAlongTheTrueNormal) {
  EnvConfig cfg = physics_config();
  cfg.table.control_hz = 480.0f;
  cfg.table.substeps = 1;
  const int kOffsets = 13, kSpeeds = 3, kN = kOffsets * kSpeeds;
  BatchEnv env(cfg, kN, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius, R = r + t.figure_radius, e = t.figure_restitution;
  const float h = t.substep_dt(), gx = t.goalkeeper.x;
  const float speeds[kSpeeds] = {3.0f, 12.0f, 25.0f};
  float bs[kN], vs[kN];
  for (int i = 0; i < kN; ++i) {
    bs[i] = 0.9f * R * (float(i % kOffsets) / (kOffsets - 1) * 2 - 1);
    vs[i] = speeds[i / kOffsets];
    place_ball(env, i, {gx + R + 0.06f, r, bs[i], -vs[i], 0, 0});
    place_rod(env, i, Role::goalkeeper, 0, 0);
  }
  command(env, Role::goalkeeper, 0, 0);
  command(env, Role::striker, 0, 0);
  std::vector<int> done(kN, 0);
  for (int k = 0; k < 40; ++k) {
    std::vector<EnvSnapshot> before(kN);
    for (int i = 0; i < kN; ++i) before[i] = env.snapshot(i);
    env.step(StepOutputs{});
    for (int i = 0; i < kN; ++i) {
      EnvSnapshot s = env.snapshot(i);
      const float dvx = s.ball_vel[0] - before[i].ball_vel[0];
      const float dvz = s.ball_vel[2] - before[i].ball_vel[2];
      if (done[i] || std::sqrt(dvx * dvx + dvz * dvz) < 0.2f * vs[i]) continue;  // not yet
      done[i] = 1;
      const float b = bs[i];
      const float nx = std::sqrt(R * R - b * b) / R, nz = b / R;  // true normal at contact
      const float vin_n = before[i].ball_vel[0] * nx + before[i].ball_vel[2] * nz;
      const float vin_t = before[i].ball_vel[0] * -nz + before[i].ball_vel[2] * nx;
      const float vout_n = s.ball_vel[0] * nx + s.ball_vel[2] * nz;
      const float vout_t = s.ball_vel[0] * -nz + s.ball_vel[2] * nx;
      EXPECT_NEAR(vout_n, -e * vin_n, 0.05f * e * std::fabs(vin_n) + 0.01f * vs[i])
          << "b " << b << " v " << vs[i];
      EXPECT_LE(std::fabs(vout_t - vin_t),
                t.figure_friction * (1 + e) * std::fabs(vin_n) + 0.02f * vs[i])
          << "b " << b << " v " << vs[i];
      // it left the surface within this sub-step
      const float speed_out =
          std::sqrt(s.ball_vel[0] * s.ball_vel[0] + s.ball_vel[2] * s.ball_vel[2]);
      EXPECT_LE(figure_distance(t, s, Role::goalkeeper, 0) - R, speed_out * h + 1e-3f)
          << "b " << b << " v " << vs[i];
      EXPECT_GE(figure_distance(t, s, Role::goalkeeper, 0) - R, -t.contact_slop - 1e-4f);
    }
  }
  for (int i = 0; i < kN; ++i) EXPECT_TRUE(done[i]) << "shot " << i << " never came back";
}

// A foot swinging up to 150 rad/s down onto a ball nearly at rest behind the rod (the
// state of the repro, seed 91, step 193): it turns 0.31 rad per sub-step, 20 mm at
// the ball, nearly its own thickness, so in one sub-step its axis can pass the ball's
// centre. Its tip meets the ball from above, the normal there within a few degrees of the
// vertical, inside the nip angle 2 atan(0.2) = 22.6 degrees: the ball, squeezed against the
// field, stops the foot (the rod's angular velocity drops to 0 at full command), and the
// foot never sinks into it: after every sub-step the overlap is within the slop.
TEST(Physics, FootComingDownOnARestingBallStopsOnIt) {
  EnvConfig cfg = physics_config(false);
  cfg.table.control_hz = 480.0f;
  cfg.table.substeps = 1;
  BatchEnv env(cfg, 1, 1);
  const TableDesc& t = env.table();
  ASSERT_NEAR(t.striker.figure_offsets[2], 0.183f, 1e-6f);
  place_ball(env, 0,
             {0.321071059f, 0.0177072641f, 0.178656459f, 0.0664661229f, 0.0253819078f,
              -0.126401648f, -7.22310162f, 27.4271545f, -3.79814315f});
  place_rod(env, 0, Role::striker, -0.00304167205f, -2.43723106f, -0.966666818f, 90.0f);
  command(env, Role::striker, 0.8f, 1.0f);
  uint8_t events = 0;
  StepOutputs o;
  o.events = &events;
  float worst = 0, fastest = 0;
  bool stopped = false;
  for (int k = 0; k < 16; ++k) {
    env.step(o);
    EnvSnapshot s = env.snapshot(0);
    worst =
        std::max(worst, t.ball_radius + t.figure_radius - figure_distance(t, s, Role::striker, 2));
    fastest = std::max(fastest, std::fabs(s.rod_angular_vel[1]));
    stopped = stopped || (fastest > 100.0f && s.rod_angular_vel[1] == 0.0f);
  }
  EXPECT_TRUE(stopped) << "the ball should stop the foot that pins it";
  EXPECT_LE(worst, t.contact_slop);
}

// Physics of a foot coming down on a ball that lies on the field: the tip of a figure
// swinging at 50, 100 or 150 rad/s from either side, from 0.2 to 1 rad before the ball,
// onto a ball whose centre lies 0 to 28 mm radially outside the tip's circle (28.5 mm, the
// two radii, is where the tip just clears it). In every case the foot never sinks into
// the ball by more than the slop over the first 10 sub-steps (20 ms). Where the tip meets
// the ball (found here by turning the foot in steps of 1e-4 rad, from geometry alone) with
// its normal inside the nip angle 2 atan(mu) (mu = 0.2, the smaller static friction of the
// field and the figure), the ball is held: a body under two contact forces is in
// equilibrium only if both act along the chord between the contact points, which on a
// sphere makes half the angle between the normals with each of them, and both must lie in
// their friction cones. There the rod stops on the ball and the ball stays slow; outside
// it (by a degree's margin) the ball squirts out and the rod keeps turning.
TEST(Physics, FootNeverSinksIntoABallOnTheFieldAndStopsWhereItNipsIt) {
  EnvConfig cfg = physics_config(true);
  cfg.table.control_hz = 480.0f;
  cfg.table.substeps = 1;
  const float nip =
      2.0f * std::atan(std::min(cfg.table.field_static_friction, cfg.table.figure_friction));
  const float margin = 1.0f * kPi / 180.0f;
  int cases = 0, nipped = 0, squirted = 0;
  for (int side = -1; side <= 1; side += 2)
    for (float omega : {50.0f, 100.0f, 150.0f})
      for (float before : {0.2f, 0.35f, 0.5f, 0.7f, 1.0f})
        for (float gap_mm = 0; gap_mm <= 28; gap_mm += 0.5f) {
          BatchEnv env(cfg, 1, 1);
          const TableDesc& t = env.table();
          const float r = t.ball_radius, radii = r + t.figure_radius, dy = t.rod_height - r;
          const float radial = t.figure_reach + gap_mm * 1e-3f;
          const float dx = std::sqrt(radial * radial - dy * dy), beta = std::atan2(dx, dy);
          const float x0 = t.goalkeeper.x + side * dx;
          const float a_start = side * (beta + before);
          place_ball(env, 0, {x0, r, 0.0f});
          place_rod(env, 0, Role::goalkeeper, 0, a_start, 0, -side * omega);
          command(env, Role::goalkeeper, 0, -side * omega / t.angular_speed);
          command(env, Role::striker, 0, 0);
          if (figure_distance(t, env.snapshot(0), Role::goalkeeper, 0) < radii) continue;
          // where the foot's capsule first touches the ball, and the normal there
          float phi = -1;
          for (float a = a_start; side * a > side * (a_start - side * 1.5f); a -= side * 1e-4f) {
            float ex = x0 - t.goalkeeper.x, ey = r - t.rod_height;
            float d0 = std::sin(a), d1 = -std::cos(a);
            float tt = std::fmin(std::fmax(ex * d0 + ey * d1, 0.0f), t.figure_reach);
            float nx = ex - tt * d0, ny = ey - tt * d1, dist = std::sqrt(nx * nx + ny * ny);
            if (dist <= radii) {
              phi = std::acos(std::fmin(-ny / dist, 1.0f));
              break;
            }
          }
          if (phi < 0) continue;  // the foot passes over the ball
          ++cases;
          float worst = 0, vmax = 0;
          bool stopped = false;
          for (int k = 0; k < 10; ++k) {
            uint8_t ev = 0;
            StepOutputs o;
            o.events = &ev;
            env.step(o);
            if (ev & kEventGoal) break;
            EnvSnapshot s = env.snapshot(0);
            worst = std::max(worst, radii - figure_distance(t, s, Role::goalkeeper, 0));
            vmax = std::max(vmax, speed(s));
            stopped = stopped || s.rod_angular_vel[0] == 0.0f;
          }
          SCOPED_TRACE(::testing::Message()
                       << "side " << side << " omega " << omega << " start " << before
                       << " rad before, gap " << gap_mm << " mm, normal " << phi * 180 / kPi
                       << " degrees from the vertical");
          EXPECT_LE(worst, t.contact_slop);
          if (phi < nip - margin) {
            ++nipped;
            EXPECT_TRUE(stopped) << "the nipped ball should stop the foot";
            EXPECT_LT(vmax, 0.5f) << "a nipped ball is held";
          } else if (phi > nip + margin) {
            ++squirted;
            EXPECT_FALSE(stopped) << "outside the nip angle the ball squirts out";
          }
        }
  EXPECT_GT(cases, 1000);
  EXPECT_GT(nipped, 300);
  EXPECT_GT(squirted, 300);
}

// A goalkeeper foot swinging down at 30-90 rad/s onto a ball that hops just above the
// field (a state from the 10^7-step stress run) bounces it down at the field. The field
// carried no load in the solve, so it is the bounce's velocity that must not carry the
// ball through it: the ball never ends a step more than the stress test's 3 mm tolerance
// below the field.
TEST(Physics, FootBounceNeverSendsTheBallThroughTheField) {
  BatchEnv env(physics_config(), 1, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius, tol = 0.003f;
  place_ball(env, 0,
             {0.141401052f, 0.0205565114f, -0.116724223f, -0.458631754f, 0.312790334f, 1.68221748f,
              -28.4864559f, 9.23171234f, 41.3945274f});
  place_rod(env, 0, Role::goalkeeper, -0.0915069804f, 2.2208848f, -0.699999928f, -30.0f);
  command(env, Role::goalkeeper, 0.6f, -0.6f);
  command(env, Role::striker, 0.0f, 0.0f);
  for (int k = 0; k < 4; ++k) {
    env.step(StepOutputs{});
    EnvSnapshot s = env.snapshot(0);
    EXPECT_GE(s.ball_pos[1], r - tol) << "below the field, step " << k;
  }
}

// A 15 m/s ball, fired at an upright goalkeeper figure from many angles, never ends up
// overlapping it and never passes through it; fired at the walls it never leaves the field.
TEST(Physics, FastBallNeverTunnels) {
  EnvConfig cfg = physics_config();
  const int kAngles = 64;
  BatchEnv env(cfg, kAngles, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius, v = 15.0f;
  const float gx = t.goalkeeper.x;
  for (int i = 0; i < kAngles; ++i) {
    // directions from -60 to +60 degrees around -x, all aimed at the figure's foot
    float a = (-60.0f + 120.0f * i / (kAngles - 1)) * kPi / 180.0f;
    float dx = -std::cos(a), dz = std::sin(a);
    float start = 0.2f;
    place_ball(env, i, {gx - dx * start, r, -dz * start, v * dx, 0, v * dz});
    place_rod(env, i, Role::goalkeeper, 0, 0);
  }
  command(env, Role::goalkeeper, 0, 0);
  command(env, Role::striker, 0, 0);
  std::vector<uint8_t> ended(kAngles, 0), events(kAngles);
  StepOutputs out;
  out.events = events.data();
  for (int k = 0; k < 30; ++k) {
    env.step(out);
    for (int i = 0; i < kAngles; ++i) {
      if (events[i] & (kEventGoal | kEventBehindStriker)) ended[i] = 1;
      if (ended[i]) continue;
      EnvSnapshot s = env.snapshot(i);
      EXPECT_GT(figure_distance(t, s, Role::goalkeeper, 0), r + t.figure_radius - 0.003f)
          << "angle " << i << " step " << k;
      EXPECT_LE(std::fabs(s.ball_pos[2]), t.half_width() - r + 0.003f) << "angle " << i;
      EXPECT_GE(s.ball_pos[1], r - 0.003f);
    }
  }
  // aimed straight at the foot (within the capsule's half width), the ball must come back
  for (int i = 0; i < kAngles; ++i) {
    float a = (-60.0f + 120.0f * i / (kAngles - 1));
    if (std::fabs(a) < 2.0f) {
      EXPECT_FALSE(events[i] & kEventGoal) << "ball went through the figure at " << a << " deg";
    }
  }
}

TEST(Physics, FastBallNeverPassesTheEndWall) {
  const int kN = 32;
  BatchEnv env(physics_config(false), kN, 1);  // no goalkeeper: the wall alone
  const TableDesc& t = env.table();
  const float r = t.ball_radius;
  for (int i = 0; i < kN; ++i) {
    // aimed at the wall beside the mouth, 15 m/s, angles 0 to 60 degrees
    float a = (60.0f * i / (kN - 1)) * kPi / 180.0f;
    float z = 0.5f * t.goal_width + 0.05f + 0.1f * float(i) / kN;
    place_ball(env, i,
               {0.15f, r, z - 0.15f * std::tan(a), -15.0f * std::cos(a), 0, 15.0f * std::sin(a)});
  }
  std::vector<uint8_t> events(kN);
  StepOutputs out;
  out.events = events.data();
  for (int k = 0; k < 6; ++k) {
    env.step(out);
    for (int i = 0; i < kN; ++i) {
      EXPECT_FALSE(events[i] & kEventGoal) << "shot " << i << " scored through the wall";
      EnvSnapshot s = env.snapshot(i);
      if (std::fabs(s.ball_pos[2]) > 0.5f * t.goal_width + r) {
        EXPECT_GE(s.ball_pos[0], r - 0.003f) << i;
      }
    }
  }
}

TEST(Physics, BallPassesUnderRaisedFigureAndIsStoppedByUpright) {
  BatchEnv env(physics_config(), 2, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius;
  for (int i = 0; i < 2; ++i) place_ball(env, i, {0.25f, r, 0.0f, -2.0f, 0, 0, 0, 0, 2.0f / r});
  place_rod(env, 0, Role::goalkeeper, 0, 0.5f * kPi);  // feet up (horizontal)
  place_rod(env, 1, Role::goalkeeper, 0, 0.0f);        // upright
  command(env, Role::goalkeeper, 0, 0);
  std::vector<uint8_t> events(2);
  StepOutputs out;
  out.events = events.data();
  bool goal[2] = {false, false};
  for (int k = 0; k < 40; ++k) {
    env.step(out);
    for (int i = 0; i < 2; ++i) goal[i] = goal[i] || (events[i] & kEventGoal);
    if (!goal[1]) {
      EXPECT_GT(env.snapshot(1).ball_pos[0], t.goalkeeper.x) << "passed the upright figure";
    }
  }
  EXPECT_TRUE(goal[0]) << "the ball should roll under the raised figure into the goal";
  EXPECT_FALSE(goal[1]);
}

TEST(Physics, SwingingFigureShootsAtItsContactPointVelocity) {
  EnvConfig cfg = physics_config(false);
  BatchEnv env(cfg, 1, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius, omega = -0.8f * t.angular_speed;
  const float bx = t.striker.x - 0.045f;
  place_ball(env, 0, {bx, r, 0.0f});
  // the middle figure swings towards the goal from behind, already at speed
  place_rod(env, 0, Role::striker, 0, 0.6f, 0, omega);
  command(env, Role::striker, 0, omega / t.angular_speed);
  float max_speed = 0, lever = 0, shot_vx = 0;
  for (int k = 0; k < 3; ++k) {
    EnvSnapshot s0 = env.snapshot(0);
    env.step(StepOutputs{});
    EnvSnapshot s1 = env.snapshot(0);
    if (speed(s1) > max_speed) {
      max_speed = speed(s1);
      shot_vx = s1.ball_vel[0];
      // the contact point's lever: from the rod axis to the ball's surface point facing it
      float dx = s0.ball_pos[0] - t.striker.x, dy = s0.ball_pos[1] - t.rod_height;
      lever = std::sqrt(dx * dx + dy * dy) - r;
    }
  }
  // A kinematic bat: the ball leaves at about (1 + e) times the contact-point velocity along
  // the normal; the normal is not exactly the velocity direction, so allow a wide band.
  float contact_speed = std::fabs(omega) * lever;
  EXPECT_GT(max_speed, 0.7f * contact_speed);
  EXPECT_LT(max_speed, 1.3f * (1 + t.figure_restitution) * contact_speed);
  EXPECT_LT(shot_vx, -0.5f * contact_speed) << "the shot must go towards the goal";
}

TEST(Physics, PinnedBallStaysPinned) {
  BatchEnv env(physics_config(false), 1, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius;
  // The toe held on top of the ball (how players pin it): the foot tip straight above the
  // ball centre, pressing 1 mm into it, so the contact normal is vertical. Tip height
  // rod_height - reach cos(a) = 2 r + figure_radius - 1 mm.
  const float tip_y = 2 * r + t.figure_radius - 0.001f;
  const float a = -std::acos((t.rod_height - tip_y) / t.figure_reach);
  const float x0 = t.striker.x + t.figure_reach * std::sin(a);
  place_ball(env, 0, {x0, r, 0.0f, 0, 0, 0.1f});  // nudged sideways
  place_rod(env, 0, Role::striker, 0, a);
  command(env, Role::striker, 0, 0);
  for (int k = 0; k < 120; ++k) env.step(StepOutputs{});
  EnvSnapshot s = env.snapshot(0);
  EXPECT_NEAR(s.ball_pos[0], x0, 0.005f);
  EXPECT_NEAR(s.ball_pos[2], 0.0f, 0.01f);
  EXPECT_LT(speed(s), 0.05f);
  EXPECT_NEAR(s.rod_angle[1], a, 1e-6f) << "the rod is kinematic: the ball never moves it";
}

TEST(Physics, GoalsCountOnlyThroughTheMouth) {
  const int kN = 3;
  BatchEnv env(physics_config(false), kN, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius;
  const float zs[kN] = {0.0f, 0.5f * t.goal_width - r - 0.002f, 0.5f * t.goal_width + r + 0.01f};
  for (int i = 0; i < kN; ++i) place_ball(env, i, {0.2f, r, zs[i], -3.0f, 0, 0, 0, 0, 3.0f / r});
  std::vector<uint8_t> events(kN), scored(kN, 0);
  StepOutputs out;
  out.events = events.data();
  for (int k = 0; k < 30; ++k) {
    env.step(out);
    for (int i = 0; i < kN; ++i) scored[i] |= (events[i] & kEventGoal) != 0;
  }
  EXPECT_TRUE(scored[0]);
  EXPECT_TRUE(scored[1]);
  EXPECT_FALSE(scored[2]);
}

TEST(Physics, CornerRampRollsTheBallOut) {
  BatchEnv env(physics_config(false), 1, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius;
  // at rest deep in the +z corner of the goal end, resting on the ramp
  float x = r + 0.001f, z = t.half_width() - r - 0.001f;
  place_ball(env, 0, {x, r + t.ramp_height, z});
  for (int k = 0; k < 90; ++k) env.step(StepOutputs{});
  EnvSnapshot s = env.snapshot(0);
  float moved = ((s.ball_pos[0] - x) - (s.ball_pos[2] - z)) * 0.70710678f;  // along the diagonal
  EXPECT_GT(moved, 0.02f) << "the ball should roll out of the corner";
  EXPECT_LT(s.ball_pos[1], r + 0.002f) << "and end on the field";
}

// Separation of the ball from the corner ramp at z = side * w/2 (engine/env.cpp's plane:
// y = H - slope d, d = (x + w/2 - side z) / sqrt 2 along the corner's diagonal), and the
// height of the ramp plane's point nearest to the ball centre: the ramp is the table's
// surface there only where that point lies above the field (y >= 0).
struct RampContact {
  float s, foot_y;
};
RampContact ramp_contact(const TableDesc& t, const EnvSnapshot& b, float side) {
  const float k = 0.70710678f, slope = t.ramp_height / t.ramp_length;
  const float inv = 1.0f / std::sqrt(1.0f + slope * slope);
  const float d = (b.ball_pos[0] + (t.half_width() - side * b.ball_pos[2])) * k;
  const float dist = (b.ball_pos[1] - t.ramp_height + slope * d) * inv;  // centre to plane
  return {dist - t.ball_radius, b.ball_pos[1] - dist * inv};
}

// A ball falling onto a corner ramp (the paper's raised corners) from 0.5 to 8 m/s, where
// the ramp's foot meets the field and higher up, straight down and moving down the slope. The ramp
// is a static plane: the ball bounces off it at its surface, so no sub-step ends with the ball more
// than the slop inside the ramp where the ramp is the surface (its nearest point above the field),
// and the bounce adds no energy (e <= 1, a static surface does no work). Every sub-step is observed
// (control_hz 480, 1 sub-step). Before the ramps turned the bounce back to their surface the ball
// ended up to 2.6 mm inside (the seed 115).
TEST(Physics, BallBouncesOffACornerRampAtItsSurface) {
  EnvConfig cfg = physics_config(false);
  cfg.table.control_hz = 480.0f;
  cfg.table.substeps = 1;
  const float ds[] = {0.026f, 0.032f, 0.038f, 0.042f, 0.046f};
  const float speeds[] = {0.5f, 1.0f, 2.0f, 4.0f, 8.0f};
  const float slants[] = {0.0f, 0.5f, 1.0f};  // speed down the slope per unit of falling speed
  struct Start {
    Ball b;
    float v;
  };
  std::vector<Start> starts;
  const TableDesc t0 = cfg.table;
  const float k = 0.70710678f, r = t0.ball_radius, h = t0.substep_dt();
  const float slope = t0.ramp_height / t0.ramp_length, inv = 1.0f / std::sqrt(1 + slope * slope);
  for (float side : {1.0f, -1.0f})
    for (float d : ds)
      for (float v : speeds)
        for (float slant : slants) {
          // meets the ramp with its centre above the ramp point at distance d along the
          // diagonal (the normal's tilt moves it r slope / sqrt(1 + slope^2) = 3.4 mm
          // further out), up to 4 sub-steps and 8 mm of fall after the start
          const float dc = d + r * slope * inv, yc = t0.ramp_height - slope * d + r * inv;
          const float fall = std::min(4 * h, 0.008f / v);
          const float x = (dc - slant * v * fall) * k, z = side * (t0.half_width() - x);
          if (x < r + 1e-3f) continue;  // would start in the end wall
          starts.push_back({{x, yc + v * fall, z, slant * v * k, -v, -side * slant * v * k},
                            v * std::sqrt(1 + slant * slant)});
        }
  const int n = int(starts.size());
  ASSERT_GT(n, 100);
  BatchEnv env(cfg, n, 1);
  const TableDesc& t = env.table();
  for (int i = 0; i < n; ++i) place_ball(env, i, starts[size_t(i)].b);
  command(env, Role::striker, 0, 0);
  float worst = 0;
  std::vector<int> met(n, 0);
  std::vector<EnvSnapshot> before(n);
  for (int step = 0; step < 24; ++step) {
    for (int j = 0; j < n; ++j) before[size_t(j)] = env.snapshot(j);
    env.step(StepOutputs{});
    for (int j = 0; j < n; ++j) {
      const EnvSnapshot s = env.snapshot(j);
      const float side = s.ball_pos[2] > 0 ? 1.0f : -1.0f;
      const RampContact c = ramp_contact(t, s, side);
      if (c.foot_y >= 0) {
        worst = std::max(worst, -c.s);
        EXPECT_GE(c.s, -t.contact_slop) << "ball " << j << " sub-step " << step;
      }
      // it met the ramp: within a sub-step's travel of it, where the ramp is the surface,
      // before the sub-step in which its velocity along the ramp's normal turned
      const RampContact c0 = ramp_contact(t, before[size_t(j)], side);
      auto vn = [&](const EnvSnapshot& x) {
        return (slope * k * x.ball_vel[0] + x.ball_vel[1] - side * slope * k * x.ball_vel[2]) * inv;
      };
      met[size_t(j)] |= c0.foot_y >= 0 && c0.s < speed(before[size_t(j)]) * h + 1e-3f &&
                        vn(before[size_t(j)]) < 0 && vn(s) > 0;
      EXPECT_LE(speed(s), starts[size_t(j)].v + 9.81f * h * float(step + 1) + 1e-3f)
          << "ball " << j << " gained energy at sub-step " << step;
    }
  }
  for (int j = 0; j < n; ++j)
    EXPECT_TRUE(met[size_t(j)]) << "ball " << j << " missed the ramp: start "
                                << starts[size_t(j)].b.x << " " << starts[size_t(j)].b.y << " "
                                << starts[size_t(j)].b.z << " v " << starts[size_t(j)].b.vx << " "
                                << starts[size_t(j)].b.vy;
  std::printf("deepest into a ramp: %.3f mm\n", worst * 1e3f);
}

// A goalkeeper foot swinging at 60 to 150 rad/s towards the goal end wall, beside the
// mouth, through a ball that lies or rolls slowly in front of the wall (the seed
// 163: the foot drove the ball into the wall, the wall's bounce sent it back into the foot
// still coming, and the step ended 14.2 mm inside it). A kinematic foot and a static wall
// leave the ball two ways out: it squirts out along the wall (outside the nip angle
// 2 atan(mu) between the normals, mu = 0.1 the smaller of the wall's and the figure's
// friction), or it jams and stops the rod. Either way no sub-step ends with the ball more
// than the slop inside the foot (plus 0.1 mm: a rod the ball stopped accelerates again by
// angular_accel h = 19.6 rad/s in the next sub-step, and the meeting angle is found to a
// tenth of a millimetre at the ball), nor more than the slop inside the wall.
TEST(Physics, FootDrivingTheBallIntoTheEndWallNeverEndsInsideEither) {
  EnvConfig cfg = physics_config(true);
  cfg.table.control_hz = 480.0f;
  cfg.table.substeps = 1;
  // the lid that closes the table's volume at wall height lies within the keeper's reach;
  // raised out of it, the foot meets only the field and the wall
  cfg.table.wall_height = 0.3f;
  std::vector<std::array<float, 5>> cases;  // omega, x, z, vx, start angle
  for (float omega : {60.0f, 90.0f, 120.0f, 150.0f})
    for (float x : {0.020f, 0.030f, 0.040f, 0.050f})
      for (float z : {0.100f, 0.112f, 0.124f})
        for (float vx : {0.0f, -0.4f})
          for (float a0 : {0.6f, 1.0f, 1.4f}) cases.push_back({omega, x, z, vx, a0});
  const int n = int(cases.size());
  BatchEnv env(cfg, n, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius, radii = r + t.figure_radius;
  for (int i = 0; i < n; ++i) {
    const auto& c = cases[size_t(i)];
    place_ball(env, i, {c[1], r, c[2], c[3], 0, 0});
    // the foot at the ball's z, turning from a0 (tip towards +x, away from the goal)
    // through the vertical towards the wall at full speed
    place_rod(env, i, Role::goalkeeper, c[2], c[4], 0, -c[0]);
  }
  std::vector<float> cmd(size_t(n) * 2);
  for (int i = 0; i < n; ++i)
    cmd[2 * size_t(i)] = 0, cmd[2 * size_t(i) + 1] = -cases[size_t(i)][0] / t.angular_speed;
  env.set_commands(Role::goalkeeper, 0, n, cmd.data());
  command(env, Role::striker, 0, 0);
  float worst_foot = 0, worst_wall = 0;
  int touched = 0;
  std::vector<int> hit(n, 0);
  for (int k = 0; k < 40; ++k) {
    env.step(StepOutputs{});
    for (int i = 0; i < n; ++i) {
      const EnvSnapshot s = env.snapshot(i);
      const float foot = radii - figure_distance(t, s, Role::goalkeeper, 0);
      const float wall = std::fabs(s.ball_pos[2]) > 0.5f * t.goal_width ? r - s.ball_pos[0] : 0;
      worst_foot = std::max(worst_foot, foot), worst_wall = std::max(worst_wall, wall);
      hit[size_t(i)] |= foot > -1e-3f;
      EXPECT_LE(foot, t.contact_slop + 1e-4f) << "case " << i << " sub-step " << k;
      EXPECT_LE(wall, t.contact_slop) << "case " << i << " sub-step " << k;
    }
  }
  for (int i = 0; i < n; ++i) touched += hit[size_t(i)];
  EXPECT_GT(touched, n * 3 / 4) << "most feet should reach their ball";
  std::printf("deepest into the foot %.3f mm, into the wall %.3f mm; %d of %d feet met the ball\n",
              worst_foot * 1e3f, worst_wall * 1e3f, touched, n);
}

// A striker foot swinging down at 128 or 150 rad/s onto a ball that has just bounced up off
// the field, 5 to 18 mm above it (the seed 27, where the ball left at 41.2 m/s). The
// foot's contact point moves at most |u| = omega (reach + figure_radius) (the rod slides not
// at all here). Hitting the ball in the air, it can at most reflect the ball's velocity in
// its own frame: |v' - u| <= |v - u| (restitution e <= 1, friction dissipates), so
// |v'| <= |v| + 2 |u|. Driving it into the field, the ball squeezes out along the field:
// with the foot's normal at an angle theta > 2 atan(mu) from the vertical (inside it the
// ball stops the rod), the kinematic solution that keeps it out of both moves it at
// |u| / sin(theta) < |u| / sin(2 atan(mu)) = 2.6 |u| (mu = 0.2), plus its own speed
// (the solution is a projection, which does not lengthen velocities). So the ball never
// leaves faster than |v| + 2.6 |u|, and never ends a sub-step more than the slop inside
// the foot.
TEST(Physics, FootComingDownOnABallBouncingOffTheFieldThrowsItNoFasterThanPhysicsAllows) {
  EnvConfig cfg = physics_config(false);
  cfg.table.control_hz = 480.0f;
  cfg.table.substeps = 1;
  std::vector<std::array<float, 6>> cases;  // omega, height, vy, vx, dz, start angle
  for (float omega : {128.0f, 150.0f})
    for (float height : {0.005f, 0.011f, 0.018f})
      for (float vy : {3.0f, 7.8f})
        for (float vx : {0.0f, 2.1f})
          for (float dz : {0.0f, 0.008f, 0.014f})
            for (float a0 : {-2.0f, -1.8f, -1.6f, -1.4f})
              cases.push_back({omega, height, vy, vx, dz, a0});
  const int n = int(cases.size());
  BatchEnv env(cfg, n, 1);
  const TableDesc& t = env.table();
  const float r = t.ball_radius, radii = r + t.figure_radius;
  const float nip = 2.0f * std::atan(std::min(t.field_static_friction, t.figure_friction));
  std::vector<float> bound(n);
  for (int i = 0; i < n; ++i) {
    const auto& c = cases[size_t(i)];
    // the ball 60 mm in front of the rod, below the middle figure's sweep
    place_ball(env, i, {t.striker.x - 0.06f, r + c[1], c[4], c[3], c[2], 0});
    place_rod(env, i, Role::striker, 0, c[5], 0, c[0]);
    const float u = c[0] * (t.figure_reach + t.figure_radius);
    bound[size_t(i)] = std::sqrt(c[2] * c[2] + c[3] * c[3]) + u / std::sin(nip);
  }
  std::vector<float> cmd(size_t(n) * 2);
  for (int i = 0; i < n; ++i) cmd[2 * size_t(i) + 1] = cases[size_t(i)][0] / t.angular_speed;
  env.set_commands(Role::striker, 0, n, cmd.data());
  float fastest = 0, worst = 0;
  std::vector<int> hit(n, 0);
  std::vector<uint8_t> events(n);
  StepOutputs o;
  o.events = events.data();
  for (int k = 0; k < 12; ++k) {
    env.step(o);
    for (int i = 0; i < n; ++i) {
      const EnvSnapshot s = env.snapshot(i);
      const float v = speed(s), over = radii - figure_distance(t, s, Role::striker, 1);
      fastest = std::max(fastest, v), worst = std::max(worst, over);
      hit[size_t(i)] |= (events[size_t(i)] & kEventContactStriker) != 0;
      EXPECT_LE(v, bound[size_t(i)]) << "case " << i << " sub-step " << k;
      EXPECT_LE(over, t.contact_slop) << "case " << i << " sub-step " << k;
    }
  }
  int touched = 0;
  for (int i = 0; i < n; ++i) touched += hit[size_t(i)];
  EXPECT_GT(touched, n / 2) << "the feet should reach most balls";
  std::printf("fastest ball %.1f m/s; deepest into the foot %.2f mm; %d of %d feet met the ball\n",
              fastest, worst * 1e3f, touched, n);
}

TEST(Physics, RodMotorRespectsLimits) {
  BatchEnv env(physics_config(), 1, 1);
  const TableDesc& t = env.table();
  command(env, Role::striker, 1.0f, 1.0f);
  env.step(StepOutputs{});
  EnvSnapshot s = env.snapshot(0);
  // one step of 1/60 s from rest under the acceleration limits
  EXPECT_NEAR(s.rod_lateral_vel[1], std::fmin(t.lateral_speed, t.lateral_accel * t.dt()), 1e-3f);
  for (int k = 0; k < 60; ++k) env.step(StepOutputs{});
  s = env.snapshot(0);
  EXPECT_NEAR(s.rod_lateral[1], t.striker.travel, 1e-6f);
  EXPECT_EQ(s.rod_lateral_vel[1], 0.0f);
  EXPECT_NEAR(s.rod_angular_vel[1], t.angular_speed, 1e-2f);
  EXPECT_GE(s.rod_angle[1], -kPi);
  EXPECT_LT(s.rod_angle[1], kPi);
}

}  // namespace
}  // namespace foos::test
