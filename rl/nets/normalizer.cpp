#include "rl/nets/normalizer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace foos {

template <class S>
void RunningMeanStd::update_impl(const S* rows, int n) {
  if (n <= 0) return;
  const int D = dim();
  for (int d = 0; d < D; ++d) {
    // two-pass batch moments in double
    double s = 0;
    for (int i = 0; i < n; ++i) s += double(rows[size_t(i) * D + d]);
    const double bm = s / n;
    double q = 0;
    for (int i = 0; i < n; ++i) {
      const double e = double(rows[size_t(i) * D + d]) - bm;
      q += e * e;
    }
    const double bv = q / n;
    const double delta = bm - mean_[d];
    const double tot = count_ + n;
    mean_[d] += delta * n / tot;
    var_[d] = (var_[d] * count_ + bv * n + delta * delta * count_ * n / tot) / tot;
  }
  count_ += n;
}

void RunningMeanStd::update(const float* rows, int n) {
  update_impl(rows, n);
}
void RunningMeanStd::update(const double* rows, int n) {
  update_impl(rows, n);
}

void RunningMeanStd::set(std::vector<double> mean, std::vector<double> var, double count) {
  if (mean.size() != mean_.size() || var.size() != var_.size())
    throw std::invalid_argument("normaliser statistics: expected " + std::to_string(mean_.size()) +
                                " dimensions, got mean " + std::to_string(mean.size()) + " / var " +
                                std::to_string(var.size()));
  for (double v : var)
    if (!(v >= 0) || !std::isfinite(v))
      throw std::invalid_argument("normaliser statistics: variance must be finite and >= 0");
  if (!(count > 0)) throw std::invalid_argument("normaliser statistics: count must be > 0");
  mean_ = std::move(mean);
  var_ = std::move(var);
  count_ = count;
}

ObsNormalizer::ObsNormalizer(int dim, bool enabled, double clip, double eps)
    : rms_(dim), enabled_(enabled), clip_(clip), eps_(eps) {
  refresh();
}

void ObsNormalizer::refresh() {
  const int D = dim();
  shift_.resize(D);
  scale_.resize(D);
  for (int d = 0; d < D; ++d) {
    shift_[d] = float(rms_.mean()[d]);
    scale_[d] = float(1.0 / std::sqrt(rms_.var()[d] + eps_));
  }
}

void ObsNormalizer::update(const float* rows, int n) {
  if (!enabled_ || frozen_) return;
  rms_.update(rows, n);
  refresh();
}

void ObsNormalizer::normalize(float* rows, int n) const {
  if (!enabled_) return;
  const int D = dim();
  const float c = float(clip_);
  for (int i = 0; i < n; ++i) {
    float* r = rows + size_t(i) * D;
    for (int d = 0; d < D; ++d) r[d] = std::clamp((r[d] - shift_[d]) * scale_[d], -c, c);
  }
}

void ObsNormalizer::set_stats(std::vector<double> mean, std::vector<double> var, double count) {
  rms_.set(std::move(mean), std::move(var), count);
  refresh();
}

ReturnNormalizer::ReturnNormalizer(int num_envs, bool enabled, double gamma, double clip,
                                   double eps)
    : ret_(num_envs, 0.0), enabled_(enabled), gamma_(gamma), clip_(clip), eps_(eps) {}

void ReturnNormalizer::step(float* rewards, const uint8_t* done) {
  if (!enabled_) return;
  const int E = int(ret_.size());
  for (int e = 0; e < E; ++e) ret_[e] = ret_[e] * gamma_ + rewards[e];
  rms_.update(ret_.data(), E);
  const double inv = 1.0 / std::sqrt(rms_.var()[0] + eps_);
  for (int e = 0; e < E; ++e) {
    rewards[e] = float(std::clamp(rewards[e] * inv, -clip_, clip_));
    if (done[e]) ret_[e] = 0.0;
  }
}

void ReturnNormalizer::set_stats(std::vector<double> mean, std::vector<double> var, double count) {
  rms_.set(std::move(mean), std::move(var), count);
}

}  // namespace foos
