// foos inspect end to end, through the built binary (FOOS_BIN).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "checkpoint_fixtures.h"
#include "rl/files/checkpoint_io.h"
#include "tests/file_text.h"

namespace foos {
namespace {

using ::testing::HasSubstr;

struct CliResult {
  int code = -1;
  std::string out, err;
};

CliResult run_foos(const std::string& args, const std::string& dir) {
  const std::string err_path = dir + "/stderr.txt";
  const std::string cmd = std::string(FOOS_BIN) + " " + args + " 2>" + err_path;
  CliResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = test::read_file_text(err_path);
  return r;
}

TEST(Inspect, AgentCheckpointAsJson) {
  const test::ScratchDir scratch("inspect_agent");
  const std::string dir = scratch.path();
  AgentCheckpoint c = test::make_agent(2, 16);
  save_agent_checkpoint(c, dir + "/a.ckpt");
  CliResult r = run_foos("inspect " + dir + "/a.ckpt --json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "agent");
  EXPECT_EQ(j["role"], "striker");
  EXPECT_EQ(j["observation"]["dim"], 6);
  EXPECT_EQ(j["observation"]["channels"], c.channels);
  EXPECT_EQ(j["action"]["space"], "multi_discrete");
  EXPECT_EQ(j["action"]["nvec"], (std::vector<int>{11, 11}));
  ASSERT_EQ(j["params"].size(), c.params.size());
  EXPECT_EQ(j["params"][0]["name"], "actor.0.weight");
  EXPECT_EQ(j["params"][0]["shape"], (std::vector<int>{16, 6}));
  EXPECT_EQ(j["params"][0]["count"], 96);
  int64_t total = 0;
  for (const auto& t : c.params) total += static_cast<int64_t>(t.data.size());
  EXPECT_EQ(j["param_count"], total);
  EXPECT_EQ(j["adam"]["step"], c.adam_step);
  EXPECT_EQ(j["obs_norm"]["dim"], 6);
  EXPECT_EQ(j["obs_norm"]["count"].get<double>(), c.obs_norm.count);
  EXPECT_EQ(j["counters"]["samples"], c.samples);
  EXPECT_EQ(j["counters"]["rollouts"], 2);
  EXPECT_EQ(j["train_config"]["ppo"]["n_steps"], 2048);
  EXPECT_EQ(j["sha256"], sha256_file_hex(dir + "/a.ckpt"));
  EXPECT_EQ(j["schema_version"], kAgentCheckpointVersion);
}

TEST(Inspect, AgentCheckpointAsText) {
  const test::ScratchDir scratch("inspect_text");
  const std::string dir = scratch.path();
  save_agent_checkpoint(test::make_agent(1, 16), dir + "/g.ckpt");
  CliResult r = run_foos("inspect " + dir + "/g.ckpt", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("agent checkpoint " + dir + "/g.ckpt"));
  EXPECT_THAT(r.out, HasSubstr("role:          goalkeeper"));
  EXPECT_THAT(r.out, HasSubstr("observation:   6 floats from channels [ball, own_rods, "
                               "opponent_rods]"));
  EXPECT_THAT(r.out, HasSubstr("action:        multi_discrete {11, 11}"));
  EXPECT_THAT(r.out, HasSubstr("actor.0.weight"));
  EXPECT_THAT(r.out, HasSubstr("{16, 6}"));
  EXPECT_THAT(r.out, HasSubstr("counters:      "));
}

TEST(Inspect, LeagueShowsMembersAndMatrices) {
  const test::ScratchDir scratch("inspect_league");
  const std::string dir = scratch.path();
  const std::string league_path = dir + "/league.league";
  save_agent_checkpoint(test::make_agent(2), dir + "/s0.ckpt");
  save_agent_checkpoint(test::make_agent(1), dir + "/g0.ckpt");
  save_agent_checkpoint(test::make_agent(3), dir + "/g1.ckpt");
  LeagueCheckpoint l = test::make_league(4, 1, 2);
  l.strikers = {make_league_member(league_path, dir + "/s0.ckpt")};
  l.goalkeepers = {make_league_member(league_path, dir + "/g0.ckpt"),
                   make_league_member(league_path, dir + "/g1.ckpt")};
  save_league_checkpoint(l, league_path);
  std::filesystem::remove(dir + "/g1.ckpt");
  CliResult r = run_foos("inspect " + league_path + " --json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "league");
  EXPECT_EQ(j["iteration"], l.iteration);
  EXPECT_EQ(j["strikers"][0]["path"], "s0.ckpt");
  EXPECT_EQ(j["strikers"][0]["status"], "ok");
  EXPECT_EQ(j["goalkeepers"][1]["status"], "missing");
  ASSERT_EQ(j["goal_rate"].size(), 1u);
  EXPECT_EQ(j["goal_rate"][0][1].get<double>(), l.goal_rate[1]);
  EXPECT_EQ(j["striker_opponents"], l.striker_opponents);
  CliResult text = run_foos("inspect " + league_path, dir);
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("goal rate (row = striker, column = goalkeeper):"));
  EXPECT_THAT(text.out, HasSubstr("missing"));
}

TEST(Inspect, DamagedFileFailsWithItsName) {
  const test::ScratchDir scratch("inspect_bad");
  const std::string dir = scratch.path();
  auto bytes = serialize_agent_checkpoint(test::make_agent(1));
  bytes.resize(bytes.size() / 2);
  write_file_atomic(dir + "/half.ckpt", bytes.data(), bytes.size());
  CliResult r = run_foos("inspect " + dir + "/half.ckpt", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("foos: error: " + dir + "/half.ckpt: the file is corrupted"));
  std::ofstream(dir + "/notes.txt") << "hello, this is text";
  CliResult t = run_foos("inspect " + dir + "/notes.txt", dir);
  EXPECT_EQ(t.code, 2);
  EXPECT_THAT(t.err, HasSubstr("notes.txt: not a foos checkpoint"));
  CliResult m = run_foos("inspect " + dir + "/nope.ckpt", dir);
  EXPECT_EQ(m.code, 2);
  EXPECT_THAT(m.err, HasSubstr("nope.ckpt: cannot open"));
}

}  // namespace
}  // namespace foos
