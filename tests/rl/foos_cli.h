// Runs the foos command for the end-to-end tests of tests/rl.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/file_text.h"

namespace foos::test {

// `foos ARGS` with stdout and stderr into a log named after `log_name`; returns the exit
// status and, with `output`, what it printed.
inline int run_foos(const std::string& args, std::string* output = nullptr,
                    const std::string& log_name = "foos_rl_cli") {
  const std::string log = (std::filesystem::temp_directory_path() / (log_name + ".log")).string();
  const int rc = std::system((std::string(FOOS_BIN) + " " + args + " > " + log + " 2>&1").c_str());
  if (output) *output = read_file_text(log);
  return WEXITSTATUS(rc);
}

}  // namespace foos::test
