// The main of every GoogleTest executable of tests/ (instead of gtest_main): it makes the
// process's exit status say what ctest must report.
//
// GoogleTest skips the tests of a suite whose SetUpTestSuite failed, and prints
// "[  SKIPPED ]" for each. gtest_discover_tests marks a test skipped whenever its output
// matches that line, whatever the exit status, so a broken set-up was counted as skipped
// (tests/CMakeLists.txt now drops that rule). Here:
//   1  a test failed, or a failure was recorded outside a test (a suite's or the
//      environment's set-up or tear-down): ctest reports it failed;
//   77 nothing failed and a test skipped itself on purpose (GTEST_SKIP, with its reason):
//      ctest reports it skipped (SKIP_RETURN_CODE);
//   0  everything ran and passed.
#include <gtest/gtest.h>

#include <cstdio>

namespace {

// Failures recorded outside any test: the whole program's and each suite's.
int failures_outside_tests(const testing::UnitTest& u) {
  int n = u.ad_hoc_test_result().Failed() ? 1 : 0;
  for (int i = 0; i < u.total_test_suite_count(); ++i)
    n += u.GetTestSuite(i)->ad_hoc_test_result().Failed() ? 1 : 0;
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  const testing::UnitTest& u = *testing::UnitTest::GetInstance();
  const int outside = failures_outside_tests(u);
  if (rc != 0 || u.failed_test_count() > 0 || outside > 0) {
    std::printf(
        "foos-tests: FAILED (%d failed tests, %d failures outside a test, e.g. in a "
        "suite's set-up)\n",
        u.failed_test_count(), outside);
    return 1;
  }
  if (u.skipped_test_count() > 0) {
    std::printf("foos-tests: SKIPPED %d tests on purpose (see their reasons above)\n",
                u.skipped_test_count());
    return 77;
  }
  return 0;
}
