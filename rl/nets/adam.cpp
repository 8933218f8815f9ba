#include "rl/nets/adam.h"

#include <Eigen/Core>
#include <cmath>

namespace foos {

void Adam::step(float* params, const float* grads, double lr) {
  advance();
  step_range(params, grads, lr, 1.0, 0, m_.size());
}

void Adam::step_range(float* params, const float* grads, double lr, double grad_scale,
                      std::size_t begin, std::size_t end) {
  const float b1 = float(cfg_.beta1), b2 = float(cfg_.beta2);
  const double bc1 = 1.0 - std::pow(cfg_.beta1, double(t_));
  const double bc2 = 1.0 - std::pow(cfg_.beta2, double(t_));
  const float step_size = float(lr / bc1);
  const float inv_sqrt_bc2 = float(1.0 / std::sqrt(bc2));
  const float eps = float(cfg_.eps);
  const Eigen::Index n = Eigen::Index(end - begin);
  Eigen::Map<Eigen::ArrayXf> p(params + begin, n), m(m_.data() + begin, n), v(v_.data() + begin, n);
  Eigen::Map<const Eigen::ArrayXf> g(grads + begin, n);
  const float s = float(grad_scale);
  m = b1 * m + ((1.0f - b1) * s) * g;
  v = b2 * v + ((1.0f - b2) * s * s) * g.square();
  p -= step_size * m / (v.sqrt() * inv_sqrt_bc2 + eps);
}

double clip_grad_norm(float* grads, std::size_t n, double max_norm) {
  Eigen::Map<Eigen::ArrayXf> g(grads, Eigen::Index(n));
  const double norm = std::sqrt(g.cast<double>().square().sum());
  const double coef = max_norm / (norm + 1e-6);
  if (coef < 1.0) g *= float(coef);
  return norm;
}

}  // namespace foos
