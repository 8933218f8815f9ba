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
#include <type_traits>

namespace foos::lanes {

// Lanes of a chunk. With AVX-512 a value spans two registers: each operation is two
// independent instructions, which hides the latency of the sequential-impulse chain (every
// contact waits for the ball velocity the previous one left). Without AVX-512, 16 lanes
// (two AVX2 or four SSE registers) keep the values in registers; so does g++, which
// spills the 32-lane values. No result depends on
// kLanes: every lane's trajectory is independent of the other lanes of its chunk.
#if defined(FOOS_LANES)
inline constexpr int kLanes = FOOS_LANES;  // cmake -DFOOS_LANES=N, for measuring the choice
#elif defined(__AVX512F__) && defined(__clang__)
inline constexpr int kLanes = 32;
#else
inline constexpr int kLanes = 16;
#endif

// The instruction set the lane types compile to, for benchmark reports.
#if defined(__AVX512F__)
inline constexpr const char* kSimdName = "AVX-512";
#elif defined(__AVX2__)
inline constexpr const char* kSimdName = "AVX2";
#elif defined(__AVX__)
inline constexpr const char* kSimdName = "AVX";
#else
inline constexpr const char* kSimdName = "SSE";
#endif

// N lanes of floats and of int32 (masks: -1 true, 0 false).
template <int N>
struct Vec {
  typedef float F __attribute__((vector_size(N * sizeof(float))));
  typedef int32_t I __attribute__((vector_size(N * sizeof(int32_t))));
};

// Small batches (fewer environments than kLanes) step chunks of kNarrowLanes instead, so a
// single environment does not pay for 31 padding lanes. Every lane executes the same
// instructions at any width, so the narrow and the wide chunks give the same bits.
inline constexpr int kNarrowLanes = 8;

using FloatW = Vec<kLanes>::F;
using MaskW = Vec<kLanes>::I;
using IntW = Vec<kLanes>::I;

// Lane count of a vector type (float or int32 lanes) of the widths the kernels use (8, 16
// or 32); 0 for anything else.
template <class V, int N>
inline constexpr bool is_vec_of =
    std::is_same_v<V, typename Vec<N>::F> || std::is_same_v<V, typename Vec<N>::I>;
template <class V>
inline constexpr int lanes_of = is_vec_of<V, 8>    ? 8
                                : is_vec_of<V, 16> ? 16
                                : is_vec_of<V, 32> ? 32
                                                   : 0;
static_assert(lanes_of<FloatW> == kLanes && lanes_of<Vec<kNarrowLanes>::F> == kNarrowLanes,
              "kLanes and kNarrowLanes are 8, 16 or 32");

template <class V>
concept FloatLanes = lanes_of<V> >
0 && sizeof(V) == lanes_of<V> * sizeof(float) && requires(V v) {
  v[0] + 1.0f;
}
&&!requires(V v) {
  v[0] | 1;
};
template <class V>
concept IntLanes = lanes_of<V> >
0 && requires(V v) {
  v[0] | 1;
};

template <class F>
struct MaskOf {
  using type = typename Vec<lanes_of<F>>::I;
};
template <>
struct MaskOf<float> {
  using type = bool;
};
template <class F>
using Mask = typename MaskOf<F>::type;

// --- construction and memory ---
template <class F>
inline F splat(float x) {
  if constexpr (std::is_same_v<F, float>)
    return x;
  else
    return F{} + x;
}

// V's lanes from / to consecutive elements (float lanes from floats, int lanes from int32).
template <class V = FloatW, class T>
inline V load(const T* p) {
  static_assert(sizeof(T) == sizeof(float));
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class T, class V>
inline void store(T* p, V v) {
  static_assert(sizeof(T) == sizeof(float) && lanes_of<V> > 0);
  std::memcpy(p, &v, sizeof v);
}

// --- selects and masks ---
inline float select(bool m, float a, float b) {
  return m ? a : b;
}
template <FloatLanes F>
inline F select(Mask<F> m, F a, F b) {
  return m ? a : b;
}
inline bool mand(bool a, bool b) {
  return a && b;
}
template <IntLanes M>
inline M mand(M a, M b) {
  return a & b;
}
inline bool mor(bool a, bool b) {
  return a || b;
}
template <IntLanes M>
inline M mor(M a, M b) {
  return a | b;
}
inline bool mnot(bool a) {
  return !a;
}
template <IntLanes M>
inline M mnot(M a) {
  return ~a;
}
inline bool any_lane(bool m) {
  return m;
}
template <IntLanes M>
inline bool any_lane(M m) {
  int32_t acc = 0;
#pragma GCC unroll 64
  for (int i = 0; i < lanes_of<M>; ++i) acc |= m[i];
  return acc != 0;
}
inline float mask_to_float(bool m) {
  return m ? 1.0f : 0.0f;
}
template <IntLanes M>
inline auto mask_to_float(M m) {
  using F = typename Vec<lanes_of<M>>::F;
  return m ? splat<F>(1.0f) : splat<F>(0.0f);
}

// --- arithmetic (elementwise; loops over a constant trip count vectorise to one instruction) ---
inline float vmin(float a, float b) {
  return a < b ? a : b;
}
template <FloatLanes F>
inline F vmin(F a, F b) {
  return a < b ? a : b;
}
inline float vmax(float a, float b) {
  return a > b ? a : b;
}
template <FloatLanes F>
inline F vmax(F a, F b) {
  return a > b ? a : b;
}
inline float vclamp(float x, float lo, float hi) {
  return vmin(vmax(x, lo), hi);
}
template <FloatLanes F>
inline F vclamp(F x, F lo, F hi) {
  return vmin(vmax(x, lo), hi);
}
template <FloatLanes F>
inline F vclamp(F x, float lo, float hi) {
  return vclamp(x, splat<F>(lo), splat<F>(hi));
}
// A scalar builtin lane by lane: the loop over a constant lane count vectorises to one
// instruction per register (vsqrtps, vrndscaleps, an and-mask for fabs).
template <FloatLanes F, class Op>
inline F per_lane(F a, Op op) {
  F r;
#pragma GCC unroll 64
  for (int i = 0; i < lanes_of<F>; ++i) r[i] = op(a[i]);
  return r;
}
inline float vabs(float a) {
  return std::fabs(a);
}
template <FloatLanes F>
inline F vabs(F a) {
  return per_lane(a, [](float x) { return __builtin_fabsf(x); });
}
inline float vsqrt(float a) {
  return std::sqrt(a);
}
template <FloatLanes F>
inline F vsqrt(F a) {
  return per_lane(a, [](float x) { return __builtin_sqrtf(x); });
}
inline float vfloor(float a) {
  return std::floor(a);
}
template <FloatLanes F>
inline F vfloor(F a) {
  return per_lane(a, [](float x) { return __builtin_floorf(x); });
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
