// foos sim and foos bench sim, driven end to end as a user runs them.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include <sstream>
#include <string>
#include "kernels/lanes.h"
#include "tests/file_text.h"

namespace {

struct Result {
  int code;
  std::string out;
};

Result run(const std::string& args) {
  std::string cmd = std::string(FOOS_BIN) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  int status = pclose(p);
  return {WEXITSTATUS(status), out};
}

TEST(Cli, SimPrintsSummaryAndIsDeterministic) {
  auto a = run("sim --envs 32 --steps 300 --seed 3 --striker tracker --goalkeeper none");
  ASSERT_EQ(a.code, 0) << a.out;
  auto j = nlohmann::json::parse(a.out);
  for (const char* k :
       {"episodes", "goals", "behind_striker", "stopped", "timeouts", "mean_episode_steps"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_GT(j["episodes"].get<int>(), 0);
  EXPECT_EQ(j["episodes"].get<int>(), j["goals"].get<int>() + j["behind_striker"].get<int>() +
                                          j["stopped"].get<int>() + j["timeouts"].get<int>());
  auto b =
      run("sim --envs 32 --steps 300 --seed 3 --striker tracker --goalkeeper none --threads 1");
  EXPECT_EQ(a.out, b.out) << "same seed, different threads";
  auto c = run("sim --envs 32 --steps 300 --seed 4 --striker tracker --goalkeeper none");
  EXPECT_NE(a.out, c.out);
}

TEST(Cli, SimTraceWritesEveryStep) {
  std::string path = ::testing::TempDir() + "foos_trace.csv";
  auto r =
      run("sim --task game --goalkeeper tracker --envs 8 --steps 120 --trace-env 3 --trace-out " +
          path);
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  EXPECT_NE(header.find("ball_x"), std::string::npos);
  EXPECT_NE(header.find("striker_angle"), std::string::npos);
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 121);  // the start state plus one row per step
}

TEST(Cli, SimBallOptionFixesTheStart) {
  std::string path = ::testing::TempDir() + "foos_ball.csv";
  // rolled straight into the empty goal from the middle of the field: every episode a goal
  auto r =
      run("sim --envs 4 --steps 60 --striker idle --ball 0.25,0.0175,0,-3,0,0 --trace-env 0 "
          "--trace-out " +
          path);
  ASSERT_EQ(r.code, 0) << r.out;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["goals"].get<int>(), 0);
  EXPECT_EQ(j["goals"].get<int>(), j["episodes"].get<int>());
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  EXPECT_NE(line.find(",0.25,"), std::string::npos) << line;
}

TEST(Cli, BadInputFailsWithAClearMessage) {
  auto r = run("sim --striker wizard");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("wizard"), std::string::npos) << r.out;
  std::string cfg = ::testing::TempDir() + "foos_bad.json";
  std::ofstream(cfg) << R"({"materials": {"wall_restitution": 1.5}})";
  r = run("sim --config " + cfg);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("materials.wall_restitution"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(cfg), std::string::npos) << r.out;
  r = run("sim --config /nonexistent/x.json");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("/nonexistent/x.json"), std::string::npos) << r.out;
  r = run("sim --ball 1,2,x,4,5,6");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("--ball"), std::string::npos) << r.out;
  r = run("sim --ball 0.2,0.0175,nan,0,0,0");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("ball start: position component z is nan"), std::string::npos) << r.out;
}

// An unknown command is named with the list of commands, also with --help after it
// (CLI11 alone said "A subcommand is required", and printed the main help for --help).
TEST(Cli, AnUnknownCommandIsNamedWithTheCommands) {
  for (const std::string args : {"nosuch", "nosuch --help"}) {
    const Result r = run(args);
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_NE(r.out.find("'nosuch' is not a foos command; the commands are: bench, calibrate, config,"),
              std::string::npos)
        << r.out;
  }
  Result r = run("bench nosuch");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("'nosuch' is not a foos bench command; the commands are: "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find(" sim"), std::string::npos) << r.out;
  r = run("");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("foos needs a command; the commands are:"), std::string::npos) << r.out;
  r = run("sim --help");
  EXPECT_EQ(r.code, 0) << r.out;
}

TEST(Cli, BenchSimJsonLine) {
  auto r = run("bench sim --envs 64 --threads 1 --seconds 0.2 --repeats 3 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["envs"].get<int>(), 64);
  EXPECT_GT(j["env_steps_per_s"].get<double>(), 0);
  EXPECT_NEAR(j["ns_per_step"].get<double>(), 1e9 / j["env_steps_per_s"].get<double>(), 1e-6);
  EXPECT_EQ(j["chunk_lanes"].get<int>(), foos::lanes::kLanes);
  EXPECT_EQ(j["simd"].get<std::string>(), foos::lanes::kSimdName);
  // a batch smaller than one wide chunk steps narrow chunks
  r = run("bench sim --envs 3 --threads 1 --seconds 0.05 --repeats 1 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["chunk_lanes"].get<int>(), foos::lanes::kNarrowLanes);
}

}  // namespace

namespace {
TEST(Cli, ConfigReferenceIsDocumented) {
  // docs/config.md holds the generated table verbatim: every key, its default, unit, range
  // and meaning come from the one schema that also parses the file
  auto r = run("config --reference");
  ASSERT_EQ(r.code, 0);
  const std::string doc =
      foos::test::read_file_text(std::string(FOOS_SOURCE_DIR) + "/docs/config.md");
  EXPECT_NE(doc.find(r.out), std::string::npos)
      << "docs/config.md does not hold the output of foos config --reference; paste it:\n"
      << r.out;
  int keys = 0;
  std::stringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) keys += line.rfind("| `", 0) == 0;
  EXPECT_GT(keys, 40);
  // foos config validates a file and fills in the defaults
  std::string cfg = ::testing::TempDir() + "foos_ok.json";
  std::ofstream(cfg) << R"({"simulation": {"substeps": 10}})";
  auto c = run("config " + cfg);
  ASSERT_EQ(c.code, 0) << c.out;
  auto j = nlohmann::json::parse(c.out);
  EXPECT_EQ(j["simulation"]["substeps"].get<int>(), 10);
  EXPECT_EQ(j["ball"]["radius"].get<double>(), 0.0175);
}
}  // namespace
