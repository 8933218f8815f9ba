// A whole file as a string, for the tests that read what foos wrote or what docs/ holds.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace foos::test {

// The bytes of `p`; empty when it cannot be opened.
inline std::string read_file_text(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace foos::test
