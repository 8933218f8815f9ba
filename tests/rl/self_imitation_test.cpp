// The self-imitation store (rl/train/self_imitation.h): which episodes it keeps, their discounted
// returns, its first-in first-out bound, the state a resume restores, and that its update
// pulls the policy towards a stored action.
#include "rl/train/self_imitation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace foos {
namespace {

constexpr int E = 2, D = 3, K = 2;

// One step of both environments: observation rows filled with `v`, bins (v, v + 1).
struct Step {
  float obs[E * D];
  int32_t bins[E * K];
  float rew[E], raw[E];
  uint8_t term[E] = {0, 0}, trunc[E] = {0, 0};
  Step(float v, float r0, float r1) {
    for (float& o : obs) o = v;
    for (int e = 0; e < E; ++e) bins[e * K] = int32_t(v), bins[e * K + 1] = int32_t(v) + 1;
    rew[0] = raw[0] = r0;
    rew[1] = raw[1] = r1;
  }
  void record(SelfImitation& s) const { s.record(obs, bins, nullptr, rew, raw, term, trunc); }
};

TrainConfig config(int buffer_steps = 100, double gamma = 0.9) {
  TrainConfig c;
  c.sil_updates = 1;
  c.sil_buffer_steps = buffer_steps;
  c.sil_min_return = 0.5;
  c.minibatch_size = 512;
  c.gamma = gamma;
  return c;
}

TEST(SelfImitation, KeepsTheStepsOfEpisodesThatPaidOffWithDiscountedReturns) {
  SelfImitation s(config(), E, D, K, true);
  // env 0: rewards 0, 0, 1 then a terminal step (a goal): kept; env 1: rewards summing to
  // 0.3, terminal: below min_return, not kept
  Step(1, 0.0f, 0.1f).record(s);
  Step(2, 0.0f, 0.1f).record(s);
  Step last(3, 1.0f, 0.1f);
  last.term[0] = last.term[1] = 1;
  last.record(s);
  ASSERT_EQ(s.size(), 3);
  const auto j = s.state();
  SelfImitation r(config(), E, D, K, true);
  r.restore(j);
  EXPECT_EQ(r.size(), 3);
  EXPECT_EQ(r.state(), j);
  // a truncated episode has no return: dropped, however much it earned
  Step t(4, 5.0f, 0.0f);
  t.trunc[0] = 1;
  t.record(s);
  Step after(5, 0.0f, 0.0f);
  after.term[0] = 1;
  after.record(s);  // env 0's next episode: one step, return 0, not kept
  EXPECT_EQ(s.size(), 3);
}

TEST(SelfImitation, TheStoreIsBoundedFirstInFirstOut) {
  SelfImitation s(config(5), E, D, K, true);
  for (int ep = 0; ep < 4; ++ep) {
    Step a(float(ep), 0.0f, 0.0f);
    a.record(s);
    Step b(float(ep), 1.0f, 0.0f);
    b.term[0] = 1;
    b.record(s);
  }
  EXPECT_EQ(s.size(), 5);  // 4 episodes of 2 steps, the oldest 3 steps dropped
}

TEST(SelfImitation, TheUpdatePullsThePolicyTowardsAStoredAction) {
  NetSpec spec;
  spec.obs_dim = D;
  spec.head = HeadKind::multi_discrete;
  spec.nvec = {5, 5};
  spec.actor_layers = {8};
  spec.critic_layers = {8};
  ActorCritic<float> net(spec);
  Rng rng(3);
  net.init(rng, true);
  Adam adam(net.num_params());
  const ObsNormalizer norm(D, false);  // identity
  TrainConfig c = config(100, 0.99);
  c.sil_updates = 50;
  c.minibatch_size = 4;
  c.learning_rate = 1e-2;
  SelfImitation s(c, E, D, K, true);
  Step goal(1, 1.0f, 0.0f);  // bins (1, 2) at observation (1, 1, 1), return 1
  goal.term[0] = 1;
  goal.record(s);
  ASSERT_EQ(s.size(), 1);
  auto logp = [&] {
    std::vector<float> o(D, 1.0f);
    MinibatchView<float> mb;
    mb.M = 1;
    mb.obs = o.data();
    const int32_t bins[K] = {1, 2};
    mb.act_bins = bins;
    return -net.bc_loss(mb, 0.0, false, false).nll;  // log pi(a | s)
  };
  const double before = logp();
  const SilMetrics m = s.update(net, adam, rng, norm);
  EXPECT_GT(m.positive_fraction, 0.0);
  EXPECT_GT(logp(), before);
}

}  // namespace
}  // namespace foos
