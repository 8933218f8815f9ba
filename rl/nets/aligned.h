// Vectors whose storage starts on Eigen's maximum alignment (64 bytes with AVX-512).
//
// Why: Eigen's vectorised reductions peel leading elements until the data is aligned, so
// the summation order of a sum over a Map depends on the address's alignment. With every
// numeric buffer aligned (and every parameter tensor padded to a multiple of 16 floats),
// the same seed gives bit-identical numbers in every process, including a resumed one.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace foos {

template <class T>
using AlignedVector = std::vector<T, Eigen::aligned_allocator<T>>;

// Offsets into flat parameter arrays are rounded up to this many elements.
inline constexpr std::ptrdiff_t kParamAlign = 16;
inline std::ptrdiff_t align_up(std::ptrdiff_t n) {
  return (n + kParamAlign - 1) / kParamAlign * kParamAlign;
}

}  // namespace foos
