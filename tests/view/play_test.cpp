// foos play counts every environment's first ceil(N / envs) episodes, as the tournament
// counts its two per environment: between scripted policies both give the same numbers
// with the same seed and batch; the Wilson interval is the textbook one.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>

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

struct Matchup {  // in the game: the tournament plays nothing else
  const char* striker;
  const char* keeper;
  int envs;
  long seed;
};

class PlayVsTournament : public ::testing::TestWithParam<Matchup> {};

// A tournament of one pair plays episodes_per_pair / 2 environments numbered from 0, two
// episodes each; foos play with that many environments and episodes plays the same balls.
TEST_P(PlayVsTournament, SameCountsAsTheTournament) {
  const Matchup m = GetParam();
  const int episodes = 2 * m.envs;
  const auto play = run_json(
      fmt::format("play --striker {} --goalkeeper {} --task game --envs {} --episodes {} --seed {} "
                  "--threads 2 --json",
                  m.striker, m.keeper, m.envs, episodes, m.seed));
  const auto t = run_json(fmt::format(
      "tournament --strikers {} --goalkeepers {} --episodes {} --seed {} --threads 2 --json",
      m.striker, m.keeper, episodes, m.seed));
  const auto& pair = t["pairs"][0];
  EXPECT_EQ(play["episodes"].get<long>(), episodes);  // exactly two per environment
  EXPECT_EQ(play["episodes"].get<long>(), pair["episodes"].get<long>());
  EXPECT_DOUBLE_EQ(play["goal_rate"].get<double>(), pair["goal_rate"].get<double>());
  EXPECT_DOUBLE_EQ(play["mean_episode_steps"].get<double>(),
                   pair["mean_episode_steps"].get<double>());
  EXPECT_DOUBLE_EQ(play["behind_striker_rate"].get<double>(),
                   pair["behind_striker_rate"].get<double>());
  const auto ci = play["goal_rate_ci95"];
  EXPECT_LE(ci[0].get<double>(), play["goal_rate"].get<double>());
  EXPECT_GE(ci[1].get<double>(), play["goal_rate"].get<double>());
}

INSTANTIATE_TEST_SUITE_P(Scripted, PlayVsTournament,
                         ::testing::Values(Matchup{"tracker", "idle", 16, 1},
                                           Matchup{"random", "tracker", 32, 7},
                                           Matchup{"tracker", "tracker", 7, 3}),
                         [](const ::testing::TestParamInfo<Matchup>& i) {
                           return std::string(i.param.striker) + "_vs_" + i.param.keeper;
                         });

// Stopping once N episodes have ended would count the short ones more often than the long
// ones still running then (a quick goal ends first): with a few episodes per environment
// the goal rate came out far above the tournament's. Every environment counts as many.
TEST(Play, CountsTheSameNumberOfEpisodesInEveryEnvironment) {
  for (const auto& [envs, episodes, counted] :
       {std::tuple{16, 40, 48}, std::tuple{16, 48, 48}, std::tuple{5, 1, 5}}) {
    const auto r = run_json(fmt::format(
        "play --striker tracker --goalkeeper none --task striker --envs {} --episodes {} "
        "--seed 1 --threads 1 --json",
        envs, episodes));
    EXPECT_EQ(r["episodes"].get<long>(), counted) << envs << " x " << episodes;
  }
}

TEST(Play, WilsonIntervalMatchesTheFormula) {
  double lo, hi;
  // k = 43, n = 200: p = 0.215; textbook Wilson 95%: [0.16372, 0.27702].
  wilson_interval(43, 200, &lo, &hi);
  EXPECT_NEAR(lo, 0.163719, 1e-5);
  EXPECT_NEAR(hi, 0.277023, 1e-5);
  wilson_interval(0, 10, &lo, &hi);
  EXPECT_DOUBLE_EQ(lo, 0.0);
  EXPECT_NEAR(hi, 0.27754, 1e-4);
  for (long n : {7, 10, 14, 1000}) {  // exactly 0 and 1 at the ends, whatever the rounding
    wilson_interval(0, n, &lo, &hi);
    EXPECT_EQ(lo, 0.0) << n;
    wilson_interval(n, n, &lo, &hi);
    EXPECT_EQ(hi, 1.0) << n;
  }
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
