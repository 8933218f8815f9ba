// Subcommand registry of the foos command. Each cli/cmd_*.cpp registers its subcommands
// with a static Registrar, so adding a command never touches main.cpp:
//
//   static foos::cli::Registrar reg("bench", [](CLI::App& bench) { ... bench.add_subcommand ... });
//
// parent is "" for a top-level subcommand (foos sim) or "bench" for foos bench <name>.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace foos::cli {

struct CommandSetup {
  std::string parent;
  std::function<void(CLI::App&)> setup;
};

std::vector<CommandSetup>& registry();

struct Registrar {
  Registrar(std::string parent, std::function<void(CLI::App&)> setup) {
    registry().push_back({std::move(parent), std::move(setup)});
  }
};

// Exit code for a command that failed with a user-facing error (bad input, missing file).
inline constexpr int kExitUserError = 2;

}  // namespace foos::cli
