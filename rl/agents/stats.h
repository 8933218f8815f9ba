// Small statistics of evaluation results: intervals and ratings.
#pragma once

#include <cstdint>
#include <vector>

namespace foos {

// Wilson score interval for k successes in n trials at z = 1.96 (95%); [0, 1] when n = 0.
void wilson_interval(long k, long n, double* lo, double* hi);

// Bradley-Terry ratings of strikers against goalkeepers from head-to-head results: striker
// i scored goals[i G + j] times in games[i G + j] episodes against goalkeeper j, and
// P(striker i scores against goalkeeper j) = 1 / (1 + 10^((R_j - R_i) / 400)) (the Elo
// scale). Fitted by maximum likelihood with a weak Gaussian prior (sd 1000 on the Elo scale)
// that keeps all-win and all-loss records finite, by Newton steps on the log-likelihood,
// then shifted so that the goalkeepers' mean is 0. Returns S striker ratings followed by G
// goalkeeper ratings.
std::vector<double> bradley_terry_ratings(const std::vector<int64_t>& goals,
                                          const std::vector<int64_t>& games, int strikers,
                                          int goalkeepers);

}  // namespace foos
