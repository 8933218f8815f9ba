// The round-robin tournament: the batched sweep against each pair on its own, and the
// choice of every agent's strongest opponent.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "rl/agents/agent_policy.h"
#include "rl/league/tournament.h"
#include "tests/rl/small_agents.h"

namespace foos {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(Tournament, SweepEqualsEveryPairOnItsOwn) {
  // three strikers (two agents, random) and two goalkeepers (an agent, the tracker)
  std::vector<std::unique_ptr<Policy>> owned;
  owned.push_back(std::make_unique<AgentPolicy>(small_agent(Role::striker, 1), "s0", 1, true));
  owned.push_back(std::make_unique<AgentPolicy>(small_agent(Role::striker, 2), "s1", 1, true));
  owned.push_back(std::make_unique<ScriptedPolicy>(ScriptedKind::random, 4));
  owned.push_back(std::make_unique<AgentPolicy>(small_agent(Role::goalkeeper, 3), "g0", 1, true));
  owned.push_back(std::make_unique<ScriptedPolicy>(ScriptedKind::tracker, 4));
  const std::vector<Policy*> s = {owned[0].get(), owned[1].get(), owned[2].get()};
  const std::vector<Policy*> g = {owned[3].get(), owned[4].get()};
  TournamentOptions opt;
  opt.episodes_per_pair = 23;  // rounded up to 24: 12 environments per pair
  opt.seed = 5;
  opt.threads = 2;
  const TournamentResult sweep = run_tournament(game(), s, g, opt);
  const TournamentResult pairs = run_tournament_pairwise(game(), s, g, opt);
  ASSERT_EQ(sweep.pairs.size(), 6u);
  EXPECT_EQ(sweep.episodes_per_pair, 24);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) {
      const EpisodeTally &a = sweep.at(i, j), &b = pairs.at(i, j);
      EXPECT_EQ(a.episodes, 24) << i << "," << j;
      EXPECT_EQ(a.episodes, b.episodes);
      EXPECT_EQ(a.goals, b.goals) << i << "," << j;
      EXPECT_EQ(a.behind_striker, b.behind_striker) << i << "," << j;
      EXPECT_EQ(a.steps_sum, b.steps_sum) << i << "," << j;
      EXPECT_EQ(a.return_sum[1], b.return_sum[1]) << i << "," << j;
    }
  EXPECT_EQ(sweep.striker_return(), pairs.striker_return());
  // the pairs differ from each other, so a mix-up of pairs would show
  const auto ret = sweep.striker_return();
  EXPECT_NE(ret[0], ret[1]);
  EXPECT_NE(ret[0], ret[2]);
  // the sweep steps the whole batch until its longest episode ends, the pairs their own
  EXPECT_GE(sweep.env_steps, pairs.env_steps);
}

// The tally fields that a pair's play decides.
void expect_same_play(const EpisodeTally& a, const EpisodeTally& b, const char* what) {
  EXPECT_EQ(a.episodes, b.episodes) << what;
  EXPECT_EQ(a.goals, b.goals) << what;
  EXPECT_EQ(a.behind_striker, b.behind_striker) << what;
  EXPECT_EQ(a.steps_sum, b.steps_sum) << what;
  EXPECT_EQ(a.return_sum[0], b.return_sum[0]) << what;
  EXPECT_EQ(a.return_sum[1], b.return_sum[1]) << what;
}

TEST(Tournament, EveryPairPlaysTheSameBalls) {
  // common random numbers: a pair's cell is the same in every tournament that holds it,
  // wherever it stands, and two copies of one player give equal rows
  std::vector<std::unique_ptr<Policy>> owned;
  owned.push_back(std::make_unique<AgentPolicy>(small_agent(Role::striker, 1), "s0", 1, true));
  owned.push_back(std::make_unique<AgentPolicy>(small_agent(Role::striker, 2), "s1", 1, true));
  owned.push_back(std::make_unique<AgentPolicy>(small_agent(Role::striker, 1), "s0'", 1, true));
  owned.push_back(std::make_unique<ScriptedPolicy>(ScriptedKind::random, 4));
  owned.push_back(std::make_unique<AgentPolicy>(small_agent(Role::goalkeeper, 3), "g0", 1, true));
  owned.push_back(std::make_unique<ScriptedPolicy>(ScriptedKind::tracker, 4));
  Policy *s0 = owned[0].get(), *s1 = owned[1].get(), *s0c = owned[2].get();
  Policy *rnd = owned[3].get(), *g0 = owned[4].get(), *trk = owned[5].get();
  TournamentOptions opt;
  opt.episodes_per_pair = 40;
  opt.seed = 9;
  opt.threads = 2;
  const TournamentResult big = run_tournament(game(), {s0, s1, s0c, rnd}, {g0, trk}, opt);
  const TournamentResult one = run_tournament(game(), {s1}, {trk}, opt);
  const TournamentResult moved = run_tournament(game(), {rnd, s1}, {trk, g0}, opt);
  expect_same_play(big.at(1, 1), one.at(0, 0), "s1 vs tracker: 4 x 2 and 1 x 1");
  expect_same_play(big.at(1, 1), moved.at(1, 0), "s1 vs tracker: moved");
  expect_same_play(big.at(1, 0), moved.at(1, 1), "s1 vs g0: moved");
  expect_same_play(big.at(3, 1), moved.at(0, 0), "random vs tracker: moved");
  for (int j = 0; j < 2; ++j) expect_same_play(big.at(0, j), big.at(2, j), "a copy's row");
  // the players still differ, so the equalities above are not of empty play
  EXPECT_NE(big.at(0, 1).steps_sum, big.at(1, 1).steps_sum);
  EXPECT_GT(big.at(3, 1).episodes, 0);
}

TEST(Tournament, StrongestOpponentIsTheWorstResultWithTiesToTheLowestIndex) {
  // rows: strikers, columns: goalkeepers (striker's mean return)
  const std::vector<double> m = {
      0.5, -0.2, -0.2,  // striker 0: goalkeepers 1 and 2 tie at its lowest: 1
      0.1, 0.3,  -0.4,  // striker 1: goalkeeper 2
      0.9, 0.3,  0.2,   // striker 2: goalkeeper 2
  };
  const OpponentChoice c = strongest_opponents(m, 3, 3);
  EXPECT_THAT(c.striker_opponents, ElementsAre(1, 2, 2));
  // goalkeeper j: the striker with the highest return in column j (ties: the lowest index)
  EXPECT_THAT(c.goalkeeper_opponents, ElementsAre(2, 1, 2));
  const OpponentChoice all_tied = strongest_opponents(std::vector<double>(4, 0.0), 2, 2);
  EXPECT_THAT(all_tied.striker_opponents, ElementsAre(0, 0));
  EXPECT_THAT(all_tied.goalkeeper_opponents, ElementsAre(0, 0));
  EXPECT_THROW(strongest_opponents(m, 2, 3), std::invalid_argument);
  // the k strongest, strongest first: striker 0's row ties 1 and 2 (lower index first),
  // then 0; goalkeeper 0's column: strikers 2 (0.9), 0 (0.5)
  const OpponentChoice two = strongest_opponents(m, 3, 3, 2);
  EXPECT_THAT(two.striker_opponents, ElementsAre(1, 2, 2, 0, 2, 1));
  EXPECT_THAT(two.goalkeeper_opponents, ElementsAre(2, 0, 1, 2, 2, 0));
  const OpponentChoice three = strongest_opponents(m, 3, 3, 3);
  EXPECT_THAT(
      std::vector<int>(three.striker_opponents.begin(), three.striker_opponents.begin() + 3),
      ElementsAre(1, 2, 0));
  EXPECT_THROW(strongest_opponents(m, 3, 3, 4), std::invalid_argument);
  EXPECT_THROW(strongest_opponents(m, 3, 3, 0), std::invalid_argument);
}

TEST(Tournament, BadInputFailsClearly) {
  ScriptedPolicy p(ScriptedKind::idle, 1);
  TournamentOptions opt;
  try {
    run_tournament(game(), {}, {&p}, opt);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("at least one striker and one goalkeeper"));
  }
  opt.episodes_per_pair = 0;
  EXPECT_THROW(run_tournament(game(), {&p}, {&p}, opt), std::invalid_argument);
  opt.episodes_per_pair = 2;
  EXPECT_THROW(run_tournament(game(), {&p}, {nullptr}, opt), std::invalid_argument);
  EXPECT_THROW(run_tournament(EnvConfig{}, {&p}, {&p}, opt), std::invalid_argument);  // no game
}

}  // namespace
}  // namespace foos
