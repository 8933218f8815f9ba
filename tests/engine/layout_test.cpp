// The floors of the source tree run one way: cli, view, rl, engine, kernels, each using only
// the floors below it, and the rooms of rl/ one way too, in the order of rl/CMakeLists.txt.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// A folder's rank: a file may include only files of a lower or its own rank.
int rank_of(const std::string& rel) {
  static const std::vector<std::string> rl_rooms = {
      "nets",   "files", "distributed", "config",      "agents",
      "search", "train", "league",      "experiments", "sim2real"};
  if (rel.rfind("kernels/", 0) == 0) return 0;
  if (rel.rfind("engine/", 0) == 0) return 1;
  if (rel.rfind("schemas/", 0) == 0) return 1;
  if (rel.rfind("rl/", 0) == 0) {
    const std::string room = rel.substr(3, rel.find('/', 3) - 3);
    const auto it = std::find(rl_rooms.begin(), rl_rooms.end(), room);
    return it == rl_rooms.end() ? -1 : 10 + int(it - rl_rooms.begin());
  }
  if (rel.rfind("view/", 0) == 0) return 30;
  if (rel.rfind("bench/", 0) == 0) return 30;
  if (rel.rfind("cli/", 0) == 0) return 40;
  return -1;
}

TEST(Layout, IncludesRunOneWay) {
  const fs::path root(FOOS_SOURCE_DIR);
  const std::regex include("#include \"([a-z_]+/[a-z_/]+\\.(h|inc))\"");
  int files = 0;
  for (const char* top : {"kernels", "engine", "rl", "view", "bench", "cli"}) {
    for (const auto& e : fs::recursive_directory_iterator(root / top)) {
      const std::string ext = e.path().extension().string();
      if (ext != ".h" && ext != ".cpp") continue;
      const std::string rel = fs::relative(e.path(), root).string();
      const int mine = rank_of(rel);
      ASSERT_GE(mine, 0) << rel << " is in no floor or room this test knows";
      ++files;
      std::ifstream in(e.path());
      std::string line;
      while (std::getline(in, line)) {
        std::smatch m;
        if (!std::regex_search(line, m, include)) continue;
        const std::string dep = m[1];
        if (dep.rfind("schemas/", 0) == 0 && dep.find("_generated") != std::string::npos) continue;
        const int theirs = rank_of(dep);
        if (theirs < 0) continue;  // generated or third-party
        EXPECT_LE(theirs, mine) << rel << " includes " << dep << ", a floor or room above it";
      }
    }
  }
  EXPECT_GT(files, 100);
}

}  // namespace
