// Running observation and return normalisation with SB3's VecNormalize semantics.
//
// RunningMeanStd: mean 0, var 1, count 1e-4 at the start; each batch of n rows updates by
// Chan's parallel formula with the batch's mean and population variance:
//   delta = mb - m,  N = c + n,  m += delta n / N,
//   var = (var c + vb n + delta^2 c n / N) / N,  c = N.
// Observations: clip((o - mean) / sqrt(var + 1e-8), -clip, clip).
// Returns: ret = gamma ret + r, update the statistics with ret (per step, all envs as a
// batch), r / sqrt(var + 1e-8) clipped to +/-clip (no mean subtraction); ret = 0 where the
// episode ended.
#pragma once

#include <cstdint>
#include <vector>

namespace foos {

class RunningMeanStd {
 public:
  RunningMeanStd() = default;
  explicit RunningMeanStd(int dim) : mean_(dim, 0.0), var_(dim, 1.0) {}
  int dim() const { return int(mean_.size()); }
  // rows: [n][dim] row-major
  void update(const float* rows, int n);
  void update(const double* rows, int n);
  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& var() const { return var_; }
  double count() const { return count_; }
  void set(std::vector<double> mean, std::vector<double> var, double count);

 private:
  template <class S>
  void update_impl(const S* rows, int n);
  std::vector<double> mean_, var_;
  double count_ = 1e-4;
};

class ObsNormalizer {
 public:
  ObsNormalizer() = default;
  ObsNormalizer(int dim, bool enabled, double clip = 10.0, double eps = 1e-8);
  bool enabled() const { return enabled_; }
  int dim() const { return rms_.dim(); }
  // Updates the statistics with rows [n][dim] (no-op when disabled or frozen).
  void update(const float* rows, int n);
  // In place: rows [n][dim] -> normalised (no-op when disabled).
  void normalize(float* rows, int n) const;
  void set_frozen(bool f) { frozen_ = f; }
  bool frozen() const { return frozen_; }
  const RunningMeanStd& stats() const { return rms_; }
  void set_stats(std::vector<double> mean, std::vector<double> var, double count);
  double clip() const { return clip_; }
  // What normalize() applies, in float: shift = float(mean), scale = float(1 / sqrt(var + eps))
  // (the inverse square root in double); an exported policy reproduces it bit for bit.
  const std::vector<float>& shift() const { return shift_; }
  const std::vector<float>& scale() const { return scale_; }

 private:
  void refresh();
  RunningMeanStd rms_;
  bool enabled_ = false, frozen_ = false;
  double clip_ = 10.0, eps_ = 1e-8;
  std::vector<float> shift_, scale_;  // float copies of mean and 1 / sqrt(var + eps)
};

class ReturnNormalizer {
 public:
  ReturnNormalizer() = default;
  ReturnNormalizer(int num_envs, bool enabled, double gamma, double clip = 10.0, double eps = 1e-8);
  bool enabled() const { return enabled_; }
  // In place on rewards [E] of one step; done [E] marks episodes that ended in this step.
  void step(float* rewards, const uint8_t* done);
  const RunningMeanStd& stats() const { return rms_; }
  void set_stats(std::vector<double> mean, std::vector<double> var, double count);
  std::vector<double>& running() { return ret_; }
  const std::vector<double>& running() const { return ret_; }

 private:
  RunningMeanStd rms_{1};
  std::vector<double> ret_;
  bool enabled_ = false;
  double gamma_ = 0.99, clip_ = 10.0, eps_ = 1e-8;
};

}  // namespace foos
