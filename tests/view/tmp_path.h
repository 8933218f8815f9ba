// A per-process temporary file path for the view tests (ctest runs them in parallel).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace foos::test {

inline std::string tmp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("foos_view_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

}  // namespace foos::test
