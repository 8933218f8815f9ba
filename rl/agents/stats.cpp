#include "rl/agents/stats.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace foos {

void wilson_interval(long k, long n, double* lo, double* hi) {
  // Wilson (1927): (p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n).
  if (n <= 0) {
    *lo = 0, *hi = 1;
    return;
  }
  const double z = 1.959963984540054, p = double(k) / double(n), nn = double(n);
  const double denom = 1 + z * z / nn;
  const double centre = (p + z * z / (2 * nn)) / denom;
  const double half = z * std::sqrt(p * (1 - p) / nn + z * z / (4 * nn * nn)) / denom;
  // at p = 0 (p = 1) the bound is 0 (1) exactly; rounding would leave it a few ulps off
  *lo = k <= 0 ? 0.0 : std::max(0.0, centre - half);
  *hi = k >= n ? 1.0 : std::min(1.0, centre + half);
}

PairedRatio paired_ratio_interval(long both, long only1, long only2) {
  if (both < 0 || only1 < 0 || only2 < 0)
    throw std::invalid_argument("paired_ratio_interval: counts must be non-negative");
  double a = double(both), b = double(only1), c = double(only2);
  if (a + b <= 0 || a + c <= 0) b += 0.5, c += 0.5;
  const double z = 1.959963984540054;
  const double log_ratio = std::log((a + b) / (a + c));
  const double sd = std::sqrt((b + c) / ((a + b) * (a + c)));
  return {std::exp(log_ratio), std::exp(log_ratio - z * sd), std::exp(log_ratio + z * sd)};
}

std::vector<double> bradley_terry_ratings(const std::vector<int64_t>& goals,
                                          const std::vector<int64_t>& games, int S, int G) {
  if (S < 1 || G < 1 || goals.size() != size_t(S) * G || games.size() != goals.size())
    throw std::invalid_argument("bradley_terry_ratings: a strikers x goalkeepers record needed");
  // natural-log scale r; Elo = r * 400 / ln 10. Prior r ~ N(0, s^2), s = 1000 Elo.
  const double to_elo = 400.0 / std::log(10.0), prior = 1.0 / std::pow(1000.0 / to_elo, 2);
  const int n = S + G;
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  for (int it = 0; it < 100; ++it) {
    Eigen::VectorXd grad = -prior * r;
    Eigen::MatrixXd hess = -prior * Eigen::MatrixXd::Identity(n, n);
    for (int i = 0; i < S; ++i)
      for (int j = 0; j < G; ++j) {
        const double w = double(goals[size_t(i) * G + j]), m = double(games[size_t(i) * G + j]);
        if (m <= 0) continue;
        const double p = 1.0 / (1.0 + std::exp(r[S + j] - r[i]));
        // d/dr_i log L = w - m p; d/dr_j = -(w - m p); the Hessian is -m p (1 - p) [1 -1; -1 1]
        const double g = w - m * p, h = m * p * (1 - p);
        grad[i] += g, grad[S + j] -= g;
        hess(i, i) -= h, hess(S + j, S + j) -= h, hess(i, S + j) += h, hess(S + j, i) += h;
      }
    const Eigen::VectorXd step = hess.ldlt().solve(-grad);
    r += step;
    if (step.cwiseAbs().maxCoeff() < 1e-10) break;
  }
  const double shift = r.tail(G).mean();
  std::vector<double> out(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) out[size_t(k)] = (r[k] - shift) * to_elo;
  return out;
}

}  // namespace foos
