// The test harness itself (tests/test_main.cpp): a suite whose shared set-up fails is
// reported as failed, never as skipped. The failure is real, not simulated: TrainPlay's
// set-up (foos train --record-every 1) is run with an Embree kernel set that does not exist,
// so its recording fails, exactly as it did on AVX2 machines when the renderer aborted.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace foos {
namespace {

TEST(TestHarness, AFailedSuiteSetUpFailsTheProcessAndEachOfItsTests) {
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string cmd =
      "FOOS_EMBREE_ISA=avx9 " + self + " --gtest_filter='TrainPlay.*' --gtest_brief=1 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), int(buf.size()), p)) out += buf.data();
  const int status = pclose(p);
  ASSERT_TRUE(WIFEXITED(status)) << out;
  EXPECT_EQ(WEXITSTATUS(status), 1) << out;  // 77 would be "skipped" to ctest
  EXPECT_NE(out.find("foos-tests: FAILED"), std::string::npos) << out;
  EXPECT_EQ(out.find("foos-tests: SKIPPED"), std::string::npos) << out;
  EXPECT_NE(out.find("Embree kernel set 'avx9'"), std::string::npos) << out;  // why it failed
}

}  // namespace
}  // namespace foos
