// Runs the foos command for the end-to-end tests of tests/rl.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/file_text.h"

namespace foos::test {

// `foos ARGS` with stdout and stderr into a log named after `log_name` and this process, so
// tests that ctest runs side by side never share one; returns the exit status and, with
// `output`, what it printed.
inline int run_foos(const std::string& args, std::string* output = nullptr,
                    const std::string& log_name = "foos_rl_cli") {
  const std::filesystem::path log = std::filesystem::temp_directory_path() /
                                    (log_name + "." + std::to_string(::getpid()) + ".log");
  const int rc =
      std::system((std::string(FOOS_BIN) + " " + args + " > " + log.string() + " 2>&1").c_str());
  if (output) *output = read_file_text(log);
  std::error_code ignored;
  std::filesystem::remove(log, ignored);
  return WEXITSTATUS(rc);
}

// `ENV foos ARGS` (ENV: variable assignments, e.g. a fault point) into the log `log`: its
// exit status, whether it was killed (SIGKILL, as the fault points do) and what it printed.
struct FoosRun {
  int rc = 0;
  bool killed = false;
  std::string out;
};
inline FoosRun run_foos_killable(const std::string& args, const std::string& env,
                                 const std::string& log) {
  const int rc =
      std::system((env + " " + std::string(FOOS_BIN) + " " + args + " > " + log + " 2>&1").c_str());
  FoosRun c;
  c.killed = WIFSIGNALED(rc) || (WIFEXITED(rc) && WEXITSTATUS(rc) == 128 + 9);
  c.rc = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  c.out = read_file_text(log);
  return c;
}

}  // namespace foos::test
