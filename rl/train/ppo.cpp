#include "rl/train/ppo.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <tbb/parallel_invoke.h>

namespace foos {

PpoLossConfig ppo_loss_config(const TrainConfig& cfg) {
  return {.clip_range = cfg.clip_range,
          .clip_range_vf = cfg.clip_range_vf,
          .ent_coef = cfg.ent_coef,
          .vf_coef = cfg.vf_coef,
          .normalize_advantage = cfg.normalize_advantage};
}

namespace {

// The sums over an update's minibatches that its metrics are the means of.
struct UpdateSums {
  double pg = 0, vl = 0, el = 0, cf = 0, gn = 0;
  int count = 0;
  double kl_epoch = 0;  // SB3 resets approx_kl_divs every epoch and logs the last epoch's mean
  int kl_count = 0;
};

// One Adam step on the gradient clipped to max_grad_norm (clip_grad_norm_ folded into
// Adam: g *= min(1, max_norm / (||g|| + 1e-6))), the actor's and the critic's parameters as
// two tasks when parallel. Returns ||g||.
double clipped_step(ActorCritic<float>& net, Adam& adam, const TrainConfig& cfg, double grad_sq_sum,
                    bool parallel) {
  const double norm = std::sqrt(grad_sq_sum);
  const double scale = std::min(1.0, cfg.max_grad_norm / (norm + 1e-6));
  adam.advance();
  const size_t split = size_t(net.critic().param_begin());
  auto lo = [&] {
    adam.step_range(net.params.data(), net.grads.data(), cfg.learning_rate, scale, 0, split);
  };
  auto hi = [&] {
    adam.step_range(net.params.data(), net.grads.data(), cfg.learning_rate, scale, split,
                    net.grads.size());
  };
  if (parallel)
    tbb::parallel_invoke(lo, hi);
  else
    lo(), hi();
  return norm;
}

// The metrics SB3 logs, from the sums of the minibatches run.
void finish_metrics(const UpdateSums& u, const ActorCritic<float>& net, const StepRows& rollout,
                    const TrainConfig& cfg, PpoMetrics* m) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m->policy_gradient_loss = u.count ? u.pg / u.count : nan;
  m->value_loss = u.count ? u.vl / u.count : nan;
  m->entropy_loss = u.count ? u.el / u.count : nan;
  m->clip_fraction = u.count ? u.cf / u.count : nan;
  m->approx_kl = u.kl_count ? u.kl_epoch / u.kl_count : nan;
  m->grad_norm = m->minibatches ? u.gn / m->minibatches : nan;
  m->explained_variance = explained_variance(rollout.old_values, rollout.returns, rollout.N);
  m->learning_rate = cfg.learning_rate;
  m->clip_range = cfg.clip_range;
  m->clip_range_vf = cfg.clip_range_vf > 0 ? cfg.clip_range_vf : nan;
  const NetSpec& spec = net.spec();
  if (spec.head != HeadKind::multi_discrete) {
    const int K = spec.action_components();
    double sd = 0;
    for (int d = 0; d < K; ++d) sd += std::exp(double(net.params[net.log_std_offset() + d]));
    m->std = sd / K;
  } else {
    m->std = nan;
  }
}

}  // namespace

PpoMetrics ppo_update(ActorCritic<float>& net, Adam& adam, Rng& rng, const StepRows& rollout,
                      const TrainConfig& cfg, PpoScratch& s, int64_t& n_updates) {
  const PpoLossConfig loss = ppo_loss_config(cfg);
  const bool parallel = cfg.threads > 1;
  const NetSpec& spec = net.spec();
  const int N = rollout.N, D = spec.obs_dim, K = spec.action_components();
  const bool discrete = spec.head == HeadKind::multi_discrete;
  const int mbs = std::max(1, std::min(cfg.minibatch_size, N));
  net.reserve(mbs);
  s.mb.resize(mbs, D, K, discrete);
  s.perm.resize(N);

  PpoMetrics m;
  UpdateSums u;
  bool stop = false;
  for (int epoch = 0; epoch < cfg.n_epochs && !stop; ++epoch) {
    // Fisher-Yates with the learner's stream: a fresh permutation per epoch.
    for (int i = 0; i < N; ++i) s.perm[i] = uint32_t(i);
    for (int i = N - 1; i > 0; --i) std::swap(s.perm[i], s.perm[rng.below(uint64_t(i) + 1)]);
    u.kl_epoch = 0;
    u.kl_count = 0;
    for (int start = 0; start < N; start += mbs) {
      const int M = std::min(mbs, N - start);
      s.mb.gather(rollout, &s.perm[size_t(start)], M);
      const PpoLossTerms t = net.ppo_loss(s.mb.view(M), loss, true, parallel);
      u.pg += t.policy_loss;
      u.vl += t.value_loss;
      u.el += t.entropy_loss;
      u.cf += t.clip_fraction;
      ++u.count;
      u.kl_epoch += t.approx_kl;
      ++u.kl_count;
      m.loss = t.loss;
      // Early stop before the step that would exceed the KL target (SB3 2.x).
      if (cfg.target_kl > 0 && t.approx_kl > 1.5 * cfg.target_kl) {
        stop = true;
        m.early_stopped = true;
        break;
      }
      u.gn += clipped_step(net, adam, cfg, t.grad_sq_sum, parallel);
      ++m.minibatches;
    }
    ++n_updates;
    ++m.epochs_run;
  }
  finish_metrics(u, net, rollout, cfg, &m);
  m.n_updates = n_updates;
  return m;
}

void compute_gae(int T, int E, const float* rewards, const float* values, const uint8_t* done,
                 const float* last_values, double gamma, double lambda, float* advantages,
                 float* returns) {
  using A = Eigen::ArrayXf;
  A last_gae = A::Zero(E);
  const float g = float(gamma), gl = float(gamma * lambda);
  for (int t = T - 1; t >= 0; --t) {
    const size_t o = size_t(t) * E;
    Eigen::Map<const A> r(rewards + o, E), v(values + o, E);
    Eigen::Map<const A> vn(t == T - 1 ? last_values : values + o + E, E);
    const A nnt =
        1.0f -
        Eigen::Map<const Eigen::Array<uint8_t, Eigen::Dynamic, 1>>(done + o, E).cast<float>();
    const A delta = r + g * vn * nnt - v;
    last_gae = delta + gl * nnt * last_gae;
    Eigen::Map<A>(advantages + o, E) = last_gae;
    Eigen::Map<A>(returns + o, E) = last_gae + v;
  }
}

void add_truncation_bootstrap(int E, float* rewards, const uint8_t* terminated,
                              const uint8_t* truncated, const float* final_values, double gamma) {
  for (int e = 0; e < E; ++e)
    if (truncated[e] && !terminated[e]) rewards[e] += float(gamma) * final_values[e];
}

double explained_variance(const float* y_pred, const float* y, int n) {
  if (n <= 0) return std::numeric_limits<double>::quiet_NaN();
  double my = 0, md = 0;
  for (int i = 0; i < n; ++i) {
    my += y[i];
    md += double(y[i]) - y_pred[i];
  }
  my /= n;
  md /= n;
  double vy = 0, vd = 0;
  for (int i = 0; i < n; ++i) {
    vy += (y[i] - my) * (y[i] - my);
    const double d = double(y[i]) - y_pred[i] - md;
    vd += d * d;
  }
  if (vy == 0) return std::numeric_limits<double>::quiet_NaN();
  return 1.0 - vd / vy;
}

}  // namespace foos
