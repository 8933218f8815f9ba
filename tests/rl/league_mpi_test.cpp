// The distributed league (docs/distributed.md) end to end through mpirun: a tiny league on
// 2 ranks writes the files of the same league on one process; a rank killed mid-iteration
// stops the league with a message naming the ranks and the phase, and --resume on one process
// finishes it with the files of an uninterrupted run; a rank that stops answering makes the
// others abort within the timeout. Skipped when mpirun or MPI support is missing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/rl/league_files.h"
#include "tests/rl/mpirun.h"

namespace foos {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using test::Cmd;
using test::run;

// The shared comparison, plus a floor on the number of files (a league that wrote nothing
// would otherwise compare equal).
void expect_same_league(const fs::path& a, const fs::path& b) {
  EXPECT_GT(test::league_files(a).size(), 20u);
  test::expect_same_league(a, b);
}
using test::league_files;
using test::without_timings;

// ensemble 2: 4 learners (2 per rank) and 4 pairs (2 per rank); opponents sampled
// (opponent_deterministic false, the default), the case where a split could change draws
// the preset's options on, the warm start at a tiny size
const char* kTiny = R"({"ensemble": 2, "iterations": 2, "rollouts_per_iteration": 3,
  "warm_start_rollouts": 2, "warm_start_spawns": 2, "warm_start_demos_per_spawn": 2,
  "episodes_per_pair": 8, "cross_episodes_per_pair": 4, "threads": 1,
  "train": {"num_envs": 8, "n_steps_per_env": 32, "minibatch_size": 64, "n_epochs": 2,
            "actor_layers": [16], "critic_layers": [16]}})";

class LeagueMpi : public test::MpirunTest {
 protected:
  void SetUp() override {
    test::MpirunTest::SetUp();
    if (IsSkipped()) return;
    cfg_ = (dir_ / "tiny.json").string();
    std::ofstream(cfg_) << kTiny;
  }
  std::string league(const fs::path& out) const {
    return "league --config " + cfg_ + " --no-report --out " + out.string();
  }
  std::string cfg_;
};

TEST_F(LeagueMpi, TwoRanksWriteTheFilesOfOneProcess) {
  Cmd c = run(0, league(dir_ / "one"));
  ASSERT_EQ(c.rc, 0) << c.out;
  c = run(2, league(dir_ / "two"));
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("on 2 ranks"));
  expect_same_league(dir_ / "one", dir_ / "two");
  // 3 ranks: an uneven split (learners 2 + 1 + 1, pairs 2 + 1 + 1)
  c = run(3, league(dir_ / "three"));
  ASSERT_EQ(c.rc, 0) << c.out;
  expect_same_league(dir_ / "one", dir_ / "three");
}

// The opponent pool (every rank reads the earlier iterations' agents from rank 0's files;
// the pool's sweeps are not square), the opponent mix (a learner's environments split
// across its opponents by their number in the whole batch) and the warm start's extra
// rollouts of the strikers (a phase of half the learners), with a history opponent per agent
// after its strongest (rank 0's choice and draw, sent to every rank): the files of one
// process.
TEST_F(LeagueMpi, ThePoolAndTheMixOnTwoRanksWriteTheFilesOfOneProcess) {
  const std::string cfg = (dir_ / "pool.json").string();
  nlohmann::json j = nlohmann::json::parse(kTiny);
  j["iterations"] = 3;
  j["opponent_pool"] = "history";
  j["striker_opponent_mix"] = "idle+tracker";
  j["goalkeeper_opponent_mix"] = "tracker";
  j["warm_start_striker_extra_rollouts"] = 2;
  j["history_opponents"] = 1;  // every rank gets rank 0's choice, its draw included
  std::ofstream(cfg) << j.dump();
  const std::string args = "league --config " + cfg + " --no-report --out ";
  Cmd c = run(0, args + (dir_ / "one").string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_TRUE(fs::exists(dir_ / "one/iter-3/pool.json"));
  c = run(2, args + (dir_ / "two").string());
  ASSERT_EQ(c.rc, 0) << c.out;
  expect_same_league(dir_ / "one", dir_ / "two");
}

// Rank 1 made slow (it sleeps 0.4 s before each of its rollouts): after iteration 1's equal
// split it measures as the slower rank and gets fewer learners in iteration 2; the files stay
// those of one process.
TEST_F(LeagueMpi, ASlowerRankGetsFewerLearnersAndTheFilesStayTheSame) {
  Cmd c = run(0, league(dir_ / "one"));
  ASSERT_EQ(c.rc, 0) << c.out;
  c = run(2, league(dir_ / "slow"), {"FOOS_LEAGUE_SLOW_RANK=1:0.4"});
  ASSERT_EQ(c.rc, 0) << c.out;
  // the first training phase is the warm start's (iteration 0)
  EXPECT_THAT(c.out, HasSubstr("iteration 0, learners per rank by measured speed: rank 0: 2 "
                               "(not measured yet), rank 1: 2 (not measured yet)"));
  // 4 learners: rank 1 measured at least 1.5 times slower gets at most 1
  for (const char* k : {"1", "2"})
    EXPECT_THAT(c.out, ::testing::ContainsRegex(std::string("iteration ") + k +
                                                ", learners per rank by measured "
                                                "speed: rank 0: [34] \\([0-9]+ samples/s\\), "
                                                "rank 1: [01] "));
  expect_same_league(dir_ / "one", dir_ / "slow");
}

TEST_F(LeagueMpi, AKilledRankStopsTheLeagueAndResumeFinishesIt) {
  Cmd c = run(0, league(dir_ / "whole"));
  ASSERT_EQ(c.rc, 0) << c.out;
  // rank 1 is killed (SIGKILL) before rollout 1 of iteration 2's training
  const fs::path killed = dir_ / "killed";
  // (an equal split, so that rank 1 certainly trains in iteration 2)
  c = run(2, league(killed) + " --mpi-split equal",
          {"FOOS_LEAGUE_KILL_AT=train:2:1", "FOOS_LEAGUE_FAULT_RANK=1"});
  EXPECT_NE(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("rank 0 of 2 stopped in phase train"));
  EXPECT_THAT(c.out, HasSubstr("iteration 2"));
  EXPECT_FALSE(fs::exists(killed / "iter-2/strikers")) << "an unfinished phase was recorded";
  EXPECT_FALSE(fs::exists(killed / "final/matrix.json"));
  // on one process
  c = run(0, "league --no-report --resume " + killed.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  expect_same_league(dir_ / "whole", killed);
  // killed on one process after iteration 2's sweep, resumed on 2 ranks
  const fs::path swept = dir_ / "swept";
  c = run(0, league(swept), {"FOOS_LEAGUE_KILL_AT=sweep:2"});
  EXPECT_NE(c.rc, 0) << c.out;
  c = run(2, "league --no-report --resume " + swept.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  expect_same_league(dir_ / "whole", swept);
}

TEST_F(LeagueMpi, ARankThatStopsAnsweringFailsWithinTheTimeout) {
  const fs::path out = dir_ / "hung";
  Cmd c = run(2, league(out) + " --mpi-timeout 3 --mpi-split equal",
              {"FOOS_LEAGUE_HANG_AT=train:1:1", "FOOS_LEAGUE_FAULT_RANK=1"});
  EXPECT_NE(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("rank 0 of 2 (phase train results of iteration 1)"));
  EXPECT_THAT(c.out, HasSubstr("no answer from rank 1 within 3 s"));
  EXPECT_LT(c.seconds, 60) << c.out;
  EXPECT_FALSE(fs::exists(out / "iter-1/strikers"));
}

}  // namespace
}  // namespace foos
