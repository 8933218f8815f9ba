// Small statistics of evaluation results: intervals and ratings.
#pragma once

#include <cstdint>
#include <vector>

namespace foos {

// Wilson score interval for k successes in n trials at z = 1.96 (95%); [0, 1] when n = 0.
void wilson_interval(long k, long n, double* lo, double* hi);

// The ratio of two rates measured on the same episodes, and its 95 % interval. Episode i was
// played twice, under conditions 1 and 2 (the same spawn and seeds, so the outcomes pair):
// `both` episodes had the event under both, `only1` under 1 alone, `only2` under 2 alone.
// ratio = p1 / p2 = (both + only1) / (both + only2). Paired episodes that agree carry no
// noise of the difference; the interval comes from the delta method on the log,
//   Var ln(p1 / p2) = (only1 + only2) / ((both + only1)(both + only2))
// (Nam and Blackwelder 2002), which follows from Var p = p(1 - p)/n and
// Cov(p1, p2) = (both/n - p1 p2)/n: [p1 + p2 - 2 both/n] / (n p1 p2). Wald at z = 1.96 on
// the log. When either rate is 0, 0.5 is added to only1 and only2 (the ratio is then all but
// unknown, and the interval is wide).
struct PairedRatio {
  double ratio = 1, lo = 1, hi = 1;
};
PairedRatio paired_ratio_interval(long both, long only1, long only2);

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
