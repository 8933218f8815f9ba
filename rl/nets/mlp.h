// A multi-layer perceptron on Eigen, batch-major: activations are column-major (dim x B)
// matrices, one column per sample, so a row-major [B][dim] observation buffer maps onto
// them with Eigen::Map and no copy. Hidden layers use tanh, the last layer is linear.
//
// Parameters live in a caller-owned flat array (one array for actor, critic and log_std, so
// that Adam and the global gradient norm are single loops), each tensor starting on a
// multiple of kParamAlign elements (the padding stays 0). Weights are row-major [out][in]
// like PyTorch's nn.Linear, which is also the checkpoint layout.
//
// Forward:  h_l = tanh(W_l h_{l-1} + b_l) (hidden),  y = W_L h_{L-1} + b_L.
// Backward: d_L = dL/dy;  dW_l += d_l h_{l-1}^T;  db_l += sum_cols(d_l);
//           d_{l-1} = (W_l^T d_l) .* (1 - h_{l-1}^2)   (tanh' = 1 - tanh^2).
// Workspaces are sized once by reserve(); forward/backward never allocate.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "rl/nets/aligned.h"
#include "rl/nets/rng.h"

namespace foos {

template <class T>
class Mlp {
 public:
  using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Vec = Eigen::Matrix<T, Eigen::Dynamic, 1>;
  using MapM = Eigen::Map<Mat>;
  using CMapM = Eigen::Map<const Mat>;

  struct Layer {
    int in = 0, out = 0;
    std::ptrdiff_t w = 0, b = 0;  // offsets of W [out][in] and b [out] in the flat array
  };

  Mlp() = default;
  // sizes = {in, hidden..., out}; the parameters start at `offset` of the flat array.
  Mlp(const std::vector<int>& sizes, std::ptrdiff_t offset) {
    if (sizes.size() < 2) throw std::invalid_argument("mlp: needs at least input and output sizes");
    std::ptrdiff_t o = offset;
    for (size_t l = 0; l + 1 < sizes.size(); ++l) {
      if (sizes[l] <= 0 || sizes[l + 1] <= 0)
        throw std::invalid_argument("mlp: layer sizes must be positive");
      Layer L;
      L.in = sizes[l];
      L.out = sizes[l + 1];
      L.w = o;
      o = align_up(o + std::ptrdiff_t(L.in) * L.out);
      L.b = o;
      o = align_up(o + L.out);
      layers_.push_back(L);
      max_width_ = std::max(max_width_, L.out);
    }
    begin_ = offset;
    end_ = o;
  }

  int in_dim() const { return layers_.front().in; }
  int out_dim() const { return layers_.back().out; }
  const std::vector<Layer>& layers() const { return layers_; }
  std::ptrdiff_t param_begin() const { return begin_; }
  std::ptrdiff_t param_end() const { return end_; }
  int capacity() const { return cap_; }

  // Workspace for batches of up to `batch` columns.
  void reserve(int batch) {
    if (batch <= cap_) return;
    cap_ = batch;
    act_.resize(layers_.size());
    for (size_t l = 0; l < layers_.size(); ++l) act_[l].assign(size_t(layers_[l].out) * cap_, T(0));
    da_.assign(size_t(max_width_) * cap_, T(0));
    db_.assign(size_t(max_width_) * cap_, T(0));
  }

  // x: in x B. Returns the output (out x B), valid until the next forward.
  CMapM forward(const T* params, const CMapM& x) {
    const int B = int(x.cols());
    check_batch(B);
    for (size_t l = 0; l < layers_.size(); ++l) {
      const Layer& L = layers_[l];
      Eigen::Map<const RowMat> W(params + L.w, L.out, L.in);
      Eigen::Map<const Vec> b(params + L.b, L.out);
      MapM h(act_[l].data(), L.out, B);
      if (l == 0)
        h.noalias() = W * x;
      else
        h.noalias() = W * CMapM(act_[l - 1].data(), layers_[l - 1].out, B);
      // Fused bias (+ tanh on hidden layers): one pass over h after the GEMM.
      if (l + 1 < layers_.size())
        h.array() = (h.colwise() + b).array().tanh();
      else
        h.colwise() += b;
    }
    return CMapM(act_.back().data(), out_dim(), B);
  }

  // Writes dL/dparams into grads (overwriting: no zeroing pass) given dL/dy (out x B) for
  // the batch of the last forward(x). The input gradient is not needed (observations are
  // constants).
  void backward(const T* params, T* grads, const CMapM& x, const CMapM& dy) {
    const int B = int(x.cols());
    const int nl = int(layers_.size());
    const T* delta = dy.data();
    for (int l = nl - 1; l >= 0; --l) {
      const Layer& L = layers_[l];
      CMapM d(delta, L.out, B);
      Eigen::Map<RowMat> gW(grads + L.w, L.out, L.in);
      Eigen::Map<Vec> gb(grads + L.b, L.out);
      if (l == 0) {
        gW.noalias() = d * x.transpose();
      } else {
        CMapM hin(act_[l - 1].data(), L.in, B);
        gW.noalias() = d * hin.transpose();
      }
      gb.noalias() = d.rowwise().sum();
      if (l > 0) {
        Eigen::Map<const RowMat> W(params + L.w, L.out, L.in);
        T* next = (delta == da_.data()) ? db_.data() : da_.data();
        MapM dprev(next, L.in, B);
        dprev.noalias() = W.transpose() * d;
        CMapM hin(act_[l - 1].data(), L.in, B);
        dprev.array() *= (T(1) - hin.array().square());
        delta = next;
      }
    }
  }

  // Orthogonal init (torch.nn.init.orthogonal_) with `hidden_gain` on hidden layers and
  // `head_gain` on the last; biases 0.
  void init_orthogonal(T* params, Rng& rng, double hidden_gain, double head_gain) const {
    for (size_t l = 0; l < layers_.size(); ++l) {
      const Layer& L = layers_[l];
      const double gain = (l + 1 < layers_.size()) ? hidden_gain : head_gain;
      orthogonal(params + L.w, L.out, L.in, gain, rng);
      for (int i = 0; i < L.out; ++i) params[L.b + i] = T(0);
    }
  }

  // torch's recipe: Q of the QR of a Gaussian (rows x cols, transposed when rows < cols),
  // columns signed by diag(R), times gain. Written row-major [rows][cols].
  static void orthogonal(T* w, int rows, int cols, double gain, Rng& rng) {
    const bool tr = rows < cols;
    const int m = tr ? cols : rows, n = tr ? rows : cols;
    Eigen::MatrixXd a(m, n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < m; ++i) a(i, j) = rng.normal();
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
    Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(m, n);
    const Eigen::MatrixXd r = qr.matrixQR().topRows(n).template triangularView<Eigen::Upper>();
    for (int j = 0; j < n; ++j)
      if (r(j, j) < 0) q.col(j) = -q.col(j);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j)
        w[std::ptrdiff_t(i) * cols + j] = T(gain * (tr ? q(j, i) : q(i, j)));
  }

 private:
  void check_batch(int B) const {
    if (B > cap_)
      throw std::logic_error("mlp: batch of " + std::to_string(B) + " exceeds the reserved " +
                             std::to_string(cap_) + " (call reserve)");
  }
  std::vector<Layer> layers_;
  std::ptrdiff_t begin_ = 0, end_ = 0;
  int max_width_ = 0;
  int cap_ = 0;
  std::vector<AlignedVector<T>> act_;
  AlignedVector<T> da_, db_;
};

}  // namespace foos
