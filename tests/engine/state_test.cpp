// The engine's list of its state (BatchState::visit): export and import of the real
// environments' lanes, and the golden hash that pins the physics of a fixed scenario.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cinttypes>
#include <cstdio>
#include <set>
#include <string>

#include "engine/env.h"
#include "engine/scripted_policy.h"

namespace foos {
namespace {

using ::testing::HasSubstr;

void play(BatchEnv& env, int steps, uint64_t seed) {
  for (int t = 0; t < steps; ++t) {
    apply_scripted(ScriptedKind::random, Role::striker, env, seed);
    apply_scripted(ScriptedKind::tracker, Role::goalkeeper, env, seed);
    env.step({});
  }
}

EnvConfig game() {
  EnvConfig cfg;
  cfg.task = Task::game;
  return cfg;
}

TEST(State, VisitListsEveryArrayOnceWithItsName) {
  BatchEnv env(game(), 3, 1, 1);
  std::set<std::string> names;
  int n = 0;
  BatchState::visit(env.state(), [&](const char* name, const auto& a) {
    names.insert(name);
    ++n;
    EXPECT_EQ(a.size(), env.state().padded) << name;
  });
  EXPECT_EQ(n, BatchState::kFields + kNumRoles * RodState::kFields);
  EXPECT_EQ(names.size(), size_t(n));  // unique
  EXPECT_TRUE(names.count("rod.striker.lateral_vel") && names.count("rod.goalkeeper.cmd_angular"));
  // the export has the real environments only: padding depends on the CPU's chunk width
  for (const StateField& f : env.export_state())
    std::visit([&](const auto& v) { EXPECT_EQ(v.size(), 3u) << f.name; }, f.lanes);
}

TEST(State, ImportOfAnExportContinuesBitIdentically) {
  for (int envs : {5, 100}) {
    BatchEnv a(game(), envs, 9, 2);
    play(a, 150, 9);
    BatchEnv b(game(), envs, 9, 1);
    EXPECT_NE(a.state_hash(), b.state_hash());
    b.import_state(a.export_state(), "test");
    EXPECT_EQ(a.state_hash(), b.state_hash());
    play(a, 200, 9);
    play(b, 200, 9);
    EXPECT_EQ(a.state_hash(), b.state_hash()) << envs << " environments";
    // every field, not only the hash
    const auto x = a.export_state(), y = b.export_state();
    ASSERT_EQ(x.size(), y.size());
    for (size_t k = 0; k < x.size(); ++k) EXPECT_TRUE(x[k].lanes == y[k].lanes) << x[k].name;
  }
}

TEST(State, BadImportsNameTheFieldAndChangeNothing) {
  BatchEnv env(game(), 4, 1, 1);
  const uint64_t before = env.state_hash();
  auto fields = env.export_state();
  auto missing = fields;
  missing.erase(missing.begin() + 3);  // "vx"
  try {
    env.import_state(missing, "run/ckpt");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("run/ckpt: the batch state has no field 'vx'"));
  }
  auto short_lanes = fields;
  std::get<std::vector<float>>(short_lanes[0].lanes).resize(2);
  try {
    env.import_state(short_lanes, "run/ckpt");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("field 'px' has 2 lanes, expected 4"));
  }
  auto wrong_type = fields;
  wrong_type[0].lanes = std::vector<int32_t>(4, 0);
  EXPECT_THROW(env.import_state(wrong_type, "run/ckpt"), std::invalid_argument);
  EXPECT_EQ(env.state_hash(), before);
  // more lanes than environments (states written with the padding) are accepted
  auto padded = fields;
  for (StateField& f : padded) std::visit([](auto& v) { v.resize(v.size() + 12); }, f.lanes);
  env.import_state(padded, "old state");
  EXPECT_EQ(env.state_hash(), before);
}

// The golden hash (Box2D's test/test_determinism.c does the same): a fixed scenario's final
// state, hashed over every field of every environment, pinned. It fails on any change to the
// simulated numbers: the physics, the spawns, the rewards' potential, the random streams.
// When such a change is intended, update kGolden in the same commit and say why there. The
// bits depend on the compiler's floating-point contraction (FMA), so the hash is pinned for
// the project's build (clang, -march=native with FMA) and this test skips elsewhere.
TEST(State, GoldenHashOfAFixedScenario) {
  BatchEnv env(game(), 96, 2026, 2);
  play(env, 1200, 2026);  // 20 s: several episodes in every environment
  const uint64_t hash = env.state_hash();
  std::printf("state hash after the golden scenario: 0x%016" PRIx64 "\n", hash);
#if defined(__clang__) && defined(__FMA__)
  // 2026-12-17: the rods' possession times joined the state, and the goalkeeper's spawn line
  // spans its reach (0.128 m, was 0.25 m). With the old line and the possession arrays left
  // out of the hash, the scenario still gives the hash before, 0xb5e6598f8f46eb9f.
  constexpr uint64_t kGolden = 0x3e63c01855696448ull;
  EXPECT_EQ(hash, kGolden) << "the simulation's numbers changed; if that is intended, pin the "
                              "new hash in tests/engine/state_test.cpp and say why in the commit";
#else
  GTEST_SKIP() << "the golden hash is pinned for clang with FMA only (this build: other)";
#endif
}

}  // namespace
}  // namespace foos
