// Per-dimension histograms of the raw observations a learner sees during training (before
// VecNormalize), for the dropout permutation test of the paper's section 4.3 (its reference
// [15]; rl/experiments/importance.h, docs/experiments.md), and a seeded sampler that draws "false
// but realistic" values from them.
//
// Every dimension has `bins` equal bins over the observation encoding's range [lo, hi]
// ([-1, 1]: every channel is scaled to it, engine/table.h); values outside it (never, for
// the engine's channels) count in the edge bins. The exact smallest and largest value seen
// per dimension are kept too, so that a draw never leaves the recorded support.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace foos {

struct ObsHistograms {
  int dims = 0, bins = 64;
  double lo = -1.0, hi = 1.0;
  int64_t rows = 0;             // observation rows recorded
  std::vector<int64_t> counts;  // [dims][bins]
  std::vector<float> min, max;  // per dimension, of the values seen (+inf / -inf while none)

  ObsHistograms() = default;
  ObsHistograms(int dims, int bins = 64, double lo = -1.0, double hi = 1.0);
  // Adds `n` rows of `dims` values.
  void add(const float* obs, int n);
  int bin_of(float v) const;
  int64_t count(int dim, int bin) const { return counts[size_t(dim) * size_t(bins) + size_t(bin)]; }

  // {"format": "foos-obs-histograms-1", dims, bins, lo, hi, rows, min, max, counts
  // [dims][bins]}; floats round-trip exactly.
  nlohmann::json to_json() const;
  // Throws std::invalid_argument naming `source` and the bad key.
  static ObsHistograms from_json(const nlohmann::json& j, const std::string& source);
};

// Draws values of one dimension from its histogram: a bin with probability count / rows,
// then uniformly within the bin, restricted to [min, max] of the values seen. The stream is
// mt19937_64 (bit for bit the same on every standard library; the uniform variates are
// built from its raw output), so a seed gives the same draws everywhere.
class HistogramSampler {
 public:
  // Throws std::invalid_argument when the histograms hold no rows.
  HistogramSampler(const ObsHistograms& h, uint64_t seed);
  float draw(int dim);

 private:
  double uniform();  // [0, 1)
  const ObsHistograms* h_;
  std::vector<std::vector<int64_t>> cum_;  // per dimension: cumulative counts
  std::mt19937_64 rng_;
};

}  // namespace foos
