// Small parsers of command-line values shared by the subcommands.
#pragma once

#include <fmt/format.h>

#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace foos::cli {

// "a,b,c" as exactly n floats; throws std::invalid_argument naming `option`.
inline std::vector<float> parse_floats(const std::string& text, size_t n, const std::string& option) {
  std::vector<float> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stof(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw std::invalid_argument(fmt::format("{}: '{}' is not a number", option, item));
    }
  }
  if (v.size() != n)
    throw std::invalid_argument(
        fmt::format("{}: expected {} comma-separated numbers, got {}", option, n, v.size()));
  return v;
}

}  // namespace foos::cli
