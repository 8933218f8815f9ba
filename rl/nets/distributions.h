// Action distributions of the actor (SB3's MultiCategoricalDistribution and
// DiagGaussianDistribution), on batch-major Eigen matrices (one column per sample).
//
// Multi-discrete [n_1, ..., n_k]: the actor outputs sum(n) logits; dimension d uses rows
// [o_d, o_d + n_d). log pi(a) = sum_d log_softmax(z_d)[a_d], H = sum_d H_d,
// H_d = -sum_i p_i log p_i. Gradients (per column, per dimension):
//   d log pi / d z_i = [i = a_d] - p_i,       d H_d / d z_i = -p_i (log p_i + H_d).
// Gaussian: mean mu = actor output, state-independent log_std s (one per action dim).
//   log pi(a) = sum_d -(a_d - mu_d)^2 / (2 sigma_d^2) - s_d - log(2 pi) / 2,
//   H = sum_d 1/2 + log(2 pi) / 2 + s_d;
//   d log pi / d mu_d = (a_d - mu_d) / sigma_d^2,  d log pi / d s_d = (a_d - mu_d)^2 / sigma_d^2 -
//   1, d H / d s_d = 1.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "rl/nets/aligned.h"
#include "rl/nets/rng.h"

namespace foos {

template <class T>
struct MultiDiscreteHead {
  using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using MapM = Eigen::Map<Mat>;
  using CMapM = Eigen::Map<const Mat>;

  std::vector<int> nvec;
  std::vector<int> offset;  // first logit row of each dimension
  int total = 0;
  // workspaces: log-softmax and probabilities (total x cap), per-dimension entropies (k x cap)
  AlignedVector<T> logsm_, prob_, ent_d_;
  int cap_ = 0;

  MultiDiscreteHead() = default;
  explicit MultiDiscreteHead(std::vector<int> n) : nvec(std::move(n)) {
    for (int v : nvec) {
      offset.push_back(total);
      total += v;
    }
  }
  int dims() const { return int(nvec.size()); }
  void reserve(int B) {
    if (B <= cap_) return;
    cap_ = B;
    logsm_.assign(size_t(total) * B, T(0));
    prob_.assign(size_t(total) * B, T(0));
    ent_d_.assign(size_t(nvec.size()) * B, T(0));
  }

  // log-softmax, probabilities and per-dimension entropies of logits z (total x B):
  //   l_i = z_i - m - log(sum_j exp(z_j - m)),  p_i = exp(z_i - m) / sum_j exp(z_j - m),
  //   H = -sum_i p_i l_i,  m = max_j z_j (per dimension and column).
  // The exponentials of the whole block run as one array expression (SIMD); only the
  // per-dimension max, sums and logs are per column (the dimensions are 11 wide, far below
  // a useful GEMM size).
  void prepare(const CMapM& z) {
    const int B = int(z.cols());
    for (int j = 0; j < B; ++j) {
      const T* zc = z.data() + std::ptrdiff_t(j) * total;
      T* lc = logsm_.data() + std::ptrdiff_t(j) * total;
      for (int d = 0; d < dims(); ++d) {
        const int o = offset[d], n = nvec[d];
        T mx = zc[o];
        for (int i = 1; i < n; ++i) mx = std::max(mx, zc[o + i]);
        for (int i = 0; i < n; ++i) lc[o + i] = zc[o + i] - mx;
      }
    }
    const Eigen::Index size = Eigen::Index(total) * B;
    Eigen::Map<Eigen::Array<T, Eigen::Dynamic, 1>>(prob_.data(), size) =
        Eigen::Map<const Eigen::Array<T, Eigen::Dynamic, 1>>(logsm_.data(), size).exp();
    for (int j = 0; j < B; ++j) {
      T* lc = logsm_.data() + std::ptrdiff_t(j) * total;
      T* pc = prob_.data() + std::ptrdiff_t(j) * total;
      for (int d = 0; d < dims(); ++d) {
        const int o = offset[d], n = nvec[d];
        T sum = 0;
        for (int i = 0; i < n; ++i) sum += pc[o + i];
        const T log_sum = std::log(sum), inv = T(1) / sum;
        T h = 0;
        for (int i = 0; i < n; ++i) {
          lc[o + i] -= log_sum;
          pc[o + i] *= inv;
          h -= pc[o + i] * lc[o + i];
        }
        ent_d_[size_t(j) * dims() + d] = h;
      }
    }
  }

  // After prepare(): log-prob of actions ([B][k] row-major bins) and entropy, each [B].
  void logp_entropy(const int32_t* actions, int B, T* logp, T* entropy) const {
    for (int j = 0; j < B; ++j) {
      const T* lc = logsm_.data() + std::ptrdiff_t(j) * total;
      T lp = 0, h = 0;
      for (int d = 0; d < dims(); ++d) {
        lp += lc[offset[d] + actions[j * dims() + d]];
        h += ent_d_[size_t(j) * dims() + d];
      }
      logp[j] = lp;
      entropy[j] = h;
    }
  }

  // After prepare(): dL/dz (total x B) from dL/dlogp and dL/dH (each [B]).
  void backward(const int32_t* actions, int B, const T* g_logp, const T* g_ent, MapM dz) const {
    for (int j = 0; j < B; ++j) {
      const T* lc = logsm_.data() + std::ptrdiff_t(j) * total;
      T* dc = dz.data() + std::ptrdiff_t(j) * total;
      const T* pc = prob_.data() + std::ptrdiff_t(j) * total;
      for (int d = 0; d < dims(); ++d) {
        const int o = offset[d], n = nvec[d];
        const T h = ent_d_[size_t(j) * dims() + d];
        for (int i = 0; i < n; ++i) {
          const T p = pc[o + i];
          dc[o + i] = -g_logp[j] * p - g_ent[j] * p * (lc[o + i] + h);
        }
        dc[o + actions[j * dims() + d]] += g_logp[j];
      }
    }
  }

  // The mode straight from the logits z (total x B), without prepare(): the log-softmax
  // shifts each dimension's logits by one constant, so its argmax is theirs (first of equals).
  void mode(const CMapM& z, int32_t* actions) const {
    const int B = int(z.cols());
    for (int j = 0; j < B; ++j)
      for (int d = 0; d < dims(); ++d) {
        int pick = 0;
        z.col(j).segment(offset[d], nvec[d]).maxCoeff(&pick);
        actions[j * dims() + d] = pick;
      }
  }

  // Samples bins by inverse CDF (one uniform per dimension and column, column order) after
  // prepare(); deterministic=true takes the argmax instead.
  void sample(int B, Rng& rng, bool deterministic, int32_t* actions) const {
    CMapM ls(logsm_.data(), total, B);
    for (int j = 0; j < B; ++j) {
      for (int d = 0; d < dims(); ++d) {
        const int n = nvec[d];
        int pick = 0;
        if (deterministic) {
          ls.col(j).segment(offset[d], n).maxCoeff(&pick);
        } else {
          const double u = rng.uniform();
          double c = 0;
          pick = n - 1;  // round-off leaves the tail to the last bin
          for (int i = 0; i < n; ++i) {
            c += std::exp(double(ls(offset[d] + i, j)));
            if (u < c) {
              pick = i;
              break;
            }
          }
        }
        actions[j * dims() + d] = pick;
      }
    }
  }
};

template <class T>
struct GaussianHead {
  using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using MapM = Eigen::Map<Mat>;
  using CMapM = Eigen::Map<const Mat>;
  int dim = 0;
  GaussianHead() = default;
  explicit GaussianHead(int d) : dim(d) {}

  static constexpr double kHalfLog2Pi = 0.91893853320467274178;

  // mean (dim x B), log_std [dim], actions (dim x B, column per sample, unclipped).
  void logp_entropy(const CMapM& mean, const T* log_std, const CMapM& a, T* logp,
                    T* entropy) const {
    const int B = int(mean.cols());
    Eigen::Map<const Eigen::Array<T, Eigen::Dynamic, 1>> s(log_std, dim);
    const Eigen::Array<T, Eigen::Dynamic, 1> inv_var = (-T(2) * s).exp();
    const T c = -s.sum() - T(dim * kHalfLog2Pi);
    Eigen::Map<Eigen::Array<T, 1, Eigen::Dynamic>>(logp, B) =
        T(-0.5) * ((a - mean).array().square().colwise() * inv_var).colwise().sum() + c;
    Eigen::Map<Eigen::Array<T, 1, Eigen::Dynamic>>(entropy, B)
        .setConstant(s.sum() + T(dim * (0.5 + kHalfLog2Pi)));
  }

  // dL/dmean (dim x B) into dmean and dL/dlog_std into g_log_std (overwritten).
  void backward(const CMapM& mean, const T* log_std, const CMapM& a, const T* g_logp,
                const T* g_ent, MapM dmean, T* g_log_std) const {
    const int B = int(mean.cols());
    Eigen::Map<const Eigen::Array<T, Eigen::Dynamic, 1>> s(log_std, dim);
    const Eigen::Array<T, Eigen::Dynamic, 1> inv_var = (-T(2) * s).exp();
    Eigen::Map<const Eigen::Array<T, 1, Eigen::Dynamic>> gl(g_logp, B), ge(g_ent, B);
    const auto diff = (a - mean).array();
    dmean.array() = (diff.colwise() * inv_var).rowwise() * gl;
    Eigen::Map<Eigen::Array<T, Eigen::Dynamic, 1>> gs(g_log_std, dim);
    gs = (((diff.square().colwise() * inv_var) - T(1)).rowwise() * gl).rowwise().sum() + ge.sum();
  }

  // a = mean + sigma * N(0, 1) (column order), or the mean when deterministic.
  void sample(const CMapM& mean, const T* log_std, Rng& rng, bool deterministic, T* out) const {
    const int B = int(mean.cols());
    for (int j = 0; j < B; ++j)
      for (int d = 0; d < dim; ++d)
        out[j * dim + d] =
            mean(d, j) + (deterministic ? T(0) : T(std::exp(double(log_std[d])) * rng.normal()));
  }
};

}  // namespace foos
