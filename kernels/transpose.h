// Feature tiles to row-major observations.
//
// The observation writer computes a chunk's observations feature by feature (one lane per
// environment): tile[k][l] is feature k of lane l. The caller's buffer is row-major,
// [environment][feature]. This turns the first `rows` lanes of a tile into rows.
//
// With AVX-512, blocks of 16 features x 16 lanes are transposed in registers (the usual
// four rounds of unpack and 128-bit lane shuffles) and each row is written with one masked
// store; with AVX2 the same in blocks of 8 x 8 (three rounds, plain stores); elsewhere, and as the
// reference the tests compare them with, element by element.
#pragma once

#include <cstdint>

#include "kernels/lanes.h"

#if defined(__AVX2__)
#include <immintrin.h>
#endif

// g++ 12 warns inside its own AVX-512 shuffle intrinsics (their undefined pass-through
// operand, GCC bug 105593); the code below initialises every register it uses.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace foos::kernels {

// Reference: dst[l * dim + k] = tile[k * N + l] for l < rows <= N, k < dim.
template <int N>
inline void tile_to_rows_reference(const float* tile, int dim, int rows, float* dst) {
  for (int l = 0; l < rows; ++l)
    for (int k = 0; k < dim; ++k) dst[l * dim + k] = tile[k * N + l];
}

// One register of floats and its view as doubles, at the width this build compiles the
// transpose for; FOOS_MM(op) names that width's intrinsic (_mm512_op or _mm256_op).
#if defined(__AVX512F__)
using FloatReg = __m512;
using DoubleReg = __m512d;
#define FOOS_MM(op) _mm512_##op
#elif defined(__AVX2__)
using FloatReg = __m256;
using DoubleReg = __m256d;
#define FOOS_MM(op) _mm256_##op
#endif

#if defined(__AVX2__)
// Floats of a register: the transpose's block is kRegFloats x kRegFloats.
inline constexpr int kRegFloats = int(sizeof(FloatReg) / sizeof(float));

// The first two rounds of the transpose of r[0..kRegFloats), the same at both widths: a 4 x 4
// transpose inside every 128-bit lane of each group of four rows. Afterwards u[4i + j],
// 128-bit lane q, holds rows 4i..4i+3 of column 4q + j.
inline void transpose_in_lanes(const FloatReg r[kRegFloats], FloatReg u[kRegFloats]) {
  // rows 2i, 2i+1 interleaved: lane q of t[2i] = (a[4q], b[4q], a[4q+1], b[4q+1])
  FloatReg t[kRegFloats];
  for (int i = 0; i < kRegFloats / 2; ++i) {
    t[2 * i] = FOOS_MM(unpacklo_ps)(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = FOOS_MM(unpackhi_ps)(r[2 * i], r[2 * i + 1]);
  }
  // pairs of those interleaved as doubles: the four rows of a group, column by column
  for (int i = 0; i < kRegFloats / 4; ++i) {
    DoubleReg a = FOOS_MM(castps_pd)(t[4 * i]), b = FOOS_MM(castps_pd)(t[4 * i + 1]);
    DoubleReg c = FOOS_MM(castps_pd)(t[4 * i + 2]), d = FOOS_MM(castps_pd)(t[4 * i + 3]);
    u[4 * i + 0] = FOOS_MM(castpd_ps)(FOOS_MM(unpacklo_pd)(a, c));
    u[4 * i + 1] = FOOS_MM(castpd_ps)(FOOS_MM(unpackhi_pd)(a, c));
    u[4 * i + 2] = FOOS_MM(castpd_ps)(FOOS_MM(unpacklo_pd)(b, d));
    u[4 * i + 3] = FOOS_MM(castpd_ps)(FOOS_MM(unpackhi_pd)(b, d));
  }
}
#endif

#if defined(__AVX512F__)
// In place: r[i] element j becomes r[j] element i.
inline void transpose16x16(__m512 r[16]) {
  __m512 u[16];
  transpose_in_lanes(r, u);
  // column 4q + j = (u[j][q], u[4 + j][q], u[8 + j][q], u[12 + j][q]) by 128-bit lanes
  for (int j = 0; j < 4; ++j) {
    __m512 lo01 = _mm512_shuffle_f32x4(u[j], u[4 + j], _MM_SHUFFLE(1, 0, 1, 0));
    __m512 hi01 = _mm512_shuffle_f32x4(u[8 + j], u[12 + j], _MM_SHUFFLE(1, 0, 1, 0));
    __m512 lo23 = _mm512_shuffle_f32x4(u[j], u[4 + j], _MM_SHUFFLE(3, 2, 3, 2));
    __m512 hi23 = _mm512_shuffle_f32x4(u[8 + j], u[12 + j], _MM_SHUFFLE(3, 2, 3, 2));
    r[0 + j] = _mm512_shuffle_f32x4(lo01, hi01, _MM_SHUFFLE(2, 0, 2, 0));
    r[4 + j] = _mm512_shuffle_f32x4(lo01, hi01, _MM_SHUFFLE(3, 1, 3, 1));
    r[8 + j] = _mm512_shuffle_f32x4(lo23, hi23, _MM_SHUFFLE(2, 0, 2, 0));
    r[12 + j] = _mm512_shuffle_f32x4(lo23, hi23, _MM_SHUFFLE(3, 1, 3, 1));
  }
}
#elif defined(__AVX2__)
// In place: r[i] element j becomes r[j] element i.
inline void transpose8x8(__m256 r[8]) {
  __m256 u[8];
  transpose_in_lanes(r, u);
  // column 4q + j = (u[j] lane q, u[4 + j] lane q)
  for (int j = 0; j < 4; ++j) {
    r[j] = _mm256_permute2f128_ps(u[j], u[4 + j], 0x20);
    r[4 + j] = _mm256_permute2f128_ps(u[j], u[4 + j], 0x31);
  }
}
#endif

#undef FOOS_MM

// dst[l * dim + k] = tile[k * N + l] for l < rows <= N, k < dim.
template <int N>
inline void tile_to_rows(const float* tile, int dim, int rows, float* dst) {
#if defined(__AVX2__) && !defined(__AVX512F__)
  if constexpr (N % 8 != 0) {
    tile_to_rows_reference<N>(tile, dim, rows, dst);
    return;
  }
  if (dim < 8) {
    tile_to_rows_reference<N>(tile, dim, rows, dst);
    return;
  }
  // Blocks of 8 features; the last one ends at dim and overlaps the one before it, which
  // writes the same values again (AVX2's masked store is slow on AMD's cores).
  for (int b = 0; b < dim; b += 8) {
    const int k0 = b + 8 <= dim ? b : dim - 8;
    for (int l0 = 0; l0 < rows; l0 += 8) {
      __m256 r[8];
      for (int k = 0; k < 8; ++k) r[k] = _mm256_loadu_ps(tile + (k0 + k) * N + l0);
      transpose8x8(r);
      const int n = rows - l0 < 8 ? rows - l0 : 8;
      for (int l = 0; l < n; ++l) _mm256_storeu_ps(dst + (l0 + l) * dim + k0, r[l]);
    }
  }
#elif defined(__AVX512F__)
  if constexpr (N % 16 != 0) {
    tile_to_rows_reference<N>(tile, dim, rows, dst);
    return;
  }
  for (int k0 = 0; k0 < dim; k0 += 16) {
    const int width = dim - k0 < 16 ? dim - k0 : 16;
    const __mmask16 mask = __mmask16((1u << width) - 1u);
    for (int l0 = 0; l0 < rows; l0 += 16) {
      __m512 r[16];
      for (int k = 0; k < 16; ++k)
        r[k] = k < width ? _mm512_loadu_ps(tile + (k0 + k) * N + l0) : _mm512_setzero_ps();
      transpose16x16(r);
      const int n = rows - l0 < 16 ? rows - l0 : 16;
      for (int l = 0; l < n; ++l) _mm512_mask_storeu_ps(dst + (l0 + l) * dim + k0, mask, r[l]);
    }
  }
#else
  tile_to_rows_reference<N>(tile, dim, rows, dst);
#endif
}

}  // namespace foos::kernels

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
