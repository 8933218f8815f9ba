// Pieces of the live progress lines of long commands (foos train, foos league).
#pragma once

#include <fmt/core.h>

#include <cmath>
#include <string>

namespace foos::cli {

// A duration as m:ss or h:mm:ss; "?" when unknown.
inline std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = long(s + 0.5);
  return t >= 3600 ? fmt::format("{}:{:02}:{:02}", t / 3600, t / 60 % 60, t % 60)
                   : fmt::format("{}:{:02}", t / 60, t % 60);
}

}  // namespace foos::cli
