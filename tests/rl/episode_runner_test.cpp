// The episode runner: many matches in one batch give, match by match, what each match
// gives alone (every environment driven by its own pair, each policy acting once per step
// over all the environments it plays), and its counting.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <vector>

#include "rl/agents/agent_policy.h"
#include "rl/agents/episode_runner.h"
#include "tests/rl/small_agents.h"

namespace foos {
namespace {

using ::testing::HasSubstr;

// Counts the calls and rows a policy gets, around another policy.
class Counting : public Policy {
 public:
  explicit Counting(std::unique_ptr<Policy> p) : p_(std::move(p)) {}
  std::string name() const override { return p_->name(); }
  bool needs_observations() const override { return p_->needs_observations(); }
  ActionKind action_kind() const override { return p_->action_kind(); }
  void act(const ActRequest& req, int32_t* bins, float* actions) override {
    ++calls;
    rows += req.rows;
    p_->act(req, bins, actions);
  }
  int calls = 0;
  long rows = 0;

 private:
  std::unique_ptr<Policy> p_;
};

// Two strikers (a deterministic agent, the tracker) against two goalkeepers (a
// deterministic agent, random): the four pairs, 10 environments each, in one batch.
struct League {
  std::unique_ptr<Counting> strikers[2], keepers[2];
  League() {
    strikers[0] = std::make_unique<Counting>(
        std::make_unique<AgentPolicy>(small_agent(Role::striker, 1), "s0", 11, true));
    strikers[1] =
        std::make_unique<Counting>(std::make_unique<ScriptedPolicy>(ScriptedKind::tracker, 5));
    keepers[0] = std::make_unique<Counting>(
        std::make_unique<AgentPolicy>(small_agent(Role::goalkeeper, 2), "k0", 12, true));
    keepers[1] =
        std::make_unique<Counting>(std::make_unique<ScriptedPolicy>(ScriptedKind::random, 5));
  }
  Match match(int k) const {
    return Match(10 * k, 10)
        .set(Role::striker, strikers[k / 2].get())
        .set(Role::goalkeeper, keepers[k % 2].get());
  }
};

std::vector<uint32_t> slice_bits(const BatchEnv& env, int begin, int count) {
  std::vector<uint32_t> bits;
  BatchState::visit(env.state(), [&](const char*, const auto& a) {
    for (int i = begin; i < begin + count; ++i) {
      uint32_t b;
      std::memcpy(&b, &a[i], sizeof b);
      bits.push_back(b);
    }
  });
  return bits;
}

void expect_same(const EpisodeTally& a, const EpisodeTally& b, int k) {
  EXPECT_EQ(a.episodes, b.episodes) << "match " << k;
  EXPECT_EQ(a.goals, b.goals) << "match " << k;
  EXPECT_EQ(a.behind_striker, b.behind_striker) << "match " << k;
  EXPECT_EQ(a.stopped, b.stopped) << "match " << k;
  EXPECT_EQ(a.timeouts, b.timeouts) << "match " << k;
  EXPECT_EQ(a.steps_sum, b.steps_sum) << "match " << k;
  EXPECT_EQ(a.return_sum[0], b.return_sum[0]) << "match " << k;
  EXPECT_EQ(a.return_sum[1], b.return_sum[1]) << "match " << k;
}

TEST(EpisodeRunner, MatchesInOneBatchEqualEachMatchAlone) {
  const int steps = 500;
  League all;
  BatchEnv env(game(), 40, 77, 2);
  EpisodeRunner runner(env, {all.match(0), all.match(1), all.match(2), all.match(3)});
  runner.reset();
  for (int t = 0; t < steps; ++t) runner.play_step();
  // each policy acted once per step, on all 20 environments it plays
  for (const auto* p :
       {all.strikers[0].get(), all.strikers[1].get(), all.keepers[0].get(), all.keepers[1].get()}) {
    EXPECT_EQ(p->calls, steps) << p->name();
    EXPECT_EQ(p->rows, 20L * steps) << p->name();
  }
  int64_t episodes = 0;
  for (int k = 0; k < 4; ++k) {
    // the same match alone, at the same environment indices of a batch of the same seed
    League one;
    BatchEnv env1(game(), 40, 77, 1);
    EpisodeRunner alone(env1, {one.match(k)});
    alone.reset();
    for (int t = 0; t < steps; ++t) alone.play_step();
    EXPECT_GT(runner.tally(k).episodes, 10) << "match " << k;
    expect_same(runner.tally(k), alone.tally(0), k);
    EXPECT_EQ(slice_bits(env, 10 * k, 10), slice_bits(env1, 10 * k, 10)) << "match " << k;
    episodes += runner.tally(k).episodes;
  }
  EXPECT_EQ(runner.total().episodes, episodes);
  // different pairs play differently (the test would pass trivially otherwise)
  EXPECT_NE(runner.tally(0).steps_sum, runner.tally(3).steps_sum);
}

TEST(EpisodeRunner, QuotaCountsTheFirstEpisodesOfEveryEnvironment) {
  ScriptedPolicy striker(ScriptedKind::random, 3), keeper(ScriptedKind::tracker, 3);
  BatchEnv env(game(), 16, 5, 1);
  RunnerOptions opt;
  opt.episodes_per_env = 3;
  EpisodeRunner runner(
      env, {Match(0, 16).set(Role::striker, &striker).set(Role::goalkeeper, &keeper)}, opt);
  runner.reset();
  std::vector<int> ended(16, 0);
  int64_t steps_sum = 0;
  while (!runner.quota_met()) {
    runner.play_step();
    for (const EndedEpisode& e : runner.ended()) {
      ++ended[size_t(e.env)];
      steps_sum += e.steps;
      // zero-sum game rewards (eq. 8): the two rods' returns cancel
      EXPECT_NEAR(e.returns[0], -e.returns[1], 1e-4);
    }
  }
  for (int n : ended) EXPECT_EQ(n, 3);
  EXPECT_EQ(runner.tally(0).episodes, 48);
  EXPECT_EQ(runner.tally(0).steps_sum, steps_sum);
  const EpisodeTally& t = runner.tally(0);
  EXPECT_EQ(t.goals + t.behind_striker + t.stopped + t.timeouts, t.episodes);
}

TEST(EpisodeRunner, BadMatchesFailClearly) {
  ScriptedPolicy p(ScriptedKind::idle, 1);
  BatchEnv env(game(), 8, 1, 1);
  try {
    EpisodeRunner r(env, {Match(0, 5).set(Role::striker, &p).set(Role::goalkeeper, &p),
                          Match(4, 4).set(Role::striker, &p).set(Role::goalkeeper, &p)});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("environment 4 is in matches 0 and 1"));
  }
  EXPECT_THROW(EpisodeRunner(env, {Match(6, 4).set(Role::striker, &p).set(Role::goalkeeper, &p)}),
               std::invalid_argument);
  EXPECT_THROW(EpisodeRunner(env, {Match(0, 0).set(Role::striker, &p).set(Role::goalkeeper, &p)}),
               std::invalid_argument);
}

}  // namespace
}  // namespace foos
