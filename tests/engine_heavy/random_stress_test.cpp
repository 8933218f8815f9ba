// 10^7 random-action steps of the game: no NaN anywhere, and the ball never leaves the
// table volume except through the goal mouth. Labelled heavy (skipped under sanitizers).
#include <gtest/gtest.h>

#include <cmath>

#include "engine/env.h"
#include "engine/scripted_policy.h"

namespace foos {
namespace {

TEST(Stress, TenMillionRandomStepsStayFiniteAndInsideTheTable) {
  EnvConfig cfg;
  cfg.task = Task::game;
  const int E = 4096, steps = 2442;  // 4096 * 2442 = 1.0002e7 environment steps
  BatchEnv env(cfg, E, 2024, 2);
  const TableDesc& t = env.table();
  const float tol = 0.003f;  // contact tolerance
  std::vector<float> obs(size_t(E) * env.obs_dim(Role::striker)), rew(E);
  std::vector<uint8_t> ev(E);
  std::vector<EnvSnapshot> finals(E);
  StepOutputs o;
  o.obs[int(Role::striker)] = obs.data();
  o.reward[int(Role::striker)] = rew.data();
  o.events = ev.data();
  o.final_snapshots = finals.data();
  long goals = 0;
  for (int k = 0; k < steps; ++k) {
    apply_scripted(ScriptedKind::random, Role::striker, env, 5);
    apply_scripted(ScriptedKind::random, Role::goalkeeper, env, 5);
    env.step(o);
    const BatchState& s = env.state();
    for (int i = 0; i < E; ++i) {
      ASSERT_TRUE(std::isfinite(rew[i]));
      // state after the step (or the terminal state for ended episodes)
      bool ended = ev[i] & (kEventGoal | kEventBehindStriker | kEventStopped | kEventTimeout);
      float x = ended ? finals[i].ball_pos[0] : s.px[i];
      float y = ended ? finals[i].ball_pos[1] : s.py[i];
      float z = ended ? finals[i].ball_pos[2] : s.pz[i];
      ASSERT_TRUE(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))
          << "env " << i << " step " << k;
      ASSERT_GE(y, t.ball_radius - tol) << "below the field: env " << i << " step " << k;
      ASSERT_LE(y, t.wall_height - t.ball_radius + tol);
      ASSERT_LE(std::fabs(z), t.half_width() - t.ball_radius + tol)
          << "through a side wall: env " << i;
      if (x < t.ball_radius - tol) {
        // only inside the mouth
        ASSERT_LT(std::fabs(z), 0.5f * t.goal_width + tol)
            << "through the end wall: env " << i << " step " << k;
        ASSERT_LT(y, t.goal_height + tol);
      }
      goals += (ev[i] & kEventGoal) != 0;
    }
    for (size_t j = 0; j < obs.size(); j += 97) ASSERT_TRUE(std::isfinite(obs[j]));
  }
  EXPECT_GT(goals, 100);
}

}  // namespace
}  // namespace foos
