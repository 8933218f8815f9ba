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

// --preset NAME and --config FILE, a config file applied over a named preset. `presets`:
// the names --preset takes (empty: any, checked where the preset is read).
inline void add_preset_and_config(CLI::App* c, std::string& preset, const std::string& preset_help,
                                  std::string& config, const std::string& config_help,
                                  const std::vector<std::string>& presets = {}) {
  CLI::Option* p = c->add_option("--preset", preset, preset_help);
  if (!presets.empty()) p->check(CLI::IsMember(presets));
  p->capture_default_str();
  c->add_option("--config", config, config_help);
}

// Exit code for a command that failed with a user-facing error (bad input, missing file).
inline constexpr int kExitUserError = 2;

}  // namespace foos::cli
