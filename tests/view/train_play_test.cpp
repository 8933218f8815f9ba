// Trained agents end to end: foos train --record-every writes replays of the current policy
// and report.html without changing the training numbers; foos play takes the checkpoints it
// writes, and refuses a checkpoint on the wrong rod or two checkpoints that cannot share a
// batch, with messages naming the file and the mismatch.
#include <fmt/core.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "rl/agents/play.h"
#include "rl/files/checkpoint_io.h"
#include "tests/file_text.h"
#include "view/replay.h"

namespace foos {
namespace {

namespace fs = std::filesystem;

struct CmdResult {
  int rc = -1;
  std::string out;  // stdout and stderr together
};

CmdResult run_foos(const std::string& args) {
  const std::string cmd = std::string(FOOS_BIN) + " " + args + " 2>&1";
  CmdResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), int(buf.size()), p)) r.out += buf.data();
  r.rc = pclose(p);
  return r;
}

using test::read_file_text;

// The columns of progress.csv that do not measure time: they must not depend on recording.
std::vector<std::vector<std::string>> training_columns(const fs::path& csv) {
  std::ifstream f(csv);
  std::string line;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  const std::vector<std::string> timing = {"wall_s", "time/fps", "sim_s", "inference_s",
                                           "update_s"};
  bool first = true;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string c;
    while (std::getline(s, c, ',')) cells.push_back(c);
    if (first) {
      header = cells;
      first = false;
      continue;
    }
    std::vector<std::string> kept;
    for (size_t i = 0; i < cells.size() && i < header.size(); ++i)
      if (std::find(timing.begin(), timing.end(), header[i]) == timing.end())
        kept.push_back(cells[i]);
    rows.push_back(kept);
  }
  return rows;
}

class TrainPlay : public ::testing::Test {
 protected:
  // One striker run with recording, shared by the tests of this process (about a second of
  // training); ctest runs every test in its own process, in parallel: one folder per process.
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::path(::testing::TempDir()) /
                        fmt::format("foos_train_play_test_{}", getpid()));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    set_up_ = new CmdResult(run_foos(fmt::format(
        "train --role striker --samples 6144 --seed 5 --threads 2 --quiet --record-every 1 "
        "--out {}",
        (*dir_ / "striker").string())));
  }
  // Each test fails, with the run's output, when the shared run failed (an ASSERT in
  // SetUpTestSuite would make GoogleTest skip them instead).
  void SetUp() override {
    ASSERT_EQ(set_up_->rc, 0) << "the suite's foos train --record-every run failed:\n"
                              << set_up_->out;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete set_up_;
  }
  static fs::path run_dir() { return *dir_ / "striker"; }
  static fs::path* dir_;
  static CmdResult* set_up_;
};
fs::path* TrainPlay::dir_ = nullptr;
CmdResult* TrainPlay::set_up_ = nullptr;

TEST_F(TrainPlay, RecordsReplaysOfEveryKthRolloutThatReplayExactly) {
  // paper preset: 2048 samples per rollout, so 3 rollouts, each recorded
  for (int n = 1; n <= 3; ++n) {
    const fs::path p = run_dir() / "replays" / fmt::format("rollout-{:06}.foosreplay", n);
    ASSERT_TRUE(fs::exists(p)) << p;
    const Replay rep = load_replay(p.string());
    ASSERT_EQ(rep.tracks.size(), 2u) << p;
    EXPECT_NE(rep.striker_policy.find(fmt::format("rollout {}", n)), std::string::npos)
        << rep.striker_policy;
    EXPECT_EQ(rep.goalkeeper_policy, "none");
    EXPECT_FALSE(rep.config().goalkeeper_present);
    for (size_t t = 0; t < rep.tracks.size(); ++t) {
      const ReplayTrack& tr = rep.tracks[t];
      ASSERT_GE(tr.steps.size(), 2u);
      // one whole episode: starts at step 0 and ends on its terminal state
      EXPECT_EQ(tr.steps.front().episode_step, 0);
      EXPECT_TRUE(tr.is_final(tr.steps.size() - 1));
      const uint8_t terminal = kEventGoal | kEventBehindStriker | kEventStopped | kEventTimeout;
      EXPECT_NE(tr.steps.back().events & terminal, 0) << p;
      // resimulate_track reproduces every entry, the trailing terminal one included
      const std::vector<EnvSnapshot> sim = resimulate_track(rep, t);
      ASSERT_EQ(sim.size(), tr.steps.size());
      for (size_t k = 0; k < sim.size(); ++k)
        ASSERT_TRUE(snapshots_bit_equal(sim[k], tr.steps[k])) << p << " track " << t << " " << k;
    }
  }
  EXPECT_FALSE(fs::exists(run_dir() / "replays" / "rollout-000004.foosreplay"));
}

TEST_F(TrainPlay, WritesTheReportWithChartsAndRecordedEpisodes) {
  const fs::path html = run_dir() / "report.html";
  ASSERT_TRUE(fs::exists(html));
  const std::string s = read_file_text(html);
  EXPECT_NE(s.find("<svg"), std::string::npos);
  EXPECT_NE(s.find("data:image/gif;base64,"), std::string::npos);
  // every recorded rollout got its GIF (the report renders all replays of the folder)
  for (const char* g : {"rollout-000001.gif", "rollout-000002.gif", "rollout-000003.gif"})
    EXPECT_NE(s.find(g), std::string::npos) << g;
}

TEST_F(TrainPlay, RecordingDoesNotChangeTraining) {
  const fs::path plain = *dir_ / "plain";
  const CmdResult r = run_foos(fmt::format(
      "train --role striker --samples 6144 --seed 5 --threads 2 --quiet --out {}", plain.string()));
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_FALSE(fs::exists(plain / "replays"));
  const auto a = training_columns(run_dir() / "progress.csv");
  const auto b = training_columns(plain / "progress.csv");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a, b);
  const AgentCheckpoint ca = load_agent_checkpoint((run_dir() / "agent.ckpt").string());
  const AgentCheckpoint cb = load_agent_checkpoint((plain / "agent.ckpt").string());
  ASSERT_EQ(ca.params.size(), cb.params.size());
  for (size_t i = 0; i < ca.params.size(); ++i)
    EXPECT_EQ(ca.params[i].data, cb.params[i].data) << ca.params[i].name;
  EXPECT_EQ(ca.rng_state, cb.rng_state);
}

TEST_F(TrainPlay, PlaysTheTrainedStrikerAndRecordsIt) {
  const std::string ck = (run_dir() / "agent.ckpt").string();
  const std::string rec = (*dir_ / "play.foosreplay").string();
  const CmdResult r = run_foos(fmt::format(
      "play --striker {} --goalkeeper none --episodes 20 --envs 8 --threads 2 --json --record {}",
      ck, rec));
  ASSERT_EQ(r.rc, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["task"], "striker");  // the task it was trained in
  EXPECT_GE(j["episodes"].get<long>(), 20);
  const double g = j["goal_rate"].get<double>();
  EXPECT_GE(g, 0.0);
  EXPECT_LE(g, 1.0);
  EXPECT_LE(j["goal_rate_ci95"][0].get<double>(), g);
  EXPECT_GE(j["goal_rate_ci95"][1].get<double>(), g);
  EXPECT_EQ(j["goals"].get<long>() + j["behind_striker"].get<long>() + j["stopped"].get<long>() +
                j["timeouts"].get<long>(),
            j["episodes"].get<long>());
  const Replay rep = load_replay(rec);
  EXPECT_EQ(rep.striker_policy, ck);
  // deterministic play: the same command twice gives the same numbers
  const CmdResult again = run_foos(fmt::format(
      "play --striker {} --goalkeeper none --episodes 20 --envs 8 --threads 2 --json", ck));
  ASSERT_EQ(again.rc, 0) << again.out;
  EXPECT_EQ(nlohmann::json::parse(again.out)["goals"], j["goals"]);

  // in the game task the striker keeps the channels it was trained with (no opponent)
  PlayOptions o;
  o.striker = ck;
  o.goalkeeper = "tracker";
  o.task = "game";
  o.episodes = 8;
  o.envs = 8;
  o.threads = 1;
  const EnvConfig cfg = play_env_config(o);
  EXPECT_EQ(cfg.task, Task::game);
  const std::vector<Channel> want{Channel::own_rod, Channel::player_positions, Channel::ball};
  EXPECT_EQ(cfg.effective_channels(), want);
  EXPECT_GE(run_play(o).tally.episodes, 8);
}

TEST_F(TrainPlay, StrikerCheckpointAsGoalkeeperFailsClearly) {
  const std::string ck = (run_dir() / "agent.ckpt").string();
  const CmdResult r =
      run_foos(fmt::format("play --striker tracker --goalkeeper {} --episodes 4 --json", ck));
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find(ck), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("role mismatch"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("goalkeeper"), std::string::npos) << r.out;

  const CmdResult missing = run_foos("play --striker no-such-agent.ckpt --episodes 4");
  EXPECT_NE(missing.rc, 0);
  EXPECT_NE(missing.out.find("no-such-agent.ckpt"), std::string::npos) << missing.out;
  EXPECT_NE(missing.out.find("no such checkpoint file"), std::string::npos) << missing.out;
}

// A checkpoint plays on the table it was trained on (stored in it) unless --config says
// otherwise; two checkpoints trained on different tables need a --config.
TEST_F(TrainPlay, PlaysOnTheTableTheCheckpointWasTrainedOn) {
  const fs::path table = *dir_ / "small_ball.json", train = *dir_ / "train_small_ball.json";
  std::ofstream(table) << R"({"ball": {"radius": 0.0172}, "materials": {"field_friction": 0.12}})";
  std::ofstream(train) << nlohmann::json{{"table", table.string()}}.dump();
  const fs::path run = *dir_ / "small_ball";
  const CmdResult t = run_foos(fmt::format(
      "train --role goalkeeper --config {} --samples 2048 --seed 3 --threads 2 --quiet --out {}",
      train.string(), run.string()));
  ASSERT_EQ(t.rc, 0) << t.out;
  const std::string keeper = (run / "agent.ckpt").string();

  PlayOptions o;
  o.striker = "tracker";
  o.goalkeeper = keeper;
  EnvConfig cfg = play_env_config(o);
  EXPECT_FLOAT_EQ(cfg.table.ball_radius, 0.0172f);
  EXPECT_FLOAT_EQ(cfg.table.field_friction, 0.12f);
  EXPECT_EQ(cfg.task, Task::game);
  // --config overrides the stored table
  const fs::path plain = *dir_ / "default_table.json";
  std::ofstream(plain) << "{}";
  o.config = plain.string();
  cfg = play_env_config(o);
  EXPECT_FLOAT_EQ(cfg.table.ball_radius, EnvConfig{}.table.ball_radius);

  // the default-table striker against this keeper: refused without --config, naming the key
  const std::string striker = (run_dir() / "agent.ckpt").string();
  const CmdResult both = run_foos(
      fmt::format("play --striker {} --goalkeeper {} --task game --episodes 8", striker, keeper));
  EXPECT_NE(both.rc, 0);
  EXPECT_NE(both.out.find("trained on different tables (ball.radius differs)"), std::string::npos)
      << both.out;
  EXPECT_NE(both.out.find("--config"), std::string::npos) << both.out;
}

TEST_F(TrainPlay, CheckpointsThatCannotShareABatchFailClearly) {
  // a goalkeeper trained in the game task observes the opponent; the striker trained alone
  // does not: both rods of one batch get the same channels, so they cannot play each other
  const fs::path keeper = *dir_ / "keeper";
  const CmdResult t = run_foos(
      fmt::format("train --role goalkeeper --samples 2048 --seed 2 --threads 2 --quiet --out {}",
                  keeper.string()));
  ASSERT_EQ(t.rc, 0) << t.out;
  const std::string s = (run_dir() / "agent.ckpt").string(), g = (keeper / "agent.ckpt").string();

  const CmdResult vs_tracker =
      run_foos(fmt::format("play --striker tracker --goalkeeper {} --episodes 8 --json", g));
  ASSERT_EQ(vs_tracker.rc, 0) << vs_tracker.out;
  EXPECT_EQ(nlohmann::json::parse(vs_tracker.out)["task"], "game");

  const CmdResult tasks =
      run_foos(fmt::format("play --striker {} --goalkeeper {} --episodes 8", s, g));
  EXPECT_NE(tasks.rc, 0);
  EXPECT_NE(tasks.out.find("trained in the striker task"), std::string::npos) << tasks.out;
  EXPECT_NE(tasks.out.find(g), std::string::npos) << tasks.out;

  const CmdResult channels =
      run_foos(fmt::format("play --striker {} --goalkeeper {} --task game --episodes 8", s, g));
  EXPECT_NE(channels.rc, 0);
  EXPECT_NE(channels.out.find("observes [own_rod, player_positions, ball]"), std::string::npos)
      << channels.out;
  EXPECT_NE(channels.out.find("opponent"), std::string::npos) << channels.out;
  EXPECT_NE(channels.out.find(s), std::string::npos) << channels.out;
}

}  // namespace
}  // namespace foos
