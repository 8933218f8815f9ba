// foos play between scripted policies counts exactly what foos sim counts with the same
// seed, batch size and number of steps; the Wilson interval is the textbook one.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "rl/agents/play.h"
#include "view/replay.h"

namespace foos {
namespace {

nlohmann::json run_json(const std::string& args) {
  const std::string cmd = std::string(FOOS_BIN) + " " + args;
  FILE* p = popen(cmd.c_str(), "r");
  EXPECT_NE(p, nullptr) << cmd;
  std::string out;
  std::array<char, 4096> buf;
  while (p && std::fgets(buf.data(), int(buf.size()), p)) out += buf.data();
  const int rc = p ? pclose(p) : -1;
  EXPECT_EQ(rc, 0) << cmd << "\n" << out;
  return nlohmann::json::parse(out);
}

struct Matchup {
  const char* striker;
  const char* keeper;
  const char* task;
  int envs;
  long seed;
};

class PlayVsSim : public ::testing::TestWithParam<Matchup> {};

TEST_P(PlayVsSim, SameCountsAsFoosSim) {
  const Matchup m = GetParam();
  const std::string common =
      fmt::format(" --striker {} --goalkeeper {} --task {} --envs {} --seed {} --threads 2",
                  m.striker, m.keeper, m.task, m.envs, m.seed);
  const auto play = run_json("play --episodes 300 --json" + common);
  const long steps = play["steps"].get<long>();
  const auto sim = run_json(fmt::format("sim --steps {}", steps) + common);
  EXPECT_GE(play["episodes"].get<long>(), 300);
  for (const char* k : {"episodes", "goals", "behind_striker", "stopped", "timeouts"})
    EXPECT_EQ(play[k].get<long>(), sim[k].get<long>()) << k;
  EXPECT_DOUBLE_EQ(play["goal_rate"].get<double>(), sim["goal_rate"].get<double>());
  EXPECT_DOUBLE_EQ(play["mean_episode_steps"].get<double>(),
                   sim["mean_episode_steps"].get<double>());
  EXPECT_DOUBLE_EQ(play["behind_striker_rate"].get<double>(),
                   double(sim["behind_striker"].get<long>()) / double(sim["episodes"].get<long>()));
  const auto ci = play["goal_rate_ci95"];
  EXPECT_LE(ci[0].get<double>(), play["goal_rate"].get<double>());
  EXPECT_GE(ci[1].get<double>(), play["goal_rate"].get<double>());
}

INSTANTIATE_TEST_SUITE_P(Scripted, PlayVsSim,
                         ::testing::Values(Matchup{"tracker", "none", "striker", 16, 1},
                                           Matchup{"random", "tracker", "game", 32, 7},
                                           Matchup{"tracker", "tracker", "game", 7, 3}),
                         [](const ::testing::TestParamInfo<Matchup>& i) {
                           return std::string(i.param.striker) + "_vs_" + i.param.keeper + "_" +
                                  i.param.task;
                         });

TEST(Play, WilsonIntervalMatchesTheFormula) {
  double lo, hi;
  // k = 43, n = 200: p = 0.215; textbook Wilson 95%: [0.16372, 0.27702].
  wilson_interval(43, 200, &lo, &hi);
  EXPECT_NEAR(lo, 0.163719, 1e-5);
  EXPECT_NEAR(hi, 0.277023, 1e-5);
  wilson_interval(0, 10, &lo, &hi);
  EXPECT_DOUBLE_EQ(lo, 0.0);
  EXPECT_NEAR(hi, 0.27754, 1e-4);
}

TEST(Play, RecordsTheRequestedEnvironments) {
  PlayOptions o;
  o.striker = "tracker";
  o.goalkeeper = "random";
  o.task = "game";
  o.episodes = 40;
  o.envs = 8;
  const std::string path = ::testing::TempDir() + "play_record.foosreplay";
  const RecordedPlay rp = run_recorded_play(o, path, 3);
  const PlayResult& r = rp.result;
  EXPECT_EQ(rp.replay.tracks.size(), 3u);
  const Replay back = load_replay(path);
  ASSERT_EQ(back.tracks.size(), 3u);
  EXPECT_EQ(back.tracks[2].env, 2);
  EXPECT_GE(back.tracks[0].steps.size(), size_t(r.steps));
  EXPECT_EQ(back.striker_policy, "tracker");
  EXPECT_EQ(back.goalkeeper_policy, "random");
  std::remove(path.c_str());
  EXPECT_THROW(run_recorded_play(o, path, 9), std::invalid_argument);  // 8 environments
}

TEST(Play, BadPoliciesFailClearly) {
  PlayOptions o;
  o.striker = "champion";
  EXPECT_THROW(run_play(o), std::invalid_argument);
  o.striker = "tracker";
  o.goalkeeper = "none";
  o.task = "game";
  EXPECT_THROW(run_play(o), std::invalid_argument);
}

}  // namespace
}  // namespace foos
