// Running foos as a plain process or under mpirun from a test (the distributed league and
// experiment tests): the output goes to <the test's folder>/last.log and is returned.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/rl/league_files.h"

namespace foos::test {

struct Cmd {
  int rc = 0;
  std::string out;
  double seconds = 0;
};

// The folder of the running test: <tmp>/foos_mpi_<test name>.
inline std::filesystem::path test_dir() {
  const auto* t = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::filesystem::temp_directory_path() / (std::string("foos_mpi_") + t->name());
}

// Empty when this build can run the mpirun tests, else the reason why not: a build
// without MPI (FOOS_MPI off, or no MPI found) skips them.
inline std::string mpi_not_built() {
#ifndef FOOS_HAVE_MPI
  return "foos was built without MPI (find_package(MPI) failed): install libopenmpi-dev and "
         "reconfigure";
#else
  return "";
#endif
}

// `ranks` 0: the plain process; else mpirun -np ranks, with the env vars passed by -x.
inline Cmd run(int ranks, const std::string& args, const std::vector<std::string>& env = {}) {
  std::string cmd;
  if (ranks > 0) {
    // Under the sanitizers, leak detection is off for the ranks: Open MPI's components are
    // dlclose'd at MPI_Finalize, leaving allocations that LeakSanitizer can neither attribute
    // nor suppress by library. AddressSanitizer's checks of memory errors stay on.
    cmd =
        "ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -x "
        "ASAN_OPTIONS -np " +
        std::to_string(ranks);
    for (const auto& e : env) cmd += " -x " + e;
  } else {
    for (const auto& e : env) cmd += e + " ";
  }
  const std::filesystem::path log = test_dir() / "last.log";
  cmd += std::string(" ") + FOOS_BIN + " " + args + " > " + log.string() + " 2>&1";
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(cmd.c_str());
  Cmd c;
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  c.rc = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  c.out = read_file_text(log);
  return c;
}

// A test that drives foos under mpirun in its own empty folder dir_; skipped where foos was
// built without MPI. A build with MPI and no mpirun is a broken set-up: the test fails.
class MpirunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::string why = mpi_not_built(); !why.empty()) GTEST_SKIP() << why;
    ASSERT_EQ(std::system("command -v mpirun > /dev/null 2>&1"), 0)
        << "foos was built with MPI but mpirun is not on PATH (apt-get install openmpi-bin)";
    dir_ = test_dir();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  std::filesystem::path dir_;
};

}  // namespace foos::test
