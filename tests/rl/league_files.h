// Comparing the files of two league folders (tests of resume and of the distributed league).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/file_text.h"

namespace foos::test {

// progress.csv without its timing columns (wall_s, time/fps, sim_s, inference_s, update_s)
inline std::string without_timings(const std::string& csv) {
  std::stringstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string cell;
    int col = 0;
    while (std::getline(ls, cell, ',')) {
      if (col != 1 && col < 22) out += cell + ",";
      ++col;
    }
    out += "\n";
  }
  return out;
}

// Every file a league writes that must not depend on interruptions or on the number of
// ranks (report, GIFs and the warm start's report with its timings aside).
inline std::vector<std::string> league_files(const std::filesystem::path& dir) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) {
      const std::string ext = e.path().extension().string();
      const std::string rel = std::filesystem::relative(e.path(), dir).string();
      if (rel == "warm-start/report.json") continue;
      if (ext == ".ckpt" || ext == ".json" || ext == ".csv" || ext == ".league" || ext == ".demos")
        files.push_back(rel);
    }
  std::sort(files.begin(), files.end());
  return files;
}

// Every file byte for byte (progress.csv without its timings): matrices, opponents.json,
// every agent checkpoint (weights, Adam moments, normaliser, random state), league.league.
inline void expect_same_league(const std::filesystem::path& a, const std::filesystem::path& b) {
  const auto fa = league_files(a), fb = league_files(b);
  EXPECT_EQ(fa, fb);
  for (const std::string& f : fa) {
    if (f.find("progress/") != std::string::npos)
      EXPECT_EQ(without_timings(read_file_text(a / f)), without_timings(read_file_text(b / f)))
          << f;
    else
      EXPECT_TRUE(read_file_text(a / f) == read_file_text(b / f)) << f << " differs";
  }
}

}  // namespace foos::test
