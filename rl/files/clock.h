// The wall clock every timing of the project reads (progress lines, time splits, benchmarks).
#pragma once

#include <chrono>

namespace foos {

using Clock = std::chrono::steady_clock;

inline double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

inline double seconds_since(Clock::time_point t) {
  return seconds_between(t, Clock::now());
}

}  // namespace foos
