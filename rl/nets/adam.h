// Adam (torch.optim.Adam, as SB3 uses it) over one flat parameter array, and the global
// gradient-norm clipping of torch.nn.utils.clip_grad_norm_.
//   m = b1 m + (1 - b1) g,  v = b2 v + (1 - b2) g^2,  t += 1,
//   p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rl/nets/aligned.h"

namespace foos {

struct AdamConfig {
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-5;  // SB3's PPO passes eps = 1e-5
};

class Adam {
 public:
  Adam() = default;
  Adam(std::size_t n, AdamConfig cfg = {}) : cfg_(cfg), m_(n, 0.0f), v_(n, 0.0f) {}
  void step(float* params, const float* grads, double lr);
  // The same step split so that disjoint ranges run on different threads: advance() once,
  // then step_range() over ranges covering [0, size()); grads are multiplied by
  // grad_scale first (the gradient-norm clip coefficient).
  void advance() { ++t_; }
  void step_range(float* params, const float* grads, double lr, double grad_scale,
                  std::size_t begin, std::size_t end);
  std::size_t size() const { return m_.size(); }
  int64_t steps() const { return t_; }
  AlignedVector<float>& m() { return m_; }
  AlignedVector<float>& v() { return v_; }
  const AlignedVector<float>& m() const { return m_; }
  const AlignedVector<float>& v() const { return v_; }
  void set_steps(int64_t t) { t_ = t; }
  const AdamConfig& config() const { return cfg_; }

 private:
  AdamConfig cfg_;
  AlignedVector<float> m_, v_;
  int64_t t_ = 0;
};

// Scales grads by min(1, max_norm / (||g||_2 + 1e-6)) and returns the norm before clipping.
double clip_grad_norm(float* grads, std::size_t n, double max_norm);

}  // namespace foos
