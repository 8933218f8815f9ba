// The work split of a distributed command (rl/distributed/mpi_world.h): contiguous blocks that
// cover every item once, rank_block's equal split for equal speeds, and for unequal speeds the
// split that minimises the slowest rank's time (checked against every split by brute force).
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "rl/distributed/mpi_world.h"

namespace foos {
namespace {

double makespan(const std::vector<std::pair<int, int>>& b, const std::vector<double>& speeds) {
  double m = 0;
  for (size_t r = 0; r < b.size(); ++r) m = std::max(m, (b[r].second - b[r].first) / speeds[r]);
  return m;
}

TEST(SpeedBlocks, EqualSpeedsGiveTheEqualSplit) {
  for (int ranks = 1; ranks <= 5; ++ranks)
    for (int count = 0; count <= 13; ++count) {
      const auto b = speed_blocks(count, std::vector<double>(size_t(ranks), 2.5));
      ASSERT_EQ(b.size(), size_t(ranks));
      for (int r = 0; r < ranks; ++r) EXPECT_EQ(b[size_t(r)], rank_block(count, r, ranks));
    }
}

TEST(SpeedBlocks, UnequalSpeedsMinimiseTheSlowestRanksTime) {
  const std::vector<std::vector<double>> cases = {
      {1.0, 0.5}, {3.0, 1.0, 1.0}, {0.2, 1.0}, {1.0, 1.3, 0.7}, {100.0, 1.0}};
  for (const auto& speeds : cases)
    for (int count = 0; count <= 12; ++count) {
      const auto b = speed_blocks(count, speeds);
      // contiguous, in rank order, covering [0, count)
      int next = 0;
      for (const auto& [first, end] : b) {
        EXPECT_EQ(first, next);
        EXPECT_GE(end, first);
        next = end;
      }
      EXPECT_EQ(next, count);
      // no split of the counts is faster (brute force over 2 or 3 ranks)
      double best = 1e300;
      const int K = int(speeds.size());
      for (int c0 = 0; c0 <= count; ++c0)
        for (int c1 = 0; c1 <= count - c0; ++c1) {
          if (K == 2 && c0 + c1 != count) continue;
          const int c2 = K == 3 ? count - c0 - c1 : 0;
          std::vector<std::pair<int, int>> s = {{0, c0}, {c0, c0 + c1}};
          if (K == 3) s.push_back({c0 + c1, c0 + c1 + c2});
          best = std::min(best, makespan(s, speeds));
        }
      EXPECT_DOUBLE_EQ(makespan(b, speeds), best) << "count " << count;
    }
  // a rank 4 times faster takes 4 of every 5 items
  const auto b = speed_blocks(10, {4.0, 1.0});
  EXPECT_EQ(b[0], std::make_pair(0, 8));
  EXPECT_EQ(b[1], std::make_pair(8, 10));
}

}  // namespace
}  // namespace foos
