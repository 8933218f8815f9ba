// The Embree check of the physics: along recorded episodes the ball never overlaps the
// table's contact surfaces or a figure mesh by more than the contact tolerance.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/scripted_policy.h"
#include "view/clearance.h"
#include "view/replay.h"

namespace foos {
namespace {

// Penetration the solver may leave: contact_slop plus what one sub-step at shot speed can
// carry into a surface before its contact pushes back (a few mm, the tolerance of the brief).
constexpr float kTolerance = 0.003f;  // m

TEST(PhysicsCheck, BallNeverOverlapsFiguresOrWallsInRecordedEpisodes) {
  for (const char* keeper : {"tracker", "random"}) {
    EnvConfig cfg;
    cfg.task = Task::game;
    BatchEnv env(cfg, 16, 5, 1);
    env.reset(nullptr, nullptr);
    std::vector<int> ids;
    for (int i = 0; i < 16; ++i) ids.push_back(i);
    ReplayRecorder rec(env, ids, 0, "random", keeper, 5);
    std::vector<EnvSnapshot> finals(16);
    StepOutputs out;
    out.final_snapshots = finals.data();
    rec.record(env);
    for (int t = 0; t < 300; ++t) {
      apply_scripted(ScriptedKind::random, Role::striker, env, 5);
      apply_scripted(scripted_kind_from_name(keeper), Role::goalkeeper, env, 5);
      env.step(out);
      rec.record(env, finals.data());
    }
    ClearanceChecker check(cfg);
    float min_table = 1e9f, min_figure = 1e9f;
    long states = 0, touching = 0;
    for (const ReplayTrack& tr : rec.replay().tracks) {
      for (const EnvSnapshot& s : tr.steps) {
        // Past the goal line inside the mouth the ball has left the table (a goal).
        if (s.ball_pos[0] < 0) continue;
        const Clearance c = check.measure(s);
        ASSERT_GT(c.table, -kTolerance)
            << keeper << ": ball overlaps a wall/field by " << -c.table << " m at ("
            << s.ball_pos[0] << ", " << s.ball_pos[1] << ", " << s.ball_pos[2] << ")";
        ASSERT_GT(c.figure, -kTolerance)
            << keeper << ": ball overlaps a figure by " << -c.figure << " m";
        min_table = std::min(min_table, c.table);
        min_figure = std::min(min_figure, c.figure);
        touching += c.figure < 0.002f;
        ++states;
      }
    }
    // The check must have looked at real contacts: the ball lies on the field, and figures
    // touched it at some point.
    EXPECT_GT(states, 4000);
    EXPECT_LT(min_table, 0.001f);
    EXPECT_LT(min_figure, 0.005f);
    EXPECT_GT(touching, 0);
  }
}

TEST(PhysicsCheck, ClearanceMatchesHandComputedDistances) {
  EnvConfig cfg;
  ClearanceChecker check(cfg);
  EnvSnapshot s{};
  const float r = cfg.table.ball_radius;
  s.rod_angle[0] = s.rod_angle[1] = 1.5707963f;  // figures horizontal at rod height
  s.ball_pos[0] = 0.6f, s.ball_pos[1] = r + 0.01f, s.ball_pos[2] = 0.1f;
  EXPECT_NEAR(check.measure(s).table, 0.01f, 1e-5f);    // above the field
  s.ball_pos[2] = cfg.table.half_width() - r + 0.002f;  // 2 mm into the side wall
  EXPECT_NEAR(check.measure(s).table, -0.002f, 1e-5f);
  // Upright striker figure at z = 0: the ball 5 mm in front of the capsule surface.
  s.rod_angle[1] = 0;
  s.ball_pos[0] = cfg.table.striker.x - cfg.table.figure_radius - r - 0.005f;
  s.ball_pos[1] = cfg.table.rod_height - 0.04f;
  s.ball_pos[2] = 0;
  // The inscribed mesh is at most the tessellation's sagitta further away (r (1 - cos(pi/16))).
  const float f = check.measure(s).figure;
  EXPECT_GE(f, 0.005f - 1e-5f);
  EXPECT_LE(f, 0.005f + cfg.table.figure_radius * (1 - std::cos(float(M_PI) / 16)) + 1e-5f);
}

}  // namespace
}  // namespace foos
