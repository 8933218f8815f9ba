// Per-environment physics (the config's `randomize` section) and the sensors of a real table
// (`sensors`): the draws, their independence from the batch, and the physics and the camera
// checked against what they model.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "engine/env.h"
#include "engine/randomize.h"
#include "engine/scripted_policy.h"
#include "tests/engine/physics_util.h"

namespace foos::test {
namespace {

using ::testing::HasSubstr;

EnvConfig game() {
  EnvConfig cfg;
  cfg.task = Task::game;
  return cfg;
}

void play(BatchEnv& env, int steps, uint64_t seed) {
  for (int t = 0; t < steps; ++t) {
    apply_scripted(ScriptedKind::random, Role::striker, env, seed);
    apply_scripted(ScriptedKind::tracker, Role::goalkeeper, env, seed);
    env.step({});
  }
}

// The bits of environment i in the arrays `visit` lists (BatchState::visit, ...).
template <class S, class Visit>
void append_bits(const S& s, int i, Visit visit, std::vector<uint32_t>& bits) {
  visit(s, [&](const char*, const auto& a) {
    uint32_t b;
    std::memcpy(&b, &a[i], sizeof b);
    bits.push_back(b);
  });
}

// The bits of the batch state's arrays of environment i: the game, without the sensors.
std::vector<uint32_t> state_bits(const BatchEnv& env, int i) {
  std::vector<uint32_t> bits;
  append_bits(
      env.state(), i, [](const auto& s, auto f) { BatchState::visit(s, f); }, bits);
  return bits;
}

// The same with the sensors' arrays and the episode's parameters.
std::vector<uint32_t> lane_bits(const BatchEnv& env, int i) {
  std::vector<uint32_t> bits = state_bits(env, i);
  if (env.config().sensors.any())
    append_bits(
        env.state().sensor, i, [](const auto& s, auto f) { SensorState::visit(s, f); }, bits);
  append_bits(
      env.state().params, i, [](const auto& s, auto f) { EpisodeParams::visit(s, f); }, bits);
  return bits;
}

TEST(Randomize, RangesAtTheTablesValuesGiveTheFixedTablesBits) {
  // every parameter "randomised" over [v, v], v the table's value: the per-lane path of the
  // kernels does the fixed table's arithmetic exactly
  EnvConfig fixed = game(), lanes = game();
  const PhysicsValues v = physics_values(fixed.table);
  for (int k = 0; k < kNumRandomParams; ++k) {
    lanes.randomize.on[k] = true;
    lanes.randomize.range[k] = {v[k], v[k]};
  }
  BatchEnv a(fixed, 70, 3, 2), b(lanes, 70, 3, 2);
  play(a, 400, 3);
  play(b, 400, 3);
  EXPECT_EQ(a.state_hash(), b.state_hash());
}

TEST(Randomize, DrawsStayInTheirRangesAndCoverThem) {
  EnvConfig cfg = game();
  cfg.randomize = RandomizeDesc::real_table();
  std::vector<double> sum(kNumRandomParams, 0.0);
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const PhysicsValues v = draw_physics(cfg, 11, uint32_t(i % 50), uint32_t(i / 50));
    for (int k = 0; k < kNumRandomParams; ++k) {
      const DrawRange& r = cfg.randomize.range[k];
      ASSERT_GE(v[k], r.lo) << random_param_name(RandomParam(k));
      ASSERT_LE(v[k], r.hi) << random_param_name(RandomParam(k));
      sum[k] += v[k];
    }
  }
  // uniform: the mean is the midpoint within 4 standard errors ((hi - lo) / sqrt(12 n))
  for (int k = 0; k < kNumRandomParams; ++k) {
    const DrawRange& r = cfg.randomize.range[k];
    const double se = (r.hi - r.lo) / std::sqrt(12.0 * n);
    EXPECT_NEAR(sum[k] / n, 0.5 * (r.lo + r.hi), 4 * se) << random_param_name(RandomParam(k));
  }
  // a parameter left out keeps the table's value
  cfg.randomize.on[int(RandomParam::wall_friction)] = false;
  EXPECT_EQ(draw_physics(cfg, 11, 3, 4)[int(RandomParam::wall_friction)], cfg.table.wall_friction);
}

TEST(Randomize, TrajectoriesDoNotDependOnBatchSizeOrThreads) {
  EnvConfig cfg = game();
  cfg.randomize = RandomizeDesc::real_table();
  cfg.sensors = SensorDesc::camera();
  cfg.sensors.velocity_noise = {0.0f, 0.05f};
  BatchEnv small(cfg, 3, 5, 1), large(cfg, 150, 5, 2);
  // environment 40 of the large batch is environment 0 of a batch that starts there
  BatchEnv slice(cfg, 7, 5, 1, 40);
  // environment i of a batch numbered with period 3 is environment i mod 3 (common random
  // numbers), at every position of its chunks, with the random striker's streams too
  BatchEnv periodic(cfg, 40, 5, 2, 0, 3);
  for (int t = 0; t < 300; ++t) {
    for (BatchEnv* e : {&small, &large, &slice, &periodic}) {
      apply_scripted(ScriptedKind::random, Role::striker, *e, 5);
      apply_scripted(ScriptedKind::tracker, Role::goalkeeper, *e, 5);
      e->step({});
    }
    for (int i = 0; i < 3; ++i) ASSERT_EQ(lane_bits(small, i), lane_bits(large, i)) << t;
    ASSERT_EQ(lane_bits(slice, 0), lane_bits(large, 40)) << t;
    for (int i : {0, 4, 17, 39}) ASSERT_EQ(lane_bits(periodic, i), lane_bits(small, i % 3)) << t;
  }
  EXPECT_THROW(BatchEnv(cfg, 4, 5, 1, 0, -1), std::invalid_argument);
}

TEST(Randomize, ParametersChangeWithTheEpisode) {
  EnvConfig cfg = game();
  cfg.randomize = RandomizeDesc::real_table();
  const PhysicsValues a = draw_physics(cfg, 1, 0, 0), b = draw_physics(cfg, 1, 0, 1);
  const PhysicsValues c = draw_physics(cfg, 1, 1, 0), d = draw_physics(cfg, 2, 0, 0);
  EXPECT_NE(a, b);  // the next episode of the environment
  EXPECT_NE(a, c);  // another environment
  EXPECT_NE(a, d);  // another seed
  EXPECT_EQ(a, draw_physics(cfg, 1, 0, 0));
}

TEST(Randomize, TheBallsMassChangesNoTrajectory) {
  // Rods are kinematic and the table rigid: every impulse on the ball is (target velocity
  // change) x mass, friction is mu x that and the spin change r dP / I with I = 2/5 m r^2,
  // so the mass cancels from every velocity update. It is therefore no parameter to draw.
  // (In float arithmetic the cancellation leaves rounding differences, which contacts
  // amplify; so the check is a second of sliding, spinning, bouncing and rolling balls, not a
  // game.)
  EnvConfig light = physics_config(false), heavy = light;
  heavy.table.ball_mass = 0.4f;
  const int n = 8;
  BatchEnv a(light, n, 8, 1), b(heavy, n, 8, 1);
  const float r = light.table.ball_radius;
  for (BatchEnv* e : {&a, &b})
    for (int i = 0; i < n; ++i)  // thrown at the side and end walls with the wrong spin
      place_ball(*e, i,
                 {0.2f, r + 0.01f * float(i % 3), -0.1f, -1.0f - 0.2f * float(i), 0.5f, -1.5f,
                  30.0f * float(i % 2), 10.0f, -20.0f});
  double largest = 0;
  for (int t = 0; t < 60; ++t) {
    a.step({});
    b.step({});
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k)
        largest = std::max(
            largest, double(std::fabs(a.snapshot(i).ball_vel[k] - b.snapshot(i).ball_vel[k])));
  }
  EXPECT_LT(largest, 1e-4);  // m/s, float rounding of speeds of 1 to 2 m/s
}

TEST(Randomize, EachLaneBouncesOffTheWallWithItsOwnRestitution) {
  // a ball sliding square at a side wall on a frictionless, drag-free field, in 64 lanes
  // with their own wall_restitution: its normal speed after the bounce is e times the one
  // before, exactly (a restitution along the true normal, the wall's)
  EnvConfig cfg = physics_config(false);
  cfg.table.field_friction = cfg.table.field_static_friction = 0.0f;
  cfg.table.rolling_deceleration = cfg.table.linear_damping = 0.0f;
  cfg.randomize.on[int(RandomParam::wall_restitution)] = true;
  cfg.randomize.range[int(RandomParam::wall_restitution)] = {0.3f, 0.9f};
  const int n = 64;
  BatchEnv env(cfg, n, 21, 1);
  const float r = cfg.table.ball_radius, w = cfg.table.half_width();
  for (int i = 0; i < n; ++i) place_ball(env, i, {0.25f, r, w - r - 0.05f, 0, 0, 2.0f});
  for (int t = 0; t < 6; ++t) env.step({});  // meets the wall after 25 ms
  std::vector<float> e(n);
  for (int i = 0; i < n; ++i) {
    e[i] = env.state().params.wall_e[i];
    EXPECT_NEAR(env.snapshot(i).ball_vel[2], -e[i] * 2.0f, 1e-4f) << "lane " << i;
  }
  EXPECT_GT(*std::max_element(e.begin(), e.end()) - *std::min_element(e.begin(), e.end()), 0.3f);
}

TEST(Randomize, EachRodReachesItsOwnLateralSpeed) {
  EnvConfig cfg = physics_config(true);
  cfg.randomize.on[int(RandomParam::lateral_speed)] = true;
  cfg.randomize.range[int(RandomParam::lateral_speed)] = {2.0f, 4.0f};
  const int n = 40;
  BatchEnv env(cfg, n, 4, 1);
  for (int i = 0; i < n; ++i) place_ball(env, i, {0.25f, cfg.table.ball_radius, 0.3f});
  command(env, Role::striker, 1.0f, 0.0f);
  env.step({});  // 8 sub-steps of 100 m/s^2: 1.67 m/s, still accelerating
  env.step({});
  for (int i = 0; i < n; ++i) {
    const float vmax = env.state().params.lat_speed[i];
    const float v = env.snapshot(i).rod_lateral_vel[int(Role::striker)];
    // accelerating at 100 m/s^2 for 2/60 s reaches 3.33 m/s, or the lane's limit below that
    EXPECT_NEAR(v, std::min(vmax, 100.0f * 2.0f / 60.0f), 1e-3f) << "lane " << i;
  }
}

// The angular speed each lane's rod turns at after 20 steps of the same commands (the
// 9400 rad/s^2 limit reaches any speed below 170 rad/s within 2 ms).
std::vector<float> settled_angular_speeds(const EnvConfig& cfg, int n, float cmd) {
  BatchEnv env(cfg, n, 9, 1);
  for (int i = 0; i < n; ++i) place_ball(env, i, {0.25f, cfg.table.ball_radius, 0.3f});
  std::vector<float> w(static_cast<size_t>(n));
  for (int t = 0; t < 20; ++t) {
    command(env, Role::striker, 0.0f, cmd);
    env.step({});
  }
  for (int i = 0; i < n; ++i) w[size_t(i)] = env.snapshot(i).rod_angular_vel[int(Role::striker)];
  return w;
}

// The `motors` channel shows every environment its episode's servo limits, each over the
// table's minus 1, for both rods and at every episode; the nominal table reads 0 exactly.
TEST(Randomize, TheMotorsChannelShowsEachEpisodesServoLimits) {
  EnvConfig cfg = game();
  cfg.channels = {Channel::own_rod, Channel::motors};
  const RandomParam motors[4] = {RandomParam::lateral_speed, RandomParam::lateral_accel,
                                 RandomParam::angular_speed, RandomParam::angular_accel};
  const DrawRange ranges[4] = {{3.0f, 4.0f}, {45.0f, 135.0f}, {107.5f, 182.5f}, {4750, 12250}};
  for (int k = 0; k < 4; ++k)
    cfg.randomize.on[int(motors[k])] = true, cfg.randomize.range[int(motors[k])] = ranges[k];
  const int n = 37;  // a partial last chunk
  BatchEnv env(cfg, n, 5, 1);
  ASSERT_EQ(env.obs_dim(Role::goalkeeper), 8);
  std::vector<float> obs(size_t(n) * 8);
  const TableDesc& t = cfg.table;
  const float nominal[4] = {t.lateral_speed, t.lateral_accel, t.angular_speed, t.angular_accel};
  int later_episodes = 0;
  for (int round = 0; round < 4; ++round) {
    for (Role r : {Role::goalkeeper, Role::striker}) {
      env.write_observations(r, obs.data());
      const int d = env.obs_dim(r);
      for (int i = 0; i < n; ++i) {
        const PhysicsValues v = draw_physics(cfg, 5, env.env_id(i), env.state().episode[i]);
        for (int k = 0; k < 4; ++k)
          EXPECT_NEAR(obs[size_t(i) * d + d - 4 + k], v[int(motors[k])] / nominal[k] - 1.0f, 1e-5f)
              << "environment " << i << ", feature " << k;
      }
    }
    for (int i = 0; i < n; ++i) later_episodes += env.state().episode[i] > 0;
    play(env, 150, 5);
  }
  EXPECT_GT(later_episodes, 0) << "the channel was checked beyond the first episodes";
  EnvConfig plain = game();
  plain.channels = cfg.channels;
  BatchEnv nominal_table(plain, n, 5, 1);
  nominal_table.write_observations(Role::striker, obs.data());
  for (int i = 0; i < n; ++i)
    for (int k = 4; k < 8; ++k) EXPECT_EQ(obs[size_t(i) * 8 + k], 0.0f) << i;
}

TEST(Randomize, ACommandAsksForTheTablesSpeedAndTheDrawnLimitClipsIt) {
  // a servo tracks the speed it is asked for, in rad/s, and saturates at its own limit:
  // with the limit drawn from [120, 170] rad/s, a command of 0.4 turns every rod at
  // 0.4 x 150 = 60 rad/s, and a command of 1 at min(150, the lane's limit)
  EnvConfig cfg = physics_config(true);
  const float nominal = cfg.table.angular_speed;
  cfg.randomize.on[int(RandomParam::angular_speed)] = true;
  cfg.randomize.range[int(RandomParam::angular_speed)] = {120.0f, 170.0f};
  const int n = 40;
  BatchEnv probe(cfg, n, 9, 1);
  int below = 0, above = 0;
  for (int i = 0; i < n; ++i) {
    const float limit = probe.state().params.ang_speed[i];
    (limit < nominal ? below : above) += 1;
  }
  ASSERT_GT(below, 5);
  ASSERT_GT(above, 5);
  const std::vector<float> part = settled_angular_speeds(cfg, n, 0.4f);
  const std::vector<float> full = settled_angular_speeds(cfg, n, 1.0f);
  for (int i = 0; i < n; ++i) {
    const float limit = probe.state().params.ang_speed[i];
    EXPECT_NEAR(part[size_t(i)], 0.4f * nominal, 1e-3f) << "lane " << i << ", limit " << limit;
    EXPECT_NEAR(full[size_t(i)], std::min(nominal, limit), 1e-2f) << "lane " << i;
  }
  // `limit`: a command is a fraction of the lane's own limit (before 2026-12-24)
  cfg.randomize.command_scale = CommandScale::limit;
  const std::vector<float> scaled = settled_angular_speeds(cfg, n, 0.4f);
  for (int i = 0; i < n; ++i)
    EXPECT_NEAR(scaled[size_t(i)], 0.4f * probe.state().params.ang_speed[i], 1e-3f) << i;
}

TEST(Sensors, ObservationLatencyShowsTheBallAsItWas) {
  // with observation latency L and nothing else, the ball channel at step t is the exact
  // ball channel of step t - L, the rods' channels are today's, and the physics is the same
  EnvConfig exact = game(), late = game();
  late.sensors.observation_latency = {2, 2};
  const int n = 16, dim = observation_dim(exact, Role::striker);
  BatchEnv a(exact, n, 6, 1), b(late, n, 6, 1);
  std::vector<std::vector<float>> seen_a, seen_b;
  std::vector<std::vector<int>> steps;  // episode steps after each step
  for (int t = 0; t < 120; ++t) {
    for (BatchEnv* e : {&a, &b}) {
      apply_scripted(ScriptedKind::random, Role::striker, *e, 6);
      apply_scripted(ScriptedKind::tracker, Role::goalkeeper, *e, 6);
    }
    std::vector<float> oa(size_t(n) * dim), ob(size_t(n) * dim);
    StepOutputs out_a, out_b;
    out_a.obs[int(Role::striker)] = oa.data();
    out_b.obs[int(Role::striker)] = ob.data();
    a.step(out_a);
    b.step(out_b);
    for (int i = 0; i < n; ++i)  // latency changes what is seen, not the game
      ASSERT_EQ(state_bits(a, i), state_bits(b, i));
    seen_a.push_back(oa);
    seen_b.push_back(ob);
    steps.emplace_back();
    for (int i = 0; i < n; ++i) steps.back().push_back(b.snapshot(i).episode_step);
  }
  // striker observation: own rod 4, player positions 3, ball 4 (x, z, vx, vz), opponent 4
  const int ball = 4 + 3;
  int compared = 0;
  for (int t = 2; t < 120; ++t)
    for (int i = 0; i < n; ++i) {
      const float* now_b = &seen_b[t][size_t(i) * dim];
      const float* then_a = &seen_a[t - 2][size_t(i) * dim];
      const float* now_a = &seen_a[t][size_t(i) * dim];
      for (int k = 0; k < ball; ++k) ASSERT_EQ(now_b[k], now_a[k]) << "rod channels, t " << t;
      // an episode 2 or more steps old shows the ball of 2 steps ago (a younger one the
      // frame of its start)
      if (steps[t][i] < 2) continue;
      for (int k = ball; k < ball + 4; ++k) ASSERT_EQ(now_b[k], then_a[k]) << t;
      ++compared;
    }
  EXPECT_GT(compared, int(0.8 * 118 * n));  // most of them are
}

TEST(Sensors, ActionLatencyDelaysEveryCommand) {
  // a command given with 1 step of action latency acts as the exact table's command one
  // step later: the states agree when the exact table gets the commands a step late
  EnvConfig exact = physics_config(true), late = physics_config(true);
  exact.task = late.task = Task::game;
  late.sensors.action_latency = {1, 1};
  const int n = 8;
  BatchEnv a(exact, n, 2, 1), b(late, n, 2, 1);
  std::vector<float> prev(size_t(n) * 2, 0.0f), cmd(size_t(n) * 2);
  for (int t = 0; t < 80; ++t) {
    for (int i = 0; i < 2 * n; ++i) cmd[i] = 0.5f * std::sin(0.37f * float(t) + float(i));
    b.set_commands(Role::striker, 0, n, cmd.data());
    a.set_commands(Role::striker, 0, n, prev.data());
    prev = cmd;
    a.step({});
    b.step({});
    for (int i = 0; i < n; ++i) {
      const EnvSnapshot x = a.snapshot(i), y = b.snapshot(i);
      // a new episode starts both rods still (no command of it has acted yet)
      if (x.episode > 0 || y.episode > 0) continue;
      ASSERT_EQ(x.rod_lateral[1], y.rod_lateral[1]) << t;
      ASSERT_EQ(x.rod_angle[1], y.rod_angle[1]) << t;
      ASSERT_EQ(x.ball_pos[0], y.ball_pos[0]) << t;
    }
  }
}

TEST(Sensors, PositionNoiseHasItsStandardDeviation) {
  EnvConfig cfg = game();
  cfg.sensors.position_noise = {0.002f, 0.002f};
  const int n = 256;
  BatchEnv env(cfg, n, 9, 1);
  double sum = 0, sq = 0;
  int count = 0;
  for (int t = 0; t < 40; ++t) {
    play(env, 1, 9);
    const BatchState& s = env.state();
    for (int i = 0; i < n; ++i)
      for (double d :
           {double(s.sensor.seen[0][i] - s.px[i]), double(s.sensor.seen[1][i] - s.pz[i])}) {
        sum += d, sq += d * d, ++count;
      }
  }
  const double mean = sum / count, sd = std::sqrt(sq / count - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4 * 0.002 / std::sqrt(count));
  EXPECT_NEAR(sd, 0.002, 0.002 * 0.03);  // 20 480 samples: the sd's standard error is 0.5 %
}

TEST(Sensors, DifferenceVelocityOfARollingBall) {
  // a ball rolling freely along x: the velocity from successive (noise-free) camera frames
  // is the mean velocity over the frame interval, which for a ball slowing at a constant
  // rate is the velocity half a step before the frame, v + a dt / 2
  EnvConfig cfg = physics_config(false);
  cfg.sensors.velocity = VelocityEstimate::difference;
  BatchEnv env(cfg, 1, 1, 1);
  const float r = cfg.table.ball_radius;
  place_ball(env, 0, {0.33f, r, 0.09f, -1.5f, 0, 0, 0, 0, 1.5f / r});
  env.step({});  // the first difference spans the placement, whose frame is the spawn's
  for (int t = 0; t < 10; ++t) {
    const float v_before = env.snapshot(0).ball_vel[0];
    env.step({});
    const float v_after = env.snapshot(0).ball_vel[0];
    EXPECT_NEAR(env.state().sensor.seen[2][0], 0.5f * (v_before + v_after), 2e-3f) << t;
  }
}

TEST(Sensors, LostFramesHoldTheLastFrame) {
  EnvConfig cfg = game();
  cfg.sensors.frame_drop = {0.2f, 0.2f};
  const int n = 200;
  BatchEnv env(cfg, n, 13, 1);
  int held = 0, frames = 0;
  for (int t = 0; t < 120; ++t) {
    std::vector<float> seen(n), x(n);
    for (int i = 0; i < n; ++i) seen[i] = env.state().sensor.seen[0][i], x[i] = env.state().px[i];
    play(env, 1, 13);
    const BatchState& s = env.state();
    for (int i = 0; i < n; ++i) {
      // a ball that moved in a step that continued its episode (a new episode's first
      // frame always arrives): its frame arrived (seen = x) or was lost (seen held)
      if (s.episode_step[i] == 0 || s.px[i] == x[i]) continue;
      const bool lost = s.sensor.seen[0][i] == seen[i];
      EXPECT_TRUE(lost || s.sensor.seen[0][i] == s.px[i]);
      held += lost;
      frames += 1;
    }
  }
  ASSERT_GT(frames, 2000);
  const double se = std::sqrt(0.2 * 0.8 / frames);
  EXPECT_NEAR(double(held) / frames, 0.2, 4 * se);
}

TEST(Sensors, ExportAndImportContinueBitIdentically) {
  EnvConfig cfg = game();
  cfg.randomize = RandomizeDesc::real_table();
  cfg.sensors = SensorDesc::camera();
  BatchEnv a(cfg, 33, 4, 2);
  play(a, 170, 4);
  BatchEnv b(cfg, 33, 4, 1);
  b.import_state(a.export_state(), "test");
  EXPECT_EQ(a.state_hash(), b.state_hash());
  for (int i = 0; i < 33; ++i) ASSERT_EQ(lane_bits(a, i), lane_bits(b, i)) << i;
  play(a, 200, 4);
  play(b, 200, 4);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  // an export without the sensors' arrays is refused by a batch that has sensors
  BatchEnv plain(game(), 33, 4, 1);
  EXPECT_THROW(b.import_state(plain.export_state(), "old.ckpt"), std::invalid_argument);
}

TEST(Randomize, SetPhysicsKeepsToTheKeysLimits) {
  BatchEnv env(game(), 4, 1, 1);
  PhysicsValues v = physics_values(env.table());
  env.set_physics(2, v);  // the table's own values
  EXPECT_FLOAT_EQ(env.state().params.wall_e[2], env.table().wall_restitution);
  v[int(RandomParam::wall_restitution)] = 1.5f;
  try {
    env.set_physics(2, v);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("wall_restitution = 1.5 outside its key's [0, 1]"));
  }
  v[int(RandomParam::wall_restitution)] = 0.01f;
  v[int(RandomParam::lateral_speed)] = 0.01f;  // a limit itself, as a float
  EXPECT_NO_THROW(env.set_physics(0, v));
  EXPECT_THROW(env.set_physics(4, v), std::invalid_argument);  // outside the batch
}

TEST(Randomize, ConfigKeysParseAndFailClearly) {
  const EnvConfig c = parse_config(
      R"({"randomize": {"preset": "real_table", "field_friction": [0.2, 0.25]},
          "sensors": {"observation_latency": [1, 3], "position_noise": 0.001}})",
      "r.json");
  EXPECT_TRUE(c.randomize.on[int(RandomParam::figure_friction)]);  // from the preset
  EXPECT_EQ(c.randomize.range[int(RandomParam::field_friction)], (DrawRange{0.2f, 0.25f}));
  EXPECT_EQ(c.sensors.observation_latency, (DrawRange{1, 3}));
  EXPECT_EQ(c.sensors.position_noise, (DrawRange{0.001f, 0.001f}));
  // the written config reads back as the same
  const EnvConfig again = parse_config(config_to_json(c), "again.json");
  EXPECT_EQ(again.randomize.range, c.randomize.range);
  EXPECT_EQ(again.randomize.on, c.randomize.on);
  EXPECT_EQ(again.sensors.observation_latency, c.sensors.observation_latency);
  auto error = [](const char* text) {
    try {
      parse_config(text, "bad.json");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error(R"({"randomize": {"field_friction": [0.3, 0.1]}})"),
              HasSubstr("bad.json: key 'randomize.field_friction' must be a number in [0, 5], "
                        "or [lo, hi] with lo <= hi, or [], got [0.3,0.1]"));
  EXPECT_THAT(error(R"({"randomize": {"wall_restitution": [0.5, 1.2]}})"),
              HasSubstr("randomize.wall_restitution"));
  EXPECT_THAT(error(R"({"randomize": {"ball_mass": [0.02, 0.03]}})"),
              HasSubstr("unknown key 'randomize.ball_mass'"));
  EXPECT_THAT(
      error(R"({"randomize": {"preset": "wild"}})"),
      HasSubstr("randomize.preset: unknown preset \"wild\"; use \"none\" or \"real_table\""));
  EXPECT_THAT(error(R"({"sensors": {"observation_latency": 1.5}})"),
              HasSubstr("key 'sensors.observation_latency' must be an integer in [0, 8]"));
  EXPECT_THAT(error(R"({"sensors": {"action_latency": [0, 9]}})"),
              HasSubstr("sensors.action_latency"));
  EXPECT_THAT(error(R"({"sensors": {"velocity": "kalman"}})"), HasSubstr("exact, difference"));
  EXPECT_THAT(error(R"({"randomize": {"command_scale": "servo"}})"),
              HasSubstr("randomize.command_scale"));
  EXPECT_EQ(c.randomize.command_scale, CommandScale::nominal);  // the default
  const EnvConfig scaled = parse_config(R"({"randomize": {"command_scale": "limit"}})", "s.json");
  EXPECT_EQ(scaled.randomize.command_scale, CommandScale::limit);
  EXPECT_EQ(parse_config(config_to_json(scaled), "again.json").randomize.command_scale,
            CommandScale::limit);
  // a key's limits themselves are accepted (0.1 is above 0.1f's double)
  EXPECT_EQ(
      error(R"({"sensors": {"position_noise": 0.1}, "randomize": {"lateral_speed": [0.01, 100]}})"),
      "no error");
}

// examples/table-real-wide.json (docs/sim-to-real.md, "The actuator model"): every range
// of real_table, half as wide again on each side (1.5 times the width, the same centre).
TEST(Randomize, TheWideExampleSpansEachRealTableRangeOneAndAHalfTimes) {
  const std::string file = std::string(FOOS_SOURCE_DIR) + "/examples/table-real-wide.json";
  const EnvConfig c = load_config(file);
  const RandomizeDesc rt = RandomizeDesc::real_table();
  for (int k = 0; k < kNumRandomParams; ++k) {
    const char* name = random_param_name(RandomParam(k));
    ASSERT_TRUE(rt.on[size_t(k)]) << name;
    ASSERT_TRUE(c.randomize.on[size_t(k)]) << name;
    const DrawRange& a = rt.range[size_t(k)];
    const DrawRange& b = c.randomize.range[size_t(k)];
    const double width = double(a.hi) - a.lo;
    EXPECT_NEAR(double(b.hi) - b.lo, 1.5 * width, 1e-5 * width + 1e-6) << name;
    EXPECT_NEAR(0.5 * (double(b.hi) + b.lo), 0.5 * (double(a.hi) + a.lo), 1e-5 * width) << name;
  }
  EXPECT_EQ(c.randomize.command_scale, CommandScale::nominal);
  EXPECT_EQ(c.table.substeps, 16);
}

}  // namespace
}  // namespace foos::test
