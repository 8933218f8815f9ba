// Separate actor and critic MLPs with their action head (SB3's ActorCriticPolicy with
// share_features_extractor=False and net_arch=dict(pi=..., vf=...)), and the PPO loss with
// its hand-written gradient. Templated on the scalar so that the gradient check runs the
// very same code in double.
//
// All parameters live in one flat array `params` (and `grads`), in this order:
//   actor.0.weight, actor.0.bias, ..., actor.L.weight, actor.L.bias (the action head),
//   critic.0.weight, ..., critic.L.bias (the value head), log_std (continuous only).
#pragma once

#include <tbb/parallel_invoke.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "rl/nets/distributions.h"
#include "rl/nets/mlp.h"
#include "rl/nets/rng.h"

namespace foos {

enum class HeadKind : int { multi_discrete = 0, continuous = 1 };

struct NetSpec {
  int obs_dim = 0;
  HeadKind head = HeadKind::multi_discrete;
  std::vector<int> nvec = {11, 11};  // multi_discrete: bins per action dimension
  int action_dim = 2;                // continuous: action dimensions
  std::vector<int> actor_layers = {128, 128};
  std::vector<int> critic_layers = {128, 128};
  double log_std_init = 0.0;
  // components per action row: nvec.size() (bins) or action_dim (values)
  int action_components() const {
    return head == HeadKind::multi_discrete ? int(nvec.size()) : action_dim;
  }
  int head_outputs() const {
    if (head == HeadKind::continuous) return action_dim;
    int s = 0;
    for (int v : nvec) s += v;
    return s;
  }
};

struct ParamInfo {
  std::string name;
  std::vector<int32_t> shape;  // row-major
  std::ptrdiff_t offset = 0;
  std::ptrdiff_t size = 0;
};

// One minibatch, row-major per sample: obs [M][obs_dim], actions [M][components] (int32
// bins or T values), the rest [M].
template <class T>
struct MinibatchView {
  int M = 0;
  const T* obs = nullptr;
  const int32_t* act_bins = nullptr;
  const T* act_values = nullptr;
  const T* old_logp = nullptr;
  const T* old_values = nullptr;
  const T* advantages = nullptr;
  const T* returns = nullptr;
};

struct PpoLossConfig {
  double clip_range = 0.2;
  double clip_range_vf = 0.2;  // <= 0: no value clipping (SB3's clip_range_vf=None)
  double ent_coef = 0.0;
  double vf_coef = 0.5;
  bool normalize_advantage = true;
};

// The scalars SB3 computes per minibatch.
struct PpoLossTerms {
  double policy_loss = 0;    // -mean(min(A r, A clip(r, 1-e, 1+e)))
  double value_loss = 0;     // mean((R - V_pred)^2)
  double entropy_loss = 0;   // -mean(H)
  double loss = 0;           // policy + ent_coef entropy + vf_coef value
  double approx_kl = 0;      // mean((r - 1) - log r)
  double clip_fraction = 0;  // mean(|r - 1| > e)
  double grad_sq_sum = 0;    // sum of squared gradients (grad=true): the global norm's square
};

template <class T>
class ActorCritic {
 public:
  using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using MapM = Eigen::Map<Mat>;
  using CMapM = Eigen::Map<const Mat>;

  ActorCritic() = default;
  explicit ActorCritic(const NetSpec& spec) : spec_(spec) {
    if (spec.obs_dim <= 0) throw std::invalid_argument("actor-critic: obs_dim must be positive");
    if (spec.head == HeadKind::multi_discrete) {
      if (spec.nvec.empty()) throw std::invalid_argument("actor-critic: empty nvec");
      for (int v : spec.nvec)
        if (v < 2) throw std::invalid_argument("actor-critic: every nvec entry must be >= 2");
      md_ = MultiDiscreteHead<T>(spec.nvec);
    } else {
      if (spec.action_dim <= 0) throw std::invalid_argument("actor-critic: action_dim must be > 0");
      gauss_ = GaussianHead<T>(spec.action_dim);
    }
    std::vector<int> a = {spec.obs_dim}, c = {spec.obs_dim};
    a.insert(a.end(), spec.actor_layers.begin(), spec.actor_layers.end());
    a.push_back(spec.head_outputs());
    c.insert(c.end(), spec.critic_layers.begin(), spec.critic_layers.end());
    c.push_back(1);
    actor_ = Mlp<T>(a, 0);
    critic_ = Mlp<T>(c, actor_.param_end());
    log_std_ = critic_.param_end();
    const std::ptrdiff_t n = log_std_ + (spec.head == HeadKind::continuous ? spec.action_dim : 0);
    params.assign(size_t(n), T(0));
    grads.assign(size_t(n), T(0));
    for (int d = 0; spec.head == HeadKind::continuous && d < spec.action_dim; ++d)
      params[size_t(log_std_ + d)] = T(spec.log_std_init);
  }

  const NetSpec& spec() const { return spec_; }
  std::size_t num_params() const { return params.size(); }
  Mlp<T>& actor() { return actor_; }
  Mlp<T>& critic() { return critic_; }
  std::ptrdiff_t log_std_offset() const { return log_std_; }

  // SB3's init: orthogonal, gain sqrt(2) on hidden layers, 0.01 on the action head, 1 on
  // the value head, biases 0; actor first, then critic. ortho=false keeps torch's default
  // (uniform +/- 1/sqrt(in)) for weights and biases.
  void init(Rng& rng, bool ortho = true) {
    if (ortho) {
      actor_.init_orthogonal(params.data(), rng, std::sqrt(2.0), 0.01);
      critic_.init_orthogonal(params.data(), rng, std::sqrt(2.0), 1.0);
    } else {
      for (const Mlp<T>* m : {&actor_, &critic_})
        for (const auto& L : m->layers()) {
          const double k = 1.0 / std::sqrt(double(L.in));
          for (std::ptrdiff_t i = L.w; i < L.b + L.out; ++i)
            params[size_t(i)] = T((2 * rng.uniform() - 1) * k);
        }
    }
  }

  std::vector<ParamInfo> layout() const {
    std::vector<ParamInfo> out;
    auto add_mlp = [&](const Mlp<T>& m, const std::string& prefix) {
      for (size_t l = 0; l < m.layers().size(); ++l) {
        const auto& L = m.layers()[l];
        out.push_back({prefix + "." + std::to_string(l) + ".weight",
                       {L.out, L.in},
                       L.w,
                       std::ptrdiff_t(L.out) * L.in});
        out.push_back({prefix + "." + std::to_string(l) + ".bias", {L.out}, L.b, L.out});
      }
    };
    add_mlp(actor_, "actor");
    add_mlp(critic_, "critic");
    if (spec_.head == HeadKind::continuous)
      out.push_back({"log_std", {spec_.action_dim}, log_std_, spec_.action_dim});
    return out;
  }

  void reserve(int B) {
    if (B <= cap_) return;
    cap_ = B;
    actor_.reserve(B);
    critic_.reserve(B);
    if (spec_.head == HeadKind::multi_discrete) md_.reserve(B);
    const size_t b = size_t(B);
    logp_.assign(b, 0);
    ent_.assign(b, 0);
    adv_.assign(b, 0);
    g_logp_.assign(b, 0);
    g_ent_.assign(b, 0);
    dv_.assign(b, 0);
    dhead_.assign(size_t(spec_.head_outputs()) * b, 0);
  }

  // Inference for B observations [B][obs_dim]: samples actions (bins [B][k] or values
  // [B][dim], unclipped), their log-probs and the values. Any output may be null except the
  // action of the configured head.
  void act(const T* obs, int B, Rng& rng, bool deterministic, int32_t* bins, T* values_out, T* logp,
           T* vals) {
    reserve(B);
    CMapM x(obs, spec_.obs_dim, B);
    CMapM z = actor_.forward(params.data(), x);
    if (spec_.head == HeadKind::multi_discrete && deterministic && !logp) {
      md_.mode(z, bins);  // evaluation and frozen opponents: no softmax needed
    } else if (spec_.head == HeadKind::multi_discrete) {
      md_.prepare(z);
      md_.sample(B, rng, deterministic, bins);
      if (logp) md_.logp_entropy(bins, B, logp, ent_.data());
    } else {
      const T* ls = params.data() + log_std_;
      gauss_.sample(z, ls, rng, deterministic, values_out);
      if (logp)
        gauss_.logp_entropy(z, ls, CMapM(values_out, spec_.action_dim, B), logp, ent_.data());
    }
    if (vals) value(obs, B, vals);
  }

  void value(const T* obs, int B, T* vals) {
    reserve(B);
    CMapM v = critic_.forward(params.data(), CMapM(obs, spec_.obs_dim, B));
    std::copy(v.data(), v.data() + B, vals);
  }

  // The PPO loss of one minibatch (training.md, "Update"); with grad=true, dL/dparams is
  // WRITTEN to `grads` (every entry but the alignment padding, which stays 0).
  // parallel=true runs the actor and the critic as two TBB tasks (they share nothing until
  // the loss is summed, and write disjoint gradient ranges).
  PpoLossTerms ppo_loss(const MinibatchView<T>& mb, const PpoLossConfig& cfg, bool grad,
                        bool parallel) {
    const int M = mb.M;
    reserve(M);
    PpoLossTerms t;
    double sq_actor = 0, sq_critic = 0;
    CMapM x(mb.obs, spec_.obs_dim, M);
    auto actor_part = [&] {
      const CMapM z = actor_logp(mb, x);
      // Advantage normalisation with the unbiased std (torch.std), skipped for M = 1 as SB3.
      double mean = 0, sd = 1, shift = 0, scale = 1;
      for (int j = 0; j < M; ++j) mean += double(mb.advantages[j]);
      mean /= M;
      if (cfg.normalize_advantage && M > 1) {
        double q = 0;
        for (int j = 0; j < M; ++j)
          q += (double(mb.advantages[j]) - mean) * (double(mb.advantages[j]) - mean);
        sd = std::sqrt(q / (M - 1));
        shift = mean;
        scale = 1.0 / (sd + 1e-8);
      }
      const double e = cfg.clip_range;
      double pg = 0, kl = 0, cf = 0, ent = 0;
      for (int j = 0; j < M; ++j) {
        const double a = (double(mb.advantages[j]) - shift) * scale;
        const double lr = double(logp_[j]) - double(mb.old_logp[j]);
        const double r = std::exp(lr);
        const double s1 = a * r, s2 = a * std::clamp(r, 1.0 - e, 1.0 + e);
        pg += std::min(s1, s2);
        kl += (r - 1.0) - lr;
        cf += std::abs(r - 1.0) > e ? 1.0 : 0.0;
        ent += double(ent_[j]);
        // d min(s1, s2) / d logp: s1 = A r is the minimum (or ties with the unclipped s2),
        // else the clipped branch is constant.
        g_logp_[j] = T(s1 <= s2 ? -a * r / M : 0.0);
        g_ent_[j] = T(-cfg.ent_coef / M);
      }
      t.policy_loss = -pg / M;
      t.approx_kl = kl / M;
      t.clip_fraction = cf / M;
      t.entropy_loss = -ent / M;
      if (grad) sq_actor = actor_backward(mb, x, z);
    };
    auto critic_part = [&] {
      CMapM v = critic_.forward(params.data(), x);
      const double c = cfg.clip_range_vf;
      double vl = 0;
      for (int j = 0; j < M; ++j) {
        const double vj = double(v(0, j)), old = double(mb.old_values[j]);
        double vp = vj, pass = 1.0;
        if (c > 0) {
          const double dv = vj - old;
          vp = old + std::clamp(dv, -c, c);
          pass = std::abs(dv) <= c ? 1.0 : 0.0;
        }
        const double err = double(mb.returns[j]) - vp;
        vl += err * err;
        dv_[j] = T(cfg.vf_coef * -2.0 * err * pass / M);
      }
      t.value_loss = vl / M;
      if (!grad) return;
      sq_critic = critic_backward(x, M);
    };
    run_both(parallel, actor_part, critic_part);
    t.loss = t.policy_loss + cfg.ent_coef * t.entropy_loss + cfg.vf_coef * t.value_loss;
    t.grad_sq_sum = sq_actor + sq_critic;
    return t;
  }

  // Behaviour cloning of one minibatch (rl/train/pretrain.h): the actor's mean negative
  // log-likelihood of the demonstrated actions (mb.act_bins or mb.act_values) plus vf_coef
  // times the critic's mean squared error to mb.returns (vf_coef 0: the critic is left
  // alone). With grad=true, dL/dparams is WRITTEN to `grads`. Returns {nll, value loss,
  // squared gradient norm}.
  struct BcTerms {
    double nll = 0, value_loss = 0, grad_sq_sum = 0;
  };
  BcTerms bc_loss(const MinibatchView<T>& mb, double vf_coef, bool grad, bool parallel) {
    const int M = mb.M;
    reserve(M);
    BcTerms t;
    CMapM x(mb.obs, spec_.obs_dim, M);
    std::fill(grads.begin(), grads.end(), T(0));
    double sq_actor = 0, sq_critic = 0;
    auto actor_part = [&] {
      const CMapM z = actor_logp(mb, x);
      double nll = 0;
      for (int j = 0; j < M; ++j) {
        nll -= double(logp_[j]);
        g_logp_[j] = T(-1.0 / M);
        g_ent_[j] = T(0);
      }
      t.nll = nll / M;
      if (grad) sq_actor = actor_backward(mb, x, z);
    };
    auto critic_part = [&] {
      if (vf_coef <= 0) return;
      CMapM v = critic_.forward(params.data(), x);
      double vl = 0;
      for (int j = 0; j < M; ++j) {
        const double err = double(mb.returns[j]) - double(v(0, j));
        vl += err * err;
        dv_[j] = T(vf_coef * -2.0 * err / M);
      }
      t.value_loss = vl / M;
      if (!grad) return;
      sq_critic = critic_backward(x, M);
    };
    run_both(parallel, actor_part, critic_part);
    t.grad_sq_sum = sq_actor + sq_critic;
    return t;
  }

  // Self-imitation (Oh et al. 2018, "Self-Imitation Learning", eqs. 2-3) of one minibatch of
  // stored steps with their discounted returns R (mb.returns): the policy loss
  // -mean(log pi(a|s) (R - V(s))+) and value_coef times the value loss mean(((R - V(s))+)^2)
  // / 2, the weight (R - V(s))+ held constant in the policy term. Only steps that did better
  // than the critic expects pull. With grad=true, dL/dparams is WRITTEN to `grads`.
  struct SilTerms {
    double policy_loss = 0, value_loss = 0, positive_fraction = 0, grad_sq_sum = 0;
  };
  SilTerms sil_loss(const MinibatchView<T>& mb, double value_coef, bool grad) {
    const int M = mb.M;
    reserve(M);
    SilTerms t;
    CMapM x(mb.obs, spec_.obs_dim, M);
    std::fill(grads.begin(), grads.end(), T(0));
    // the critic first: its values set the weights of both parts
    CMapM v = critic_.forward(params.data(), x);
    std::vector<double> w(static_cast<size_t>(M));
    double vl = 0, pos = 0;
    for (int j = 0; j < M; ++j) {
      w[size_t(j)] = std::max(0.0, double(mb.returns[j]) - double(v(0, j)));
      vl += 0.5 * w[size_t(j)] * w[size_t(j)];
      pos += w[size_t(j)] > 0 ? 1.0 : 0.0;
      dv_[j] = T(-value_coef * w[size_t(j)] / M);  // d/dV of value_coef (R - V)+^2 / 2 / M
    }
    t.value_loss = vl / M;
    t.positive_fraction = pos / M;
    double sq_critic = 0, sq_actor = 0;
    if (grad) sq_critic = critic_backward(x, M);
    const CMapM z = actor_logp(mb, x);
    double pl = 0;
    for (int j = 0; j < M; ++j) {
      pl -= double(logp_[j]) * w[size_t(j)];
      g_logp_[j] = T(-w[size_t(j)] / M);
      g_ent_[j] = T(0);
    }
    t.policy_loss = pl / M;
    if (grad) sq_actor = actor_backward(mb, x, z);
    t.grad_sq_sum = sq_actor + sq_critic;
    return t;
  }

 private:
  // The actor's forward pass over x (= mb.obs) and the log-probabilities (logp_) and
  // entropies (ent_) of mb's actions; returns the head's outputs.
  CMapM actor_logp(const MinibatchView<T>& mb, const CMapM& x) {
    const int M = mb.M;
    CMapM z = actor_.forward(params.data(), x);
    if (spec_.head == HeadKind::multi_discrete) {
      md_.prepare(z);
      md_.logp_entropy(mb.act_bins, M, logp_.data(), ent_.data());
    } else {
      gauss_.logp_entropy(z, params.data() + log_std_, CMapM(mb.act_values, spec_.action_dim, M),
                          logp_.data(), ent_.data());
    }
    return z;
  }
  // Backward from dL/dlogp (g_logp_) and dL/dentropy (g_ent_) through the head and the
  // actor, WRITING the actor's (and log_std's) gradient; returns its squared norm.
  double actor_backward(const MinibatchView<T>& mb, const CMapM& x, const CMapM& z) {
    const int M = mb.M;
    MapM dz(dhead_.data(), spec_.head_outputs(), M);
    if (spec_.head == HeadKind::multi_discrete)
      md_.backward(mb.act_bins, M, g_logp_.data(), g_ent_.data(), dz);
    else
      gauss_.backward(z, params.data() + log_std_, CMapM(mb.act_values, spec_.action_dim, M),
                      g_logp_.data(), g_ent_.data(), dz, grads.data() + log_std_);
    actor_.backward(params.data(), grads.data(), x, CMapM(dz.data(), dz.rows(), M));
    return squared_sum(actor_.param_begin(), actor_.param_end()) +
           squared_sum(log_std_, std::ptrdiff_t(grads.size()));
  }
  // Backward of the value head from dL/dV (dv_), WRITING the critic's gradient; returns its
  // squared norm.
  double critic_backward(const CMapM& x, int M) {
    critic_.backward(params.data(), grads.data(), x, CMapM(dv_.data(), 1, M));
    return squared_sum(critic_.param_begin(), critic_.param_end());
  }
  // The actor and critic parts of a loss: two TBB tasks (they write disjoint gradient
  // ranges), or one after the other.
  template <class A, class C>
  static void run_both(bool parallel, A& actor_part, C& critic_part) {
    if (parallel) {
      tbb::parallel_invoke(actor_part, critic_part);
    } else {
      actor_part();
      critic_part();
    }
  }
  double squared_sum(std::ptrdiff_t b, std::ptrdiff_t e) const {
    return Eigen::Map<const Eigen::Array<T, Eigen::Dynamic, 1>>(grads.data() + b, e - b)
        .template cast<double>()
        .square()
        .sum();
  }

  NetSpec spec_;
  Mlp<T> actor_, critic_;
  MultiDiscreteHead<T> md_;
  GaussianHead<T> gauss_;
  std::ptrdiff_t log_std_ = 0;
  int cap_ = 0;
  AlignedVector<T> logp_, ent_, adv_, g_logp_, g_ent_, dv_, dhead_;

 public:
  AlignedVector<T> params, grads;
};

}  // namespace foos
