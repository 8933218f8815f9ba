// Lane types for the lockstep kernels.
//
// A kernel is written once as a template over the lane type F and its mask type M:
//   F = float,  M = bool   -> the plain scalar reference (one environment, real branches)
//   F = FloatW, M = MaskW  -> kLanes environments at once (GCC/Clang vector extensions)
// Every operation a kernel uses is listed here, so the SIMD and scalar paths evaluate the
// same equations in the same order and one can test the other (Box2D v3's b2FloatW idea).
// There is no -ffast-math: each lane takes exactly the instructions of every other lane,
// which keeps an environment's trajectory independent of its neighbours in the batch.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace foos::lanes {

// Lanes of a chunk. With AVX-512 a value spans two registers: each operation is two
// independent instructions, which hides the latency of the sequential-impulse chain (every
// contact waits for the ball velocity the previous one left). Without AVX-512, 16 lanes
// (two AVX2 or four SSE registers) keep the values in registers; so does g++, which
// spills the 32-lane values. No result depends on
// kLanes: every lane's trajectory is independent of the other lanes of its chunk.
#if defined(__AVX512F__) && defined(__clang__)
inline constexpr int kLanes = 32;
#else
inline constexpr int kLanes = 16;
#endif

typedef float FloatW __attribute__((vector_size(kLanes * sizeof(float))));
typedef int32_t MaskW __attribute__((vector_size(kLanes * sizeof(int32_t))));  // -1 true, 0 false
typedef int32_t IntW __attribute__((vector_size(kLanes * sizeof(int32_t))));

template <class F>
struct MaskOf;
template <>
struct MaskOf<float> {
  using type = bool;
};
template <>
struct MaskOf<FloatW> {
  using type = MaskW;
};
template <class F>
using Mask = typename MaskOf<F>::type;

// --- construction and memory ---
template <class F>
inline F splat(float x);
template <>
inline float splat<float>(float x) {
  return x;
}
template <>
inline FloatW splat<FloatW>(float x) {
  return FloatW{} + x;
}

inline FloatW load(const float* p) {
  FloatW v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, FloatW v) {
  std::memcpy(p, &v, sizeof v);
}
inline float load1(const float* p) {
  return *p;
}

// --- selects and masks ---
inline float select(bool m, float a, float b) {
  return m ? a : b;
}
inline FloatW select(MaskW m, FloatW a, FloatW b) {
  return m ? a : b;
}
inline bool mand(bool a, bool b) {
  return a && b;
}
inline MaskW mand(MaskW a, MaskW b) {
  return a & b;
}
inline bool mor(bool a, bool b) {
  return a || b;
}
inline MaskW mor(MaskW a, MaskW b) {
  return a | b;
}
inline bool mnot(bool a) {
  return !a;
}
inline MaskW mnot(MaskW a) {
  return ~a;
}
inline bool any_lane(bool m) {
  return m;
}
inline bool any_lane(MaskW m) {
  int32_t acc = 0;
#pragma GCC unroll 64
  for (int i = 0; i < kLanes; ++i) acc |= m[i];
  return acc != 0;
}
inline float mask_to_float(bool m) {
  return m ? 1.0f : 0.0f;
}
inline FloatW mask_to_float(MaskW m) {
  return m ? splat<FloatW>(1.0f) : splat<FloatW>(0.0f);
}

// --- arithmetic (elementwise; loops over a constant trip count vectorise to one instruction) ---
inline float vmin(float a, float b) {
  return a < b ? a : b;
}
inline FloatW vmin(FloatW a, FloatW b) {
  return a < b ? a : b;
}
inline float vmax(float a, float b) {
  return a > b ? a : b;
}
inline FloatW vmax(FloatW a, FloatW b) {
  return a > b ? a : b;
}
inline float vclamp(float x, float lo, float hi) {
  return vmin(vmax(x, lo), hi);
}
inline FloatW vclamp(FloatW x, FloatW lo, FloatW hi) {
  return vmin(vmax(x, lo), hi);
}
inline FloatW vclamp(FloatW x, float lo, float hi) {
  return vclamp(x, splat<FloatW>(lo), splat<FloatW>(hi));
}
inline float vabs(float a) {
  return std::fabs(a);
}
inline FloatW vabs(FloatW a) {
  FloatW r;
#pragma GCC unroll 64
  for (int i = 0; i < kLanes; ++i) r[i] = __builtin_fabsf(a[i]);
  return r;
}
inline float vsqrt(float a) {
  return std::sqrt(a);
}
inline FloatW vsqrt(FloatW a) {
  FloatW r;
#pragma GCC unroll 64
  for (int i = 0; i < kLanes; ++i) r[i] = __builtin_sqrtf(a[i]);
  return r;
}
inline float vfloor(float a) {
  return std::floor(a);
}
inline FloatW vfloor(FloatW a) {
  FloatW r;
#pragma GCC unroll 64
  for (int i = 0; i < kLanes; ++i) r[i] = __builtin_floorf(a[i]);
  return r;
}
// Elementwise multiply-add written as two operations. With FMA contraction the compiler may
// fuse it, identically on every lane (scalar reference and SIMD may then differ in the last
// bit; tests compare them with a tolerance, lanes against lanes bit for bit).
template <class F>
inline F sign_of(F x) {
  return select(x < 0.0f, splat<F>(-1.0f), splat<F>(1.0f));
}

// sin and cos of x in [-pi, pi]: fold to [-pi/2, pi/2] (sin(x) = sin(+-pi - x),
// cos(x) = -cos(+-pi - x)), then Taylor series to x^11 (sin) and x^12 (cos). The
// truncation error is below (pi/2)^13 / 13! = 6e-8 and (pi/2)^14 / 14! = 7e-9, under float
// rounding; the same code serves both lane types.
template <class F>
inline void vsincos(F x, F& s, F& c) {
  constexpr float kPi = 3.14159265358979f;
  constexpr float kHalfPi = 1.57079632679490f;
  auto big = vabs(x) > kHalfPi;
  F folded = select(big, sign_of(x) * kPi - x, x);
  F x2 = folded * folded;
  F sp = splat<F>(-1.0f / 39916800.0f);
  sp = sp * x2 + (1.0f / 362880.0f);
  sp = sp * x2 - (1.0f / 5040.0f);
  sp = sp * x2 + (1.0f / 120.0f);
  sp = sp * x2 - (1.0f / 6.0f);
  s = folded + folded * x2 * sp;
  F cp = splat<F>(1.0f / 479001600.0f);
  cp = cp * x2 - (1.0f / 3628800.0f);
  cp = cp * x2 + (1.0f / 40320.0f);
  cp = cp * x2 - (1.0f / 720.0f);
  cp = cp * x2 + (1.0f / 24.0f);
  cp = cp * x2 - 0.5f;
  F cf = 1.0f + x2 * cp;
  c = select(big, -cf, cf);
}

// Wraps an angle to [-pi, pi).
template <class F>
inline F wrap_angle(F a) {
  constexpr float kPi = 3.14159265358979f;
  constexpr float kTwoPi = 6.28318530717959f;
  return a - kTwoPi * vfloor((a + kPi) * (1.0f / kTwoPi));
}

}  // namespace foos::lanes
