// Replays: round trip, damaged files, and bit-for-bit re-simulation through the engine.
#include <gtest/gtest.h>

#include "tests/view/tmp_path.h"

#include <filesystem>
#include <fstream>

#include "engine/scripted_policy.h"
#include "view/replay.h"

namespace foos {
namespace {

using test::tmp_path;

// Tracker against tracker in the game task, envs 1 and 3 of 8 recorded for `steps` steps.
Replay record(int steps, EnvConfig cfg = {}) {
  cfg.task = Task::game;
  BatchEnv env(cfg, 8, 42, 1);
  env.reset(nullptr, nullptr);
  ReplayRecorder rec(env, {1, 3}, 0, "tracker", "random", 42);
  std::vector<EnvSnapshot> finals(8);
  StepOutputs out;
  out.final_snapshots = finals.data();
  rec.record(env);
  for (int t = 0; t < steps; ++t) {
    apply_scripted(ScriptedKind::tracker, Role::striker, env, 42);
    apply_scripted(ScriptedKind::random, Role::goalkeeper, env, 42);
    env.step(out);
    rec.record(env, finals.data());
  }
  return rec.take();
}

TEST(Replay, RoundTripKeepsEveryField) {
  const Replay r = record(200);
  ASSERT_EQ(r.tracks.size(), 2u);
  EXPECT_GE(r.tracks[0].steps.size(), 201u);
  const auto bytes = serialize_replay(r);
  const Replay back = parse_replay(bytes.data(), bytes.size(), "memory");
  EXPECT_EQ(back.config_json, r.config_json);
  EXPECT_EQ(back.seed, 42u);
  EXPECT_EQ(back.num_envs, 8);
  EXPECT_EQ(back.striker_policy, "tracker");
  EXPECT_EQ(back.goalkeeper_policy, "random");
  ASSERT_EQ(back.tracks.size(), r.tracks.size());
  for (size_t t = 0; t < r.tracks.size(); ++t) {
    EXPECT_EQ(back.tracks[t].env, r.tracks[t].env);
    EXPECT_EQ(back.tracks[t].final, r.tracks[t].final);
    ASSERT_EQ(back.tracks[t].steps.size(), r.tracks[t].steps.size());
    for (size_t k = 0; k < r.tracks[t].steps.size(); ++k)
      ASSERT_TRUE(snapshots_bit_equal(back.tracks[t].steps[k], r.tracks[t].steps[k]))
          << t << ":" << k;
  }
}

TEST(Replay, ResimulationReproducesTheRecordedStatesBitForBit) {
  const Replay r = record(400);
  int finals = 0;
  for (size_t t = 0; t < r.tracks.size(); ++t) {
    const auto again = resimulate_track(r, t, 2);
    ASSERT_EQ(again.size(), r.tracks[t].steps.size());
    for (size_t k = 0; k < again.size(); ++k) {
      ASSERT_TRUE(snapshots_bit_equal(again[k], r.tracks[t].steps[k]))
          << "track " << t << " entry " << k << ": ball x " << again[k].ball_pos[0] << " vs "
          << r.tracks[t].steps[k].ball_pos[0] << " final " << int(r.tracks[t].is_final(k)) << " ep "
          << again[k].episode << "/" << r.tracks[t].steps[k].episode << " step "
          << again[k].episode_step << "/" << r.tracks[t].steps[k].episode_step << " ev "
          << int(again[k].events) << "/" << int(r.tracks[t].steps[k].events) << " t "
          << again[k].time << "/" << r.tracks[t].steps[k].time << " cmd " << again[k].command[0][0]
          << "/" << r.tracks[t].steps[k].command[0][0];
      finals += r.tracks[t].is_final(k);
    }
  }
  EXPECT_GT(finals, 0) << "the recording should span several episodes";
}

TEST(Replay, KeepsItsOwnTableDescription) {
  EnvConfig cfg;
  cfg.table.goal_width = 0.20f;
  cfg.table.ball_radius = 0.017f;
  const Replay r = record(50, cfg);
  const EnvConfig back = r.config();
  EXPECT_FLOAT_EQ(back.table.goal_width, 0.20f);
  EXPECT_FLOAT_EQ(back.table.ball_radius, 0.017f);
  const auto again = resimulate_track(r, 0, 1);
  EXPECT_TRUE(snapshots_bit_equal(again.back(), r.tracks[0].steps.back()));
}

TEST(Replay, DamagedTruncatedAndForeignFilesFailNamingTheFile) {
  const Replay r = record(30);
  const std::string path = tmp_path("r.foosreplay");
  save_replay(path, r);
  EXPECT_EQ(load_replay(path).tracks.size(), 2u);
  auto bytes = serialize_replay(r);
  auto expect_error = [&](const std::vector<uint8_t>& b, const std::string& what) {
    {
      std::ofstream o(path, std::ios::binary);
      o.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
    }
    try {
      load_replay(path);
      ADD_FAILURE() << what << " loaded";
    } catch (const ReplayError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  expect_error(std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(bytes.size() / 2)),
               "truncated");
  auto foreign = bytes;
  foreign[4] = 'X';  // file identifier
  expect_error(foreign, "foreign");
  expect_error({}, "empty");
  // Flipping bytes never crashes: either a clean error or a replay that parses.
  for (size_t i = 0; i < bytes.size(); i += 97) {
    auto b = bytes;
    b[i] ^= 0xA5;
    try {
      parse_replay(b.data(), b.size(), "flip");
    } catch (const ReplayError&) {
    } catch (const ConfigError&) {
    }
  }
  std::filesystem::remove(path);
  EXPECT_THROW(load_replay(path), ReplayError);
}

TEST(Replay, RecorderStopsAfterTheRequestedEpisodes) {
  EnvConfig cfg;
  BatchEnv env(cfg, 4, 7, 1);
  env.reset(nullptr, nullptr);
  ReplayRecorder rec(env, {0}, 2, "tracker", "none");
  std::vector<EnvSnapshot> finals(4);
  StepOutputs out;
  out.final_snapshots = finals.data();
  rec.record(env);
  int steps = 0;
  while (!rec.done() && steps < 20000) {
    apply_scripted(ScriptedKind::tracker, Role::striker, env, 7);
    env.step(out);
    rec.record(env, finals.data());
    ++steps;
  }
  ASSERT_TRUE(rec.done());
  const auto& tr = rec.replay().tracks[0];
  EXPECT_EQ(tr.steps.back().episode, 1u);  // the second episode's terminal state
  EXPECT_TRUE(tr.is_final(tr.steps.size() - 1));
}

}  // namespace
}  // namespace foos
