// foos experiment under mpirun (docs/distributed.md): the runs spread over 2 ranks write the
// files of the same experiment on one process (timings aside), a run resumed on the other
// rank travels there and back with its folder, a killed rank stops the experiment naming the
// phase and the same command on one process finishes it, and a rank that stops answering is
// reported within the heartbeat deadline. Skipped when mpirun or MPI support is missing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "rl/files/checkpoint_io.h"
#include "tests/rl/league_files.h"
#include "tests/rl/mpirun.h"

namespace foos {
namespace {

namespace fs = std::filesystem;
using test::Cmd;
using test::read_file_text;
using test::run;
using ::testing::ContainsRegex;
using ::testing::HasSubstr;

// 2 variants x 2 seeds, 2 rollouts of 2048 per run, a periodic checkpoint after each
std::string experiment(const fs::path& out, int jobs = 1) {
  return "experiment obs-players --seeds 2 --samples 4096 --threads 1 --jobs " +
         std::to_string(jobs) + " --eval-episodes 8 --out " + out.string();
}

// What a run computed, without the times it took: the checkpoint's learning state.
void expect_same_checkpoint(const fs::path& a, const fs::path& b) {
  const AgentCheckpoint x = load_agent_checkpoint(a.string()),
                        y = load_agent_checkpoint(b.string());
  ASSERT_EQ(x.params.size(), y.params.size()) << a;
  for (size_t i = 0; i < x.params.size(); ++i) {
    EXPECT_EQ(x.params[i].data, y.params[i].data) << a << " " << x.params[i].name;
    EXPECT_EQ(x.adam_m[i].data, y.adam_m[i].data) << a;
    EXPECT_EQ(x.adam_v[i].data, y.adam_v[i].data) << a;
  }
  EXPECT_EQ(x.obs_norm.mean, y.obs_norm.mean) << a;
  EXPECT_EQ(x.obs_norm.var, y.obs_norm.var) << a;
  EXPECT_EQ(x.rng_state, y.rng_state) << a;
  EXPECT_EQ(x.samples, y.samples) << a;
  EXPECT_EQ(x.train_config_json, y.train_config_json) << a;
  EXPECT_EQ(x.table_config_json, y.table_config_json) << a;
}

// Every file of two experiment folders: the same names; JSON and CSV byte for byte
// (progress.csv without its timings); checkpoints by their learning state.
void expect_same_experiment(const fs::path& a, const fs::path& b) {
  std::vector<std::string> fa, fb;
  for (auto* list : {&fa, &fb})
    for (const auto& e : fs::recursive_directory_iterator(list == &fa ? a : b))
      if (e.is_regular_file()) list->push_back(fs::relative(e.path(), list == &fa ? a : b));
  std::sort(fa.begin(), fa.end());
  std::sort(fb.begin(), fb.end());
  ASSERT_EQ(fa, fb);
  int checkpoints = 0;
  for (const std::string& f : fa) {
    const std::string ext = fs::path(f).extension();
    if (ext == ".ckpt") {
      expect_same_checkpoint(a / f, b / f);
      ++checkpoints;
    } else if (fs::path(f).filename() == "progress.csv") {
      EXPECT_EQ(test::without_timings(read_file_text(a / f)),
                test::without_timings(read_file_text(b / f)))
          << f;
    } else if (ext == ".json" || ext == ".csv") {
      EXPECT_TRUE(read_file_text(a / f) == read_file_text(b / f)) << f << " differs";
    }
  }
  EXPECT_GE(checkpoints, 4);
}

using ExperimentMpi = test::MpirunTest;

TEST_F(ExperimentMpi, TwoRanksWriteTheRunsOfOneProcess) {
  Cmd c = run(0, experiment(dir_ / "one", 2));
  ASSERT_EQ(c.rc, 0) << c.out;
  c = run(2, experiment(dir_ / "two"));
  ASSERT_EQ(c.rc, 0) << c.out;
  // both ranks trained runs (each has one job slot; rank 1 asks at once)
  EXPECT_THAT(c.out, ContainsRegex("runs per rank \\(2 ranks\\): rank 0: [123], rank 1: [123]"))
      << c.out;
  expect_same_experiment(dir_ / "one", dir_ / "two");
}

TEST_F(ExperimentMpi, RunsResumeOnAnotherRankWithTheirFolders) {
  Cmd c = run(0, experiment(dir_ / "whole", 2));
  ASSERT_EQ(c.rc, 0) << c.out;
  // every run cut back to its first periodic checkpoint (2048 of 4096 samples; best.ckpt and
  // best.json stay, they name the best of both rollouts either way)
  fs::copy(dir_ / "whole", dir_ / "cut", fs::copy_options::recursive);
  int cut = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir_ / "cut"))
    if (e.path().filename() == "agent.ckpt") {
      const fs::path run_dir = e.path().parent_path();
      fs::remove(run_dir / "agent.ckpt");
      fs::remove(run_dir / "eval.json");
      for (const auto& k : fs::directory_iterator(run_dir / "checkpoints"))
        if (k.path().filename() == "ckpt-000000002.ckpt") fs::remove(k.path());
      ++cut;
    }
  ASSERT_EQ(cut, 4);
  c = run(2, experiment(dir_ / "cut"));
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("4 to resume"));
  EXPECT_THAT(c.out, ContainsRegex("rank 1: [123]")) << c.out;
  expect_same_experiment(dir_ / "whole", dir_ / "cut");
}

TEST_F(ExperimentMpi, AKilledRankStopsTheExperimentAndTheSameCommandFinishesIt) {
  Cmd c = run(0, experiment(dir_ / "whole", 2));
  ASSERT_EQ(c.rc, 0) << c.out;
  const fs::path killed = dir_ / "killed";
  c = run(2, experiment(killed), {"FOOS_EXPERIMENT_FAULT=kill"});
  EXPECT_NE(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("foos experiment: rank 0 of 2 stopped in phase the runs"));
  EXPECT_FALSE(fs::exists(killed / "summary.json"));
  c = run(0, experiment(killed, 2));
  ASSERT_EQ(c.rc, 0) << c.out;
  expect_same_experiment(dir_ / "whole", killed);
}

TEST_F(ExperimentMpi, ARankThatStopsAnsweringIsReportedWithinTheDeadline) {
  const fs::path out = dir_ / "hung";
  // rank 1 is given runs while rank 0 trains for at most a few seconds, then waits 3 s for it
  Cmd c = run(2, experiment(out) + " --mpi-timeout 3", {"FOOS_EXPERIMENT_FAULT=hang"});
  EXPECT_NE(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("foos experiment: rank 0 of 2 (phase the runs): no word from "
                               "rank 1 within 3 s"));
  EXPECT_LT(c.seconds, 60) << c.out;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

}  // namespace
}  // namespace foos
