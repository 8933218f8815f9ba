// Observation histograms and their sampler (rl/train/obs_histogram.h).
#include "rl/train/obs_histogram.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace foos {

ObsHistograms::ObsHistograms(int d, int b, double l, double h) : dims(d), bins(b), lo(l), hi(h) {
  if (d < 1 || b < 1 || !(h > l))
    throw std::invalid_argument("observation histograms: need dims >= 1, bins >= 1, hi > lo");
  counts.assign(size_t(d) * size_t(b), 0);
  min.assign(size_t(d), std::numeric_limits<float>::infinity());
  max.assign(size_t(d), -std::numeric_limits<float>::infinity());
}

int ObsHistograms::bin_of(float v) const {
  const double x = (double(v) - lo) / (hi - lo) * bins;
  if (!(x >= 0)) return 0;  // below, or NaN
  return std::min(bins - 1, int(x));
}

void ObsHistograms::add(const float* obs, int n) {
  for (int r = 0; r < n; ++r) {
    const float* row = obs + size_t(r) * size_t(dims);
    for (int d = 0; d < dims; ++d) {
      const float v = row[d];
      ++counts[size_t(d) * size_t(bins) + size_t(bin_of(v))];
      min[size_t(d)] = std::min(min[size_t(d)], v);
      max[size_t(d)] = std::max(max[size_t(d)], v);
    }
  }
  rows += n;
}

nlohmann::json ObsHistograms::to_json() const {
  nlohmann::json c = nlohmann::json::array();
  for (int d = 0; d < dims; ++d)
    c.push_back(std::vector<int64_t>(counts.begin() + std::ptrdiff_t(d) * bins,
                                     counts.begin() + std::ptrdiff_t(d + 1) * bins));
  // while nothing is recorded min/max are infinite, which JSON cannot hold: null
  auto finite = [](const std::vector<float>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (float x : v) a.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json());
    return a;
  };
  return {{"format", "foos-obs-histograms-1"},
          {"dims", dims},
          {"bins", bins},
          {"lo", lo},
          {"hi", hi},
          {"rows", rows},
          {"min", finite(min)},
          {"max", finite(max)},
          {"counts", c}};
}

ObsHistograms ObsHistograms::from_json(const nlohmann::json& j, const std::string& source) {
  try {
    if (j.at("format") != "foos-obs-histograms-1")
      throw std::invalid_argument(
          fmt::format("{}: key 'format' is {}, expected \"foos-obs-histograms-1\"", source,
                      j.at("format").dump()));
    ObsHistograms h(j.at("dims").get<int>(), j.at("bins").get<int>(), j.at("lo").get<double>(),
                    j.at("hi").get<double>());
    h.rows = j.at("rows").get<int64_t>();
    const auto& c = j.at("counts");
    const auto& mn = j.at("min");
    const auto& mx = j.at("max");
    if (c.size() != size_t(h.dims) || mn.size() != size_t(h.dims) || mx.size() != size_t(h.dims))
      throw std::invalid_argument(fmt::format(
          "{}: 'counts', 'min' and 'max' must have 'dims' ({}) entries", source, h.dims));
    for (int d = 0; d < h.dims; ++d) {
      const auto row = c.at(size_t(d)).get<std::vector<int64_t>>();
      if (row.size() != size_t(h.bins))
        throw std::invalid_argument(
            fmt::format("{}: counts[{}] has {} bins, 'bins' is {}", source, d, row.size(), h.bins));
      int64_t sum = 0;
      for (size_t b = 0; b < row.size(); ++b) {
        if (row[b] < 0) throw std::invalid_argument(fmt::format("{}: negative count", source));
        h.counts[size_t(d) * size_t(h.bins) + b] = row[b];
        sum += row[b];
      }
      if (sum != h.rows)
        throw std::invalid_argument(fmt::format(
            "{}: counts[{}] sums to {}, 'rows' is {} (a damaged file)", source, d, sum, h.rows));
      if (!mn.at(size_t(d)).is_null()) h.min[size_t(d)] = mn.at(size_t(d)).get<float>();
      if (!mx.at(size_t(d)).is_null()) h.max[size_t(d)] = mx.at(size_t(d)).get<float>();
    }
    return h;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(fmt::format("{}: {}", source, e.what()));
  }
}

HistogramSampler::HistogramSampler(const ObsHistograms& h, uint64_t seed) : h_(&h), rng_(seed) {
  if (h.rows < 1)
    throw std::invalid_argument("observation histograms: no observations recorded to draw from");
  cum_.resize(size_t(h.dims));
  for (int d = 0; d < h.dims; ++d) {
    int64_t s = 0;
    for (int b = 0; b < h.bins; ++b) cum_[size_t(d)].push_back(s += h.count(d, b));
  }
}

double HistogramSampler::uniform() {
  return double(rng_() >> 11) * 0x1.0p-53;
}

float HistogramSampler::draw(int dim) {
  const auto& c = cum_[size_t(dim)];
  const int64_t k = int64_t(uniform() * double(h_->rows));  // in [0, rows)
  const int b = int(std::upper_bound(c.begin(), c.end(), k) - c.begin());
  const double w = (h_->hi - h_->lo) / h_->bins;
  double a = h_->lo + w * b, z = a + w;
  if (b == 0) a = -INFINITY;  // the edge bins also hold what lay outside [lo, hi]
  if (b == h_->bins - 1) z = INFINITY;
  a = std::max(a, double(h_->min[size_t(dim)]));
  z = std::min(z, double(h_->max[size_t(dim)]));
  if (!(z > a)) return float(a);  // one value seen in that bin's part of the support
  const float v = float(a + (z - a) * uniform());
  return std::clamp(v, h_->min[size_t(dim)], h_->max[size_t(dim)]);
}

}  // namespace foos
