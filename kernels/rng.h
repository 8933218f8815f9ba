// Counter-based random numbers (Philox4x32-10, Random123; Salmon et al., SC'11).
// A draw is a pure function of (seed, counter): environment i's randomness is keyed by
// (seed, stream, i, episode, step), so it never depends on batch size, lanes or threads.
#pragma once

#include <Random123/philox.h>

#include <array>
#include <cstdint>

namespace foos::kernels {

enum RngStream : uint32_t {
  kStreamSpawn = 1,           // episode start states
  kStreamRandomize = 2,       // an episode's physics and sensor parameters (engine/randomize.cpp)
  kStreamCamera = 3,          // camera noise and lost frames, per step (engine/sensors.cpp)
  kStreamCameraVelocity = 4,  // noise on the exact velocity, per step
  kStreamScriptedBase = 16    // + role: the random scripted policy
};

inline std::array<uint32_t, 4> philox(uint64_t seed, uint32_t stream, uint32_t a, uint32_t b,
                                      uint32_t c) {
  r123::Philox4x32 gen;
  r123::Philox4x32::ctr_type ctr = {{stream, a, b, c}};
  r123::Philox4x32::key_type key = {{uint32_t(seed), uint32_t(seed >> 32)}};
  auto out = gen(ctr, key);
  return {out.v[0], out.v[1], out.v[2], out.v[3]};
}

// Uniform in [0, 1) from the top 24 bits (exactly representable in float).
inline float u01(uint32_t x) {
  return float(x >> 8) * (1.0f / 16777216.0f);
}

}  // namespace foos::kernels
