// The batch API: determinism across batch sizes and threads, the SIMD kernels against their
// scalar reference, rewards against hand-computed values, observation encodings, errors.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <type_traits>

#include "engine/env.h"
#include "engine/scripted_policy.h"
#include "engine/step_params.h"
#include "kernels/physics.h"
#include "kernels/transpose.h"
#include "tests/engine/physics_util.h"

namespace foos::test {
namespace {

// The bits of every array of the batch state (BatchState::visit) for environment i: a new
// array joins the comparison without an edit here.
using EnvBits = std::vector<uint32_t>;
EnvBits env_bits(const BatchEnv& env, int i) {
  EnvBits bits;
  BatchState::visit(env.state(), [&](const char*, const auto& a) {
    uint32_t b;
    static_assert(sizeof(a[i]) == sizeof b);
    std::memcpy(&b, &a[i], sizeof b);
    bits.push_back(b);
  });
  return bits;
}

// Runs the first `track` environments of a batch of `envs` for `steps` steps of the game
// with the random scripted policy on both rods; returns their states step by step.
std::vector<EnvBits> trajectory(int envs, int threads, int track, int steps, uint64_t seed) {
  EnvConfig cfg;
  cfg.task = Task::game;
  BatchEnv env(cfg, envs, seed, threads);
  std::vector<EnvBits> out;
  std::vector<EnvSnapshot> finals(envs);
  StepOutputs o;
  o.final_snapshots = finals.data();
  for (int t = 0; t < steps; ++t) {
    apply_scripted(ScriptedKind::random, Role::striker, env, seed);
    apply_scripted(ScriptedKind::tracker, Role::goalkeeper, env, seed);
    env.step(o);
    for (int i = 0; i < track; ++i) out.push_back(env_bits(env, i));
  }
  return out;
}

bool same_bits(const EnvBits& a, const EnvBits& b) {
  return a == b;
}

TEST(Batch, TrajectoriesAreBitIdenticalAcrossBatchSizesAndThreads) {
  const int steps = 200;
  auto one = trajectory(1, 1, 1, steps, 42);
  for (auto [envs, threads] : {std::pair{7, 1}, {7, 2}, {4096, 1}, {4096, 2}}) {
    auto other = trajectory(envs, threads, 1, steps, 42);
    for (int t = 0; t < steps; ++t)
      ASSERT_TRUE(same_bits(one[t], other[t])) << "env 0 differs at step " << t << " with " << envs
                                               << " envs, " << threads << " threads";
  }
  // and environment 5 of 7 is the same in a batch of 4096 (a different position in a chunk's
  // neighbourhood: its chunk-mates are padding in one case, real environments in the other)
  auto seven = trajectory(7, 1, 7, steps, 42);
  auto big = trajectory(4096, 2, 7, steps, 42);
  for (int t = 0; t < steps; ++t)
    ASSERT_TRUE(same_bits(seven[t * 7 + 5], big[t * 7 + 5])) << "step " << t;
  // a different seed gives a different trajectory
  auto seed2 = trajectory(1, 1, 1, steps, 43);
  bool differs = false;
  for (int t = 0; t < steps; ++t) differs |= !same_bits(one[t], seed2[t]);
  EXPECT_TRUE(differs);
}

// Random lane states for the kernel tests. `cluster` < 0 mixes lanes near the striker, near
// the goalkeeper and near the goal mouth within the chunk; 0, 1 or 2 puts every lane of the
// chunk in one of those regions (so whole chunks skip the far rod's contacts).
struct LaneStates {
  float ball[9][lanes::kLanes];
  float rod[kernels::kRods][6][lanes::kLanes];

  LaneStates(const TableDesc& t, std::mt19937& rng, int cluster, float spread = 0.06f) {
    std::uniform_real_distribution<float> u(-1, 1);
    for (int l = 0; l < lanes::kLanes; ++l) {
      int which = cluster >= 0 ? cluster : l % 3;
      float x = which == 0   ? t.striker.x + spread * u(rng)
                : which == 1 ? t.goalkeeper.x + spread * u(rng)
                             : 0.03f + 0.03f * u(rng);
      ball[0][l] = x;
      ball[1][l] = t.ball_radius + 0.01f * std::fabs(u(rng));
      ball[2][l] = 0.3f * u(rng);
      for (int k = 3; k < 6; ++k) ball[k][l] = 6.0f * u(rng);
      for (int k = 6; k < 9; ++k) ball[k][l] = 100.0f * u(rng);
      for (int r = 0; r < kernels::kRods; ++r) {
        rod[r][0][l] = t.rod(Role(r)).travel * u(rng);
        rod[r][1][l] = 3.1f * u(rng);
        rod[r][2][l] = 3.0f * u(rng);
        rod[r][3][l] = 100.0f * u(rng);
        rod[r][4][l] = u(rng);
        rod[r][5][l] = u(rng);
      }
    }
  }

  template <class F>
  void load(int l, kernels::BallLanes<F>& b, kernels::RodLanes<F>* rods) const {
    F* bf[9] = {&b.px, &b.py, &b.pz, &b.vx, &b.vy, &b.vz, &b.wx, &b.wy, &b.wz};
    for (int k = 0; k < 9; ++k) *bf[k] = get<F>(ball[k], l);
    for (int r = 0; r < kernels::kRods; ++r)
      rods[r] = {get<F>(rod[r][0], l), get<F>(rod[r][1], l), get<F>(rod[r][2], l),
                 get<F>(rod[r][3], l), get<F>(rod[r][4], l), get<F>(rod[r][5], l),
                 lanes::splat<F>(0)};
  }

 private:
  template <class F>
  static F get(const float* v, int l) {
    if constexpr (std::is_same_v<F, float>)
      return v[l];
    else
      return lanes::load(v);
  }
};

template <class F>
std::array<F*, 9> ball_fields(kernels::BallLanes<F>& b) {
  return {&b.px, &b.py, &b.pz, &b.vx, &b.vy, &b.vz, &b.wx, &b.wy, &b.wz};
}

// The SIMD path (kLanes environments per instruction) against the scalar reference
// (the same kernels instantiated with float), on random states near the figures.
TEST(Kernels, SimdSubstepMatchesScalarReference) {
  using namespace foos::kernels;
  using lanes::FloatW;
  using lanes::kLanes;
  EnvConfig cfg;
  StepParams p = make_step_params(cfg);
  std::mt19937 rng(5);
  int compared = 0, touching = 0;
  for (int trial = 0; trial < 200; ++trial) {
    LaneStates st(cfg.table, rng, -1);
    BallLanes<FloatW> bw;
    RodLanes<FloatW> rw[kRods];
    st.load(0, bw, rw);
    for (int k = 0; k < 4; ++k) substep(p, bw, rw);
    auto bf = ball_fields(bw);
    for (int l = 0; l < kLanes; ++l) {
      BallLanes<float> bs;
      RodLanes<float> rs[kRods];
      st.load(l, bs, rs);
      for (int k = 0; k < 4; ++k) substep(p, bs, rs);
      auto sf = ball_fields(bs);
      for (int k = 0; k < 9; ++k) {
        float ref = *sf[k], simd = (*bf[k])[l];
        float tol = k < 3 ? 1e-5f : k < 6 ? 1e-3f : 0.05f;
        ASSERT_NEAR(simd, ref, tol * (1 + std::fabs(ref)))
            << "trial " << trial << " lane " << l << " field " << k;
      }
      for (int r = 0; r < kRods; ++r) {
        ASSERT_NEAR(rw[r].lat[l], rs[r].lat, 1e-6f);
        ASSERT_NEAR(rw[r].ang[l], rs[r].ang, 1e-5f);
        ASSERT_EQ(rw[r].contact[l], rs[r].contact);
        touching += rs[r].contact > 0;
      }
      ++compared;
    }
  }
  EXPECT_EQ(compared, 200 * kLanes);
  EXPECT_GT(touching, 100) << "the states should exercise figure contacts";
}

// Skipping contacts that cannot act is exact: the solve with skipping leaves the same bits
// as visiting every contact in every lane, for one and for several solver iterations, on
// mixed chunks and on chunks whose lanes all sit near one rod (where whole rods and walls
// are skipped), at slow and at full rod speeds.
TEST(Kernels, SkippingIdleContactsIsExact) {
  using namespace foos::kernels;
  using lanes::FloatW;
  using lanes::kLanes;
  EnvConfig cfg;
  std::mt19937 rng(11);
  int compared = 0, touching = 0;
  for (int iterations : {1, 3}) {
    StepParams on = make_step_params(cfg);
    on.iterations = iterations;
    StepParams off = on;
    off.cull_contacts = false;
    for (int trial = 0; trial < 400; ++trial) {
      int cluster = trial % 4 - 1;  // mixed, striker, goalkeeper, mouth
      LaneStates st(cfg.table, rng, cluster, trial % 8 < 4 ? 0.06f : 0.2f);
      if (trial % 2)  // slow rods too, where the reach of a figure is short
        for (auto& r : st.rod)
          for (int l = 0; l < kLanes; ++l) r[1][l] *= 0.01f, r[3][l] *= 0.01f;
      BallLanes<FloatW> ba, bb;
      RodLanes<FloatW> ra[kRods], rb[kRods];
      st.load(0, ba, ra);
      st.load(0, bb, rb);
      for (int k = 0; k < 6; ++k) {
        substep(on, ba, ra);
        substep(off, bb, rb);
      }
      auto fa = ball_fields(ba), fb = ball_fields(bb);
      for (int k = 0; k < 9; ++k)
        ASSERT_EQ(std::memcmp(fa[k], fb[k], sizeof(FloatW)), 0)
            << "iterations " << iterations << " trial " << trial << " field " << k;
      for (int r = 0; r < kRods; ++r) {
        ASSERT_EQ(std::memcmp(&ra[r].contact, &rb[r].contact, sizeof(FloatW)), 0);
        for (int l = 0; l < kLanes; ++l) touching += ra[r].contact[l] > 0;
      }
      ++compared;
    }
  }
  EXPECT_EQ(compared, 800);
  EXPECT_GT(touching, 500) << "the states should exercise figure contacts";

  // Figures close together (a table may set them 36 mm apart): a ball pushed out of one
  // figure's overlap flies at the next one within the same sub-step, so solving only the
  // nearest figure would miss the second contact.
  EnvConfig close;
  close.table.striker.figure_offsets = {0.0f, 0.036f};
  validate(close, "close figures");
  std::uniform_real_distribution<float> u(0, 1);
  int pushed = 0;
  for (int trial = 0; trial < 50; ++trial) {
    StepParams on = make_step_params(close), off = on;
    off.cull_contacts = false;
    const TableDesc& t = close.table;
    LaneStates st(t, rng, 0);
    for (int l = 0; l < kLanes; ++l) {  // resting ball inside figure 0, rods at rest
      st.ball[0][l] = t.striker.x + 0.002f * (u(rng) - 0.5f);  // rods at rest, no command
      st.ball[1][l] = 0.04f + 0.002f * u(rng);
      // 1 to 4.5 mm clear of figure 1 (36 mm away; figure_radius + r = 28.5 mm), deep in figure 0
      st.ball[2][l] = 0.003f + 0.0035f * u(rng);
      for (int k = 3; k < 9; ++k) st.ball[k][l] = 0.01f * (u(rng) - 0.5f);
      for (int r = 0; r < kRods; ++r)
        for (int k = 0; k < 6; ++k) st.rod[r][k][l] = 0.0f;
    }
    BallLanes<FloatW> ba, bb;
    RodLanes<FloatW> ra[kRods], rb[kRods];
    st.load(0, ba, ra);
    st.load(0, bb, rb);
    substep(on, ba, ra);
    substep(off, bb, rb);
    auto fa = ball_fields(ba), fb = ball_fields(bb);
    for (int k = 0; k < 9; ++k)
      ASSERT_EQ(std::memcmp(fa[k], fb[k], sizeof(FloatW)), 0) << "close figures, field " << k;
    for (int l = 0; l < kLanes; ++l) pushed += std::fabs(bb.vz[l]) > 1.0f;
  }
  EXPECT_GT(pushed, 100) << "the states should push the ball out fast towards the next figure";
}

TEST(Kernels, SinCosMatchesLibm) {
  for (int i = -1000; i <= 1000; ++i) {
    float x = 3.14159265f * float(i) / 1000.0f, s, c;
    lanes::vsincos(x, s, c);
    ASSERT_NEAR(s, std::sin(x), 3e-7f) << x;
    ASSERT_NEAR(c, std::cos(x), 3e-7f) << x;
  }
}

// Hand-computed rewards (paper eqs. 1 to 8) for a ball rolling freely between the rods.
float hand_psi_striker(float x, float z) {
  float X = 2.0f * x / 0.3845f - 1.0f, Z = z / 0.34f;
  float psi_x = -0.5f * X + 0.5f;
  float psi_z = std::min(-1.36f * std::fabs(Z) + 1.36f, 1.0f);
  return (psi_x + psi_z) / 2.0f;
}

TEST(Rewards, ShapingEqualsHandComputedValues) {
  for (Task task : {Task::striker, Task::game}) {
    EnvConfig cfg = physics_config(task == Task::game);
    cfg.task = task;
    BatchEnv env(cfg, 1, 3);
    place_ball(env, 0, {0.25f, cfg.table.ball_radius, 0.2f, -0.5f, 0, -0.3f, 0, 0, 0});
    // the stored potential must be that of the placed state
    float x0 = 0.25f, z0 = 0.2f;
    auto psi = [&](float x, float z) {
      float ps = hand_psi_striker(x, z);
      float pk = 0.5f * (2.0f * x / 0.3845f - 1.0f) + 0.5f;
      return task == Task::striker ? ps : (ps - pk) / 2.0f;
    };
    env.mutable_state().potential[0] = psi(x0, z0);
    float rew[2][1];
    StepOutputs o;
    o.reward[0] = rew[0];
    o.reward[1] = rew[1];
    for (int k = 0; k < 5; ++k) {
      EnvSnapshot before = env.snapshot(0);
      env.step(o);
      EnvSnapshot after = env.snapshot(0);
      float expected = 0.99f * psi(after.ball_pos[0], after.ball_pos[2]) -
                       psi(before.ball_pos[0], before.ball_pos[2]);
      EXPECT_NEAR(rew[int(Role::striker)][0], expected, 1e-6f) << task_name(task) << " step " << k;
      EXPECT_EQ(rew[int(Role::goalkeeper)][0], -rew[int(Role::striker)][0]);
    }
  }
}

TEST(Rewards, GoalAndBehindStrikerAndExactZeroSum) {
  EnvConfig cfg;
  cfg.task = Task::game;
  const int E = 256;
  BatchEnv env(cfg, E, 9);
  std::vector<float> rs(E), rg(E);
  std::vector<uint8_t> ev(E);
  StepOutputs o;
  o.reward[int(Role::striker)] = rs.data();
  o.reward[int(Role::goalkeeper)] = rg.data();
  o.events = ev.data();
  int goals = 0, behind = 0;
  for (int t = 0; t < 600; ++t) {
    apply_scripted(ScriptedKind::tracker, Role::striker, env, 1);
    apply_scripted(ScriptedKind::random, Role::goalkeeper, env, 1);
    env.step(o);
    for (int i = 0; i < E; ++i) {
      ASSERT_EQ(rg[i], -rs[i]);
      if (ev[i] & kEventGoal) {
        ASSERT_EQ(rs[i], 1.0f);
        ++goals;
      }
      if (ev[i] & kEventBehindStriker) {
        ASSERT_FLOAT_EQ(rs[i], -0.1f);
        ++behind;
      }
    }
  }
  EXPECT_GT(goals, 10);
  EXPECT_GT(behind, 10);
}

// The default table in `task` with the observation channels `channels`, in that order.
EnvConfig with_channels(Task task, std::vector<Channel> channels) {
  EnvConfig cfg;
  cfg.task = task;
  cfg.channels = std::move(channels);
  return cfg;
}

TEST(Observations, StayWithinTheirEncodings) {
  for (Task task : {Task::striker, Task::game}) {
    const EnvConfig cfg =
        with_channels(task, {Channel::own_rod, Channel::player_positions, Channel::ball,
                             Channel::contact, Channel::in_range, Channel::opponent});
    const int E = 128;
    BatchEnv env(cfg, E, 4);
    ASSERT_EQ(env.obs_dim(Role::striker), 4 + 3 + 4 + 1 + 1 + 4);
    ASSERT_EQ(env.obs_dim(Role::goalkeeper), 4 + 1 + 4 + 1 + 1 + 4);
    std::vector<float> obs[2], fin[2];
    StepOutputs o;
    for (int r = 0; r < 2; ++r) {
      obs[r].resize(size_t(E) * env.obs_dim(Role(r)));
      fin[r].resize(obs[r].size());
      o.obs[r] = obs[r].data();
      o.final_obs[r] = fin[r].data();
    }
    int contacts = 0, in_range = 0;
    for (int t = 0; t < 600; ++t) {
      apply_scripted(ScriptedKind::random, Role::striker, env, 2);
      apply_scripted(ScriptedKind::random, Role::goalkeeper, env, 2);
      env.step(o);
      for (int r = 0; r < 2; ++r) {
        int d = env.obs_dim(Role(r));
        int nfig = r == 1 ? 3 : 1;
        for (int i = 0; i < E; ++i) {
          const float* row = &obs[r][size_t(i) * d];
          const int ball_x = 4 + nfig;
          for (int k = 0; k < d; ++k) {
            ASSERT_TRUE(std::isfinite(row[k]));
            if (k == ball_x) continue;
            ASSERT_LE(std::fabs(row[k]), 1.0f + 1e-6f) << "role " << r << " feature " << k;
          }
          // ball X is linear in x (goal line -1, striker rod +1): between the goal line and
          // the behind-striker line while the episode runs
          const TableDesc& tb = env.table();
          ASSERT_GE(row[ball_x], -1.0f - 2 * tb.ball_radius / tb.striker.x);
          ASSERT_LE(row[ball_x], 1.0f + 2 * tb.behind_margin / tb.striker.x + 1e-6f);
          int binary = 4 + nfig + 4;
          ASSERT_TRUE(row[binary] == 0.0f || row[binary] == 1.0f);
          ASSERT_TRUE(row[binary + 1] == 0.0f || row[binary + 1] == 1.0f);
          contacts += row[binary] > 0;
          in_range += row[binary + 1] > 0;
        }
      }
    }
    EXPECT_GT(contacts, 0);
    EXPECT_GT(in_range, 0);
  }
}

// The chunk writer (features lane-parallel, then transposed) equals the row writer bit for
// bit, for every channel, both roles and both tasks, in a batch whose last chunk is partial;
// and it writes nothing past the last environment's row.
TEST(Observations, ChunkWriterEqualsRowWriter) {
  for (Task task : {Task::striker, Task::game}) {
    const EnvConfig cfg =
        with_channels(task, {Channel::ball, Channel::in_range, Channel::own_rod, Channel::opponent,
                             Channel::player_positions, Channel::motors, Channel::contact});
    const int E = 2 * lanes::kLanes + 5;
    BatchEnv env(cfg, E, 8);
    std::vector<float> obs[2];
    StepOutputs o;
    const float kCanary = -12345.0f;
    for (int r = 0; r < 2; ++r) {
      obs[r].assign(size_t(E + 1) * env.obs_dim(Role(r)), kCanary);
      o.obs[r] = obs[r].data();
    }
    std::vector<float> row(32);
    for (int t = 0; t < 300; ++t) {
      apply_scripted(ScriptedKind::random, Role::striker, env, 3);
      apply_scripted(ScriptedKind::tracker, Role::goalkeeper, env, 3);
      env.step(o);
      for (int r = 0; r < 2; ++r) {
        const int d = env.obs_dim(Role(r));
        for (int i = 0; i < E; ++i) {
          env.write_observation_row(Role(r), i, row.data());
          ASSERT_EQ(std::memcmp(row.data(), &obs[r][size_t(i) * d], sizeof(float) * d), 0)
              << "role " << r << " env " << i << " step " << t;
        }
        for (int k = 0; k < d; ++k) ASSERT_EQ(obs[r][size_t(E) * d + k], kCanary);
      }
    }
  }
}

// The in-register transpose of feature tiles into rows against its element-by-element
// reference, for every width an observation can have and every partial chunk.
TEST(Kernels, TileToRowsMatchesReference) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> tile(32 * lanes::kLanes);
  for (float& v : tile) v = u(rng);
  for (int dim = 1; dim <= 32; ++dim)
    for (int rows = 1; rows <= lanes::kLanes; ++rows) {
      std::vector<float> fast(size_t(lanes::kLanes + 1) * dim, 7.0f), ref = fast;
      kernels::tile_to_rows<lanes::kLanes>(tile.data(), dim, rows, fast.data());
      kernels::tile_to_rows_reference<lanes::kLanes>(tile.data(), dim, rows, ref.data());
      ASSERT_EQ(fast, ref) << "dim " << dim << " rows " << rows;
      for (size_t j = size_t(rows) * dim; j < fast.size(); ++j)
        ASSERT_EQ(fast[j], 7.0f) << "wrote past the last row";
    }
}

TEST(Observations, FinalObservationIsTheTerminalState) {
  EnvConfig cfg = physics_config(false);
  BatchEnv env(cfg, 1, 1);
  place_ball(env, 0, {0.1f, cfg.table.ball_radius, 0.0f, -4.0f, 0, 0});
  int d = env.obs_dim(Role::striker);
  std::vector<float> obs(d), fin(d, 99.0f);
  uint8_t term = 0;
  StepOutputs o;
  o.obs[1] = obs.data();
  o.final_obs[1] = fin.data();
  o.terminated = &term;
  for (int k = 0; k < 10 && !term; ++k) env.step(o);
  ASSERT_TRUE(term);
  // ball channel: the final observation has the ball past the goal line (X < -1), the new
  // episode's first observation has it on the striker's spawn line
  int ball = 4 + 3;
  EXPECT_LT(fin[ball], -1.0f);
  EXPECT_GT(obs[ball], 0.5f);
}

TEST(Errors, BadActionsFailClearly) {
  EnvConfig cfg;
  BatchEnv env(cfg, 4, 1);
  std::vector<int32_t> bins(8, 5);
  bins[5] = 11;
  try {
    env.set_actions_discrete(Role::striker, 0, 4, bins.data());
    FAIL() << "out-of-range bin accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("environment 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("angular"), std::string::npos) << e.what();
  }
  std::vector<float> cmd(8, 0.0f);
  cmd[2] = std::nanf("");
  EXPECT_THROW(env.set_commands(Role::goalkeeper, 0, 4, cmd.data()), std::invalid_argument);
  cmd[2] = INFINITY;
  EXPECT_THROW(env.set_commands(Role::goalkeeper, 0, 4, cmd.data()), std::invalid_argument);
  EXPECT_THROW(env.set_actions_continuous(Role::striker, 0, 4, cmd.data()),
               std::invalid_argument);  // wrong space
  EXPECT_THROW(env.set_commands(Role::striker, 2, 4, cmd.data()),
               std::invalid_argument);  // past the end
  // continuous commands are clipped, not rejected
  EnvConfig ccfg;
  ccfg.action_space = ActionSpace::continuous;
  BatchEnv cenv(ccfg, 1, 1);
  float big[2] = {7.0f, -3.0f};
  cenv.set_actions_continuous(Role::striker, 0, 1, big);
  EXPECT_EQ(cenv.snapshot(0).command[1][0], 1.0f);
  EXPECT_EQ(cenv.snapshot(0).command[1][1], -1.0f);
}

void expect_config_error(const std::string& json, const std::string& needle) {
  try {
    parse_config(json, "bad.json");
    FAIL() << "accepted: " << json;
  } catch (const ConfigError& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("bad.json"), std::string::npos) << m;
    EXPECT_NE(m.find(needle), std::string::npos) << m;
  }
}

TEST(Errors, BadConfigsNameTheKey) {
  expect_config_error(R"({"ball": {"radius": -0.01}})", "ball.radius");
  expect_config_error(R"({"ball": {"radiuss": 0.01}})", "ball.radiuss");
  expect_config_error(R"({"bal": {}})", "bal");
  expect_config_error(R"({"materials": {"wall_restitution": "high"}})",
                      "materials.wall_restitution");
  expect_config_error(R"({"rods": {"striker": {"travel": 0.3}}})", "rods.striker.figures");
  expect_config_error(R"({"simulation": {"substeps": 2.5}})", "simulation.substeps");
  expect_config_error(R"({"task": {"mode": "league"}})", "task.mode");
  expect_config_error(R"({"observation": {"channels": ["ball", "colour"]}})",
                      "observation.channels[1]");
  expect_config_error(R"({"geometry": {"goal_width": 0.9}})", "geometry.goal_width");
  expect_config_error("{not json", "not valid JSON");
  // the defaults round-trip through their JSON form
  EnvConfig d;
  EnvConfig back = parse_config(config_to_json(d), "dump");
  EXPECT_EQ(config_to_json(back), config_to_json(d));
  // and a valid override takes effect
  EXPECT_EQ(parse_config(R"({"simulation": {"substeps": 12}})", "ok").table.substeps, 12);
}

}  // namespace
}  // namespace foos::test
