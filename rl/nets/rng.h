// Counter-based random numbers for the learner (Philox4x32-10, Random123).
//
// The whole state is (key, stream, counter, position in the current block): four integers,
// so a checkpoint stores it exactly and a resumed run draws the same numbers.
#pragma once

#include <Random123/philox.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace foos {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0, uint64_t stream = 0) : key_(seed), stream_(stream) {}

  uint32_t next_u32() {
    if (pos_ == 4) refill();
    return buf_[pos_++];
  }
  uint64_t next_u64() { return (uint64_t(next_u32()) << 32) | next_u32(); }
  // Uniform in [0, 1) with 24 (float) or 53 (double) random bits.
  float uniform_float() { return float(next_u32() >> 8) * (1.0f / 16777216.0f); }
  double uniform() { return double(next_u64() >> 11) * (1.0 / 9007199254740992.0); }
  // Standard normal by Box-Muller (one value per two uniforms; the second is discarded so
  // that the state stays four integers).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // Uniform integer in [0, n), unbiased (Lemire's multiply-and-reject).
  uint64_t below(uint64_t n) {
    if (n <= 1) return 0;
    for (;;) {
      const unsigned __int128 m = (unsigned __int128)next_u64() * n;
      const uint64_t lo = uint64_t(m);
      if (lo >= n || lo >= (0 - n) % n) return uint64_t(m >> 64);
    }
  }

  std::vector<uint64_t> state() const { return {key_, stream_, counter_, uint64_t(pos_)}; }
  void set_state(const std::vector<uint64_t>& s) {
    if (s.size() != 4 || s[3] > 4)
      throw std::invalid_argument("rng state: expected 4 words (key, stream, counter, pos <= 4)");
    key_ = s[0];
    stream_ = s[1];
    counter_ = s[2];
    pos_ = int(s[3]);
    if (pos_ < 4) {  // regenerate the block the position points into
      --counter_;
      refill();
      pos_ = int(s[3]);
    }
  }

 private:
  void refill() {
    r123::Philox4x32 gen;
    r123::Philox4x32::ctr_type c = {
        {uint32_t(counter_), uint32_t(counter_ >> 32), uint32_t(stream_), uint32_t(stream_ >> 32)}};
    r123::Philox4x32::key_type k = {{uint32_t(key_), uint32_t(key_ >> 32)}};
    const auto r = gen(c, k);
    for (int i = 0; i < 4; ++i) buf_[i] = r[i];
    ++counter_;
    pos_ = 0;
  }
  uint64_t key_, stream_;
  uint64_t counter_ = 0;
  uint32_t buf_[4] = {0, 0, 0, 0};
  int pos_ = 4;
};

}  // namespace foos
