// Unit tests of the PPO maths: gradients, losses, GAE, normalisers, distributions, Adam,
// determinism and two tiny tasks PPO must solve.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

#include "rl/nets/actor_critic.h"
#include "rl/nets/adam.h"
#include "rl/nets/normalizer.h"
#include "rl/nets/rng.h"
#include "rl/train/ppo.h"

namespace foos {
namespace {

// A random minibatch for a net whose current outputs define the "old" policy, perturbed so
// that some ratios and some values fall outside the clip ranges.
struct Batch {
  int M;
  std::vector<double> obs, act_values, old_logp, old_values, adv, ret;
  std::vector<int32_t> act_bins;
  MinibatchView<double> view() const {
    MinibatchView<double> v;
    v.M = M;
    v.obs = obs.data();
    v.act_bins = act_bins.empty() ? nullptr : act_bins.data();
    v.act_values = act_values.empty() ? nullptr : act_values.data();
    v.old_logp = old_logp.data();
    v.old_values = old_values.data();
    v.advantages = adv.data();
    v.returns = ret.data();
    return v;
  }
};

Batch make_batch(ActorCritic<double>& net, int M, Rng& rng) {
  const NetSpec& s = net.spec();
  Batch b;
  b.M = M;
  b.obs.resize(size_t(M) * s.obs_dim);
  for (auto& o : b.obs) o = 2 * rng.uniform() - 1;
  const int K = s.action_components();
  std::vector<double> logp(M), vals(M);
  if (s.head == HeadKind::multi_discrete) {
    b.act_bins.resize(size_t(M) * K);
    net.act(b.obs.data(), M, rng, false, b.act_bins.data(), nullptr, logp.data(), vals.data());
  } else {
    b.act_values.resize(size_t(M) * K);
    net.act(b.obs.data(), M, rng, false, nullptr, b.act_values.data(), logp.data(), vals.data());
  }
  for (int j = 0; j < M; ++j) {
    // ratios exp(-u) with u in [-0.5, 0.5] (about half clipped at e = 0.2), values off by
    // up to 0.5 (about half clipped at 0.2)
    b.old_logp.push_back(logp[j] + (rng.uniform() - 0.5));
    b.old_values.push_back(vals[j] + (rng.uniform() - 0.5));
    b.adv.push_back(rng.normal());
    b.ret.push_back(vals[j] + rng.normal());
  }
  return b;
}

// A tiny network for the gradient checks. Orthogonal init makes the action head tiny (gain
// 0.01): it is scaled up so that the logits/means vary and every term of a loss has a
// non-trivial gradient.
ActorCritic<double> check_net(HeadKind head, Rng& rng) {
  NetSpec spec;
  spec.obs_dim = 3;
  spec.head = head;
  spec.nvec = {3, 4};
  spec.action_dim = 2;
  spec.actor_layers = {5, 4};
  spec.critic_layers = {4};
  spec.log_std_init = -0.3;
  ActorCritic<double> net(spec);
  net.init(rng, true);
  const auto& head_layer = net.actor().layers().back();
  for (std::ptrdiff_t i = head_layer.w; i < head_layer.b; ++i) net.params[i] *= 100.0;
  return net;
}

// The loss over `b`, its gradient accumulated into net.grads from zero.
PpoLossTerms loss_and_gradient(ActorCritic<double>& net, const Batch& b, const PpoLossConfig& cfg) {
  std::fill(net.grads.begin(), net.grads.end(), 0.0);
  return net.ppo_loss(b.view(), cfg, true, false);
}

void gradient_check(HeadKind head) {
  Rng rng(7);
  ActorCritic<double> net = check_net(head, rng);
  Batch b = make_batch(net, 9, rng);
  const PpoLossConfig cfg{
      .clip_range = 0.2, .clip_range_vf = 0.2, .ent_coef = 0.05, .vf_coef = 0.7};
  const PpoLossTerms t0 = loss_and_gradient(net, b, cfg);
  ASSERT_GT(t0.clip_fraction, 0.0);  // the clipped branch is exercised
  ASSERT_LT(t0.clip_fraction, 1.0);
  const auto analytic = net.grads;
  const double h = 1e-6;
  int nonzero = 0;
  for (size_t i = 0; i < net.params.size(); ++i) {
    const double p = net.params[i];
    net.params[i] = p + h;
    const double lp = net.ppo_loss(b.view(), cfg, false, false).loss;
    net.params[i] = p - h;
    const double lm = net.ppo_loss(b.view(), cfg, false, false).loss;
    net.params[i] = p;
    const double fd = (lp - lm) / (2 * h);
    EXPECT_NEAR(analytic[i], fd, 1e-7 + 1e-5 * std::abs(fd)) << "parameter " << i;
    if (std::abs(analytic[i]) > 1e-6) ++nonzero;
  }
  std::ptrdiff_t real = 0;
  for (const ParamInfo& p : net.layout()) real += p.size;
  EXPECT_GT(nonzero, int(real) / 2);  // the alignment padding has no gradient
  EXPECT_LE(nonzero, int(real));
}

TEST(PpoGradient, MultiDiscreteMatchesFiniteDifferences) {
  gradient_check(HeadKind::multi_discrete);
}
TEST(PpoGradient, GaussianMatchesFiniteDifferences) {
  gradient_check(HeadKind::continuous);
}

// Self-imitation (ActorCritic::sil_loss): the weight (R - V)+ is held constant in the policy
// term, so the actor's gradient is that of the policy term and the critic's that of
// value_coef times the value term; both against central differences, for both heads.
void sil_gradient_check(HeadKind head) {
  Rng rng(11);
  ActorCritic<double> net = check_net(head, rng);
  Batch b = make_batch(net, 12, rng);  // returns = values + N(0, 1): about half pull
  const double value_coef = 0.3;
  const auto t0 = net.sil_loss(b.view(), value_coef, true);
  ASSERT_GT(t0.positive_fraction, 0.0);
  ASSERT_LT(t0.positive_fraction, 1.0);
  const auto analytic = net.grads;
  const std::ptrdiff_t c0 = net.critic().param_begin(), c1 = net.critic().param_end();
  const double h = 1e-6;
  int nonzero = 0;
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(net.params.size()); ++i) {
    const bool critic = i >= c0 && i < c1;
    auto loss = [&] {
      const auto t = net.sil_loss(b.view(), value_coef, false);
      return critic ? value_coef * t.value_loss : t.policy_loss;
    };
    const double p = net.params[size_t(i)];
    net.params[size_t(i)] = p + h;
    const double lp = loss();
    net.params[size_t(i)] = p - h;
    const double lm = loss();
    net.params[size_t(i)] = p;
    const double fd = (lp - lm) / (2 * h);
    EXPECT_NEAR(analytic[size_t(i)], fd, 1e-7 + 1e-5 * std::abs(fd)) << "parameter " << i;
    if (std::abs(analytic[size_t(i)]) > 1e-6) ++nonzero;
  }
  EXPECT_GT(nonzero, 10);
  // steps whose return is below the critic's value do not pull: all returns far below
  for (auto& r : b.ret) r -= 100;
  const auto none = net.sil_loss(b.view(), value_coef, true);
  EXPECT_EQ(none.positive_fraction, 0.0);
  EXPECT_EQ(none.policy_loss, 0.0);
  for (double g : net.grads) EXPECT_EQ(g, 0.0);
}

TEST(SilGradient, MultiDiscreteMatchesFiniteDifferences) {
  sil_gradient_check(HeadKind::multi_discrete);
}
TEST(SilGradient, GaussianMatchesFiniteDifferences) {
  sil_gradient_check(HeadKind::continuous);
}

TEST(PpoGradient, FloatAndParallelAgreeWithDouble) {
  NetSpec spec;
  spec.obs_dim = 4;
  spec.actor_layers = {16, 16};
  spec.critic_layers = {16, 16};
  ActorCritic<double> d(spec);
  Rng rng(3);
  d.init(rng, true);
  Batch b = make_batch(d, 32, rng);
  ActorCritic<float> f(spec);
  for (size_t i = 0; i < d.params.size(); ++i) f.params[i] = float(d.params[i]);
  std::vector<float> obs(b.obs.begin(), b.obs.end()), lp(b.old_logp.begin(), b.old_logp.end()),
      ov(b.old_values.begin(), b.old_values.end()), adv(b.adv.begin(), b.adv.end()),
      ret(b.ret.begin(), b.ret.end());
  MinibatchView<float> v{b.M,       obs.data(), b.act_bins.data(), nullptr,
                         lp.data(), ov.data(),  adv.data(),        ret.data()};
  PpoLossConfig cfg;
  cfg.ent_coef = 0.01;
  std::fill(d.grads.begin(), d.grads.end(), 0.0);
  const double ld = d.ppo_loss(b.view(), cfg, true, false).loss;
  std::fill(f.grads.begin(), f.grads.end(), 0.0f);
  const double ls = f.ppo_loss(v, cfg, true, false).loss;
  const auto serial = f.grads;
  std::fill(f.grads.begin(), f.grads.end(), 0.0f);
  const double lpar = f.ppo_loss(v, cfg, true, true).loss;
  EXPECT_EQ(ls, lpar);
  EXPECT_EQ(serial, f.grads);  // the two tasks write disjoint ranges: bit-identical
  EXPECT_NEAR(ls, ld, 1e-5 * (1 + std::abs(ld)));
  for (size_t i = 0; i < d.grads.size(); ++i)
    EXPECT_NEAR(f.grads[i], d.grads[i], 2e-4 * (1e-2 + std::abs(d.grads[i]))) << i;
}

// A linear actor and critic (no hidden layer) with zero weights: the logits and the value
// are the biases, so every loss term can be derived by hand.
TEST(PpoLoss, HandDerivedValuesOnATinyBatch) {
  NetSpec spec;
  spec.obs_dim = 1;
  spec.nvec = {2};
  spec.actor_layers = {};
  spec.critic_layers = {};
  ActorCritic<double> net(spec);
  const auto& al = net.actor().layers()[0];
  const auto& cl = net.critic().layers()[0];
  net.params[al.b + 0] = 0.0;
  net.params[al.b + 1] = std::log(3.0);  // p = (1/4, 3/4)
  net.params[cl.b] = 0.5;                // V = 0.5
  Batch b;
  b.M = 2;
  b.obs = {0.3, -0.7};
  b.act_bins = {0, 1};
  b.old_logp = {std::log(0.25) - std::log(1.5), std::log(0.75)};  // ratios 1.5 and 1
  b.old_values = {0.0, 0.4};  // V - old = 0.5 (clipped to 0.2) and 0.1
  b.adv = {1.0, 3.0};         // normalised: mean 2, unbiased std sqrt(2)
  b.ret = {1.0, 0.0};
  PpoLossConfig cfg{.clip_range = 0.2, .clip_range_vf = 0.2, .ent_coef = 0.01, .vf_coef = 0.5};
  const PpoLossTerms t = loss_and_gradient(net, b, cfg);
  const double a0 = -1.0 / (std::sqrt(2.0) + 1e-8), a1 = -a0;
  // sample 0: min(a0 1.5, a0 1.2) = 1.5 a0; sample 1: a1
  const double pg = -(1.5 * a0 + a1) / 2;
  const double H = -(0.25 * std::log(0.25) + 0.75 * std::log(0.75));
  const double vl = ((1.0 - 0.2) * (1.0 - 0.2) + (0.0 - 0.5) * (0.0 - 0.5)) / 2;
  EXPECT_NEAR(t.policy_loss, pg, 1e-12);
  EXPECT_NEAR(t.clip_fraction, 0.5, 1e-12);
  EXPECT_NEAR(t.approx_kl, (0.5 - std::log(1.5)) / 2, 1e-12);
  EXPECT_NEAR(t.entropy_loss, -H, 1e-12);
  EXPECT_NEAR(t.value_loss, vl, 1e-12);
  EXPECT_NEAR(t.loss, pg - 0.01 * H + 0.5 * vl, 1e-12);
  // value bias: only sample 1 is unclipped: 0.5 * (-2 (0 - 0.5)) / 2
  EXPECT_NEAR(net.grads[cl.b], 0.25, 1e-12);
  // logit 0 bias: g_logp (onehot - p) + g_ent dH/dz, g_logp_j = -A_j r_j / M (s1 <= s2)
  const double g0 = -a0 * 1.5 / 2, g1 = -a1 * 1.0 / 2;
  const double dH0 = -0.25 * (std::log(0.25) + H);
  const double dz0 = g0 * (1 - 0.25) + g1 * (0 - 0.25) + 2 * (-0.01 / 2) * dH0;
  EXPECT_NEAR(net.grads[al.b + 0], dz0, 1e-12);
  EXPECT_NEAR(net.grads[al.b + 1], -dz0, 1e-12);  // logits' gradients sum to zero
  // the weights see obs * the bias gradient of each sample; without value clipping sample 0
  // contributes to the value weight too
  cfg.clip_range_vf = 0;
  const PpoLossTerms u = loss_and_gradient(net, b, cfg);
  EXPECT_NEAR(u.value_loss, (0.25 + 0.25) / 2, 1e-12);
  EXPECT_NEAR(net.grads[cl.w], 0.5 * (-2 * 0.5 * 0.3 - 2 * -0.5 * -0.7) / 2, 1e-12);
}

TEST(Distributions, MultiDiscreteLogProbAndEntropyMatchClosedForm) {
  MultiDiscreteHead<double> h({3, 2});
  h.reserve(2);
  std::vector<double> z = {0.1, -1.0, 2.0, 0.5, 0.5, /*col 1*/ 3.0, 0.0, 0.0, -2.0, 1.0};
  Eigen::Map<const Eigen::MatrixXd> zm(z.data(), 5, 2);
  h.prepare(zm);
  std::vector<int32_t> a = {2, 1, 0, 0};
  double lp[2], ent[2];
  h.logp_entropy(a.data(), 2, lp, ent);
  for (int j = 0; j < 2; ++j) {
    double lpr = 0, hr = 0;
    for (auto [o, n] : {std::pair{0, 3}, std::pair{3, 2}}) {
      double s = 0;
      for (int i = 0; i < n; ++i) s += std::exp(z[j * 5 + o + i]);
      for (int i = 0; i < n; ++i) {
        const double p = std::exp(z[j * 5 + o + i]) / s;
        hr -= p * std::log(p);
      }
      lpr += std::log(std::exp(z[j * 5 + o + a[j * 2 + (o ? 1 : 0)]]) / s);
    }
    EXPECT_NEAR(lp[j], lpr, 1e-12);
    EXPECT_NEAR(ent[j], hr, 1e-12);
  }
}

TEST(Distributions, GaussianLogProbAndEntropyMatchClosedForm) {
  GaussianHead<double> g(2);
  std::vector<double> mu = {0.2, -0.4, 1.0, 0.0}, act = {0.5, 0.1, -2.0, 3.0};
  const double ls[2] = {-0.5, 0.3};
  double lp[2], ent[2];
  Eigen::Map<const Eigen::MatrixXd> m(mu.data(), 2, 2), a(act.data(), 2, 2);
  g.logp_entropy(m, ls, a, lp, ent);
  for (int j = 0; j < 2; ++j) {
    double lr = 0, hr = 0;
    for (int d = 0; d < 2; ++d) {
      const double s = std::exp(ls[d]), x = act[j * 2 + d] - mu[j * 2 + d];
      lr += std::log(std::exp(-x * x / (2 * s * s)) / (s * std::sqrt(2 * M_PI)));
      hr += 0.5 * std::log(2 * M_PI * M_E * s * s);
    }
    EXPECT_NEAR(lp[j], lr, 1e-12);
    EXPECT_NEAR(ent[j], hr, 1e-12);
  }
}

TEST(Distributions, CategoricalSamplingFollowsTheProbabilities) {
  MultiDiscreteHead<float> h({3});
  const int B = 20000;
  h.reserve(B);
  std::vector<float> z;
  for (int j = 0; j < B; ++j) z.insert(z.end(), {0.0f, std::log(2.0f), std::log(5.0f)});
  h.prepare(Eigen::Map<const Eigen::MatrixXf>(z.data(), 3, B));
  std::vector<int32_t> a(B);
  Rng rng(11);
  h.sample(B, rng, false, a.data());
  int c[3] = {0, 0, 0};
  for (int v : a) ++c[v];
  EXPECT_NEAR(c[0] / double(B), 1 / 8.0, 0.01);
  EXPECT_NEAR(c[1] / double(B), 2 / 8.0, 0.01);
  EXPECT_NEAR(c[2] / double(B), 5 / 8.0, 0.01);
  h.sample(B, rng, true, a.data());
  EXPECT_EQ(a[0], 2);
}

TEST(Init, OrthogonalWithSb3Gains) {
  NetSpec spec;
  spec.obs_dim = 14;
  ActorCritic<double> net(spec);
  Rng rng(5);
  net.init(rng, true);
  for (const Mlp<double>* m : {&net.actor(), &net.critic()}) {
    for (size_t l = 0; l < m->layers().size(); ++l) {
      const auto& L = m->layers()[l];
      const double gain =
          l + 1 < m->layers().size() ? std::sqrt(2.0) : (m == &net.actor() ? 0.01 : 1.0);
      Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>> W(&net.params[L.w], L.out,
                                                                         L.in);
      // rows orthonormal when out <= in, columns otherwise (times gain)
      const Eigen::MatrixXd G =
          L.out <= L.in ? Eigen::MatrixXd(W * W.transpose()) : Eigen::MatrixXd(W.transpose() * W);
      EXPECT_TRUE(G.isApprox(gain * gain * Eigen::MatrixXd::Identity(G.rows(), G.cols()), 1e-9))
          << "layer " << l;
      for (int i = 0; i < L.out; ++i) EXPECT_EQ(net.params[L.b + i], 0.0);
    }
  }
}

TEST(Gae, MatchesDirectSumsWithTerminalAndTruncatedSteps) {
  const int T = 7, E = 3;
  const double gamma = 0.9, lambda = 0.8;
  Rng rng(2);
  std::vector<float> r(T * E), v(T * E), last(E), fin(T * E);
  std::vector<uint8_t> term(T * E, 0), trunc(T * E, 0);
  for (int i = 0; i < T * E; ++i) {
    r[i] = float(rng.normal());
    v[i] = float(rng.normal());
    fin[i] = float(rng.normal());
  }
  for (auto& x : last) x = float(rng.normal());
  term[2 * E + 0] = 1;   // env 0: terminal at t = 2
  trunc[4 * E + 0] = 1;  // then truncated at t = 4
  trunc[1 * E + 1] = 1;  // env 1: truncated at 1, terminal at 5, and both at 6 (terminal wins)
  term[5 * E + 1] = 1;
  term[6 * E + 1] = 1;
  trunc[6 * E + 1] = 1;
  // env 2: one episode running past the rollout end
  std::vector<float> rb = r;
  std::vector<uint8_t> done(T * E);
  for (int t = 0; t < T; ++t) {
    add_truncation_bootstrap(E, &rb[t * E], &term[t * E], &trunc[t * E], &fin[t * E], gamma);
    for (int e = 0; e < E; ++e) done[t * E + e] = term[t * E + e] | trunc[t * E + e];
  }
  std::vector<float> adv(T * E), ret(T * E);
  compute_gae(T, E, rb.data(), v.data(), done.data(), last.data(), gamma, lambda, adv.data(),
              ret.data());
  for (int e = 0; e < E; ++e) {
    for (int t = 0; t < T; ++t) {
      // A_t = sum_k (gamma lambda)^k delta_{t+k} up to the end of t's episode, where the
      // next value after the last step is 0 (terminal), V(final) (truncated) or last_values.
      double a = 0, w = 1;
      for (int k = t; k < T; ++k) {
        const int i = k * E + e;
        double vnext;
        bool end = false;
        if (term[i]) {
          vnext = 0, end = true;
        } else if (trunc[i]) {
          vnext = fin[i], end = true;
        } else {
          vnext = k + 1 < T ? v[i + E] : last[e];
        }
        a += w * (r[i] + gamma * vnext - v[i]);
        if (end) break;
        w *= gamma * lambda;
      }
      EXPECT_NEAR(adv[t * E + e], a, 1e-5) << "t " << t << " env " << e;
      EXPECT_NEAR(ret[t * E + e], a + v[t * E + e], 1e-5);
    }
  }
}

TEST(Normalizer, ChanUpdatesMatchTwoPassMoments) {
  const int D = 3;
  RunningMeanStd rms(D);
  std::vector<float> all;
  Rng rng(4);
  for (int n : {1, 7, 100, 33, 500}) {
    std::vector<float> rows(size_t(n) * D);
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < D; ++d) rows[i * D + d] = float(3 * d + (d + 1) * rng.normal());
    rms.update(rows.data(), n);
    all.insert(all.end(), rows.begin(), rows.end());
  }
  const int N = int(all.size() / D);
  const double c0 = 1e-4;
  EXPECT_NEAR(rms.count(), N + c0, 1e-9);
  for (int d = 0; d < D; ++d) {
    double m = 0;
    for (int i = 0; i < N; ++i) m += all[i * D + d];
    m /= N;
    double q = 0;
    for (int i = 0; i < N; ++i) q += (all[i * D + d] - m) * (all[i * D + d] - m);
    // merged with the prior (mean 0, var 1, count 1e-4)
    const double mean = m * N / (N + c0);
    const double var = (c0 * 1.0 + q + m * m * c0 * N / (N + c0)) / (N + c0);
    EXPECT_NEAR(rms.mean()[d], mean, 1e-9 * (1 + std::abs(mean)));
    EXPECT_NEAR(rms.var()[d], var, 1e-9 * var);
  }
  ObsNormalizer on(D, true, 2.0);
  on.update(all.data(), N);
  float x[D] = {100.0f, 3.0f, 6.0f};
  on.normalize(x, 1);
  EXPECT_EQ(x[0], 2.0f);  // clipped
  EXPECT_NEAR(x[1], (3.0 - on.stats().mean()[1]) / std::sqrt(on.stats().var()[1] + 1e-8), 1e-5);
}

TEST(Normalizer, ReturnNormalisationFollowsVecNormalize) {
  ReturnNormalizer rn(2, true, 0.5);
  float r1[2] = {1.0f, 2.0f};
  uint8_t d1[2] = {0, 1};
  rn.step(r1, d1);
  // ret = (1, 2): batch mean 1.5, var 0.25; merged with the prior
  const double c = 1e-4, n = 2, delta = 1.5;
  const double var = (1.0 * c + 0.25 * n + delta * delta * c * n / (c + n)) / (c + n);
  EXPECT_NEAR(r1[0], 1.0 / std::sqrt(var + 1e-8), 1e-6);
  EXPECT_NEAR(r1[1], 2.0 / std::sqrt(var + 1e-8), 1e-6);
  EXPECT_EQ(rn.running()[0], 1.0);
  EXPECT_EQ(rn.running()[1], 0.0);  // reset at the episode end
  float r2[2] = {1.0f, 1.0f};
  rn.step(r2, d1);
  EXPECT_EQ(rn.running()[0], 1.5);  // 0.5 * 1 + 1
}

TEST(Adam, MatchesTorchFormulaAndClipsTheGlobalNorm) {
  std::vector<float> p = {1.0f, -2.0f}, g = {0.5f, -0.1f};
  Adam adam(2);
  double m[2] = {0, 0}, v[2] = {0, 0}, q[2] = {1.0, -2.0};
  for (int t = 1; t <= 3; ++t) {
    adam.step(p.data(), g.data(), 0.01);
    for (int i = 0; i < 2; ++i) {
      m[i] = 0.9 * m[i] + 0.1 * g[i];
      v[i] = 0.999 * v[i] + 0.001 * g[i] * g[i];
      const double mh = m[i] / (1 - std::pow(0.9, t));
      q[i] -= 0.01 * mh / (std::sqrt(v[i]) / std::sqrt(1 - std::pow(0.999, t)) + 1e-5);
      EXPECT_NEAR(p[i], q[i], 1e-6);
    }
  }
  std::vector<float> gg = {3.0f, 4.0f};
  EXPECT_NEAR(clip_grad_norm(gg.data(), 2, 0.5), 5.0, 1e-9);
  EXPECT_NEAR(gg[0], 3.0 * 0.5 / (5.0 + 1e-6), 1e-7);
  std::vector<float> small = {0.1f, 0.0f};
  clip_grad_norm(small.data(), 2, 0.5);
  EXPECT_EQ(small[0], 0.1f);  // below the max norm: untouched
}

// One-step episodes (every step done): a contextual bandit for the multi-discrete head and a
// 1-D reach for the Gaussian head. Returns the mean reward of the last rollout.
double run_tiny_task(HeadKind head, uint64_t seed, int iterations,
                     AlignedVector<float>* final_params) {
  const int E = 64, T = 8, N = E * T;
  NetSpec spec;
  spec.obs_dim = 3;
  spec.head = head;
  spec.nvec = {3};
  spec.action_dim = 1;
  spec.actor_layers = {32, 32};
  spec.critic_layers = {32, 32};
  ActorCritic<float> net(spec);
  Rng rng(seed);
  net.init(rng, true);
  Adam adam(net.num_params());
  TrainConfig cfg;
  cfg.learning_rate = 3e-3;
  cfg.minibatch_size = 128;
  cfg.n_epochs = 4;
  cfg.ent_coef = 0.0;
  PpoScratch scratch;
  int64_t n_updates = 0;
  std::vector<float> obs(N * 3), act_v(N), logp(N), val(N), rew(N), adv(N), ret(N), last(E, 0);
  std::vector<int32_t> bins(N);
  std::vector<uint8_t> done(N, 1);
  std::vector<int> ctx(N);
  std::vector<float> target(N);
  double mean_reward = 0;
  for (int it = 0; it < iterations; ++it) {
    for (int i = 0; i < N; ++i) {
      ctx[i] = int(rng.below(3));
      target[i] = float(2 * rng.uniform() - 1);
      for (int d = 0; d < 3; ++d)
        obs[i * 3 + d] =
            head == HeadKind::multi_discrete ? float(d == ctx[i]) : (d ? 0 : target[i]);
    }
    net.act(obs.data(), N, rng, false, bins.data(), act_v.data(), logp.data(), val.data());
    mean_reward = 0;
    for (int i = 0; i < N; ++i) {
      rew[i] = head == HeadKind::multi_discrete
                   ? float(bins[i] == ctx[i])
                   : -std::pow(std::clamp(act_v[i], -1.0f, 1.0f) - target[i], 2.0f);
      mean_reward += rew[i] / N;
    }
    compute_gae(T, E, rew.data(), val.data(), done.data(), last.data(), 0.99, 0.95, adv.data(),
                ret.data());
    StepRows data{N,           3,          1,          obs.data(), bins.data(), act_v.data(),
                  logp.data(), val.data(), adv.data(), ret.data()};
    ppo_update(net, adam, rng, data, cfg, scratch, n_updates);
  }
  if (final_params) *final_params = net.params;
  return mean_reward;
}

TEST(PpoTinyTask, ContextualBanditIsSolved) {
  const double before = run_tiny_task(HeadKind::multi_discrete, 1, 1, nullptr);
  const double after = run_tiny_task(HeadKind::multi_discrete, 1, 40, nullptr);
  EXPECT_LT(before, 0.5);  // chance is 1/3
  EXPECT_GT(after, 0.9);
}

TEST(PpoTinyTask, ContinuousReachIsSolved) {
  const double before = run_tiny_task(HeadKind::continuous, 1, 1, nullptr);
  const double after = run_tiny_task(HeadKind::continuous, 1, 60, nullptr);
  EXPECT_LT(before, -0.5);
  EXPECT_GT(after, -0.1);
}

TEST(PpoDeterminism, SameSeedGivesBitIdenticalWeights) {
  AlignedVector<float> a, b, c;
  run_tiny_task(HeadKind::multi_discrete, 9, 5, &a);
  run_tiny_task(HeadKind::multi_discrete, 9, 5, &b);
  run_tiny_task(HeadKind::multi_discrete, 10, 5, &c);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(PpoUpdate, TargetKlStopsEarlyAndCountsEpochs) {
  const int N = 256;
  NetSpec spec;
  spec.obs_dim = 2;
  spec.nvec = {4};
  spec.actor_layers = {8};
  spec.critic_layers = {8};
  ActorCritic<float> net(spec);
  Rng rng(1);
  net.init(rng, true);
  std::vector<float> obs(N * 2), logp(N), val(N), adv(N), ret(N);
  std::vector<int32_t> bins(N);
  for (auto& o : obs) o = float(rng.normal());
  net.act(obs.data(), N, rng, false, bins.data(), nullptr, logp.data(), val.data());
  for (int i = 0; i < N; ++i) {
    adv[i] = float(bins[i] == 0 ? 5 : -1);
    ret[i] = val[i] + adv[i];
  }
  StepRows data{N,       2,           1,          obs.data(), bins.data(),
                nullptr, logp.data(), val.data(), adv.data(), ret.data()};
  TrainConfig cfg;
  cfg.learning_rate = 0.05;
  cfg.minibatch_size = 32;
  cfg.target_kl = 0.01;
  cfg.ent_coef = 0.0;
  PpoScratch s;
  Adam adam(net.num_params());
  int64_t n_updates = 0;
  const PpoMetrics m = ppo_update(net, adam, rng, data, cfg, s, n_updates);
  EXPECT_TRUE(m.early_stopped);
  EXPECT_LT(m.epochs_run, cfg.n_epochs);
  EXPECT_EQ(n_updates, m.epochs_run);
  EXPECT_EQ(adam.steps(), m.minibatches);
  EXPECT_LT(m.minibatches, m.epochs_run * (N / 32));  // stopped inside an epoch
  cfg.target_kl = 0;
  const PpoMetrics m2 = ppo_update(net, adam, rng, data, cfg, s, n_updates);
  EXPECT_EQ(m2.epochs_run, 10);
  EXPECT_EQ(m2.minibatches, 10 * N / 32);
  EXPECT_EQ(m2.n_updates, m.epochs_run + 10);
}

TEST(RngState, RestoredStateContinuesTheSameStream) {
  Rng a(42, 1);
  for (int i = 0; i < 5; ++i) a.next_u32();
  Rng b;
  b.set_state(a.state());
  for (int i = 0; i < 20; ++i) EXPECT_EQ(a.next_u32(), b.next_u32());
}

}  // namespace
}  // namespace foos
