// foos: batched foosball simulation, PPO training and the league.
#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <exception>

#include "cli/command.h"

namespace foos::cli {
std::vector<CommandSetup>& registry() {
  static std::vector<CommandSetup> r;
  return r;
}
}  // namespace foos::cli

int main(int argc, char** argv) {
  CLI::App app{"foos: train foosball agents (striker and goalkeeper) by multi-agent competition"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "foos 0.1.0");
  CLI::App* bench = app.add_subcommand("bench", "Measure throughput (simulation, PPO, training)");
  bench->require_subcommand(1);
  // Registration order is link order; sort by name so --help is stable.
  auto& reg = foos::cli::registry();
  std::stable_sort(reg.begin(), reg.end(),
                   [](const auto& a, const auto& b) { return a.parent < b.parent; });
  for (auto& c : reg) c.setup(c.parent == "bench" ? *bench : app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    fmt::print(stderr, "foos: error: {}\n", e.what());
    return foos::cli::kExitUserError;
  }
  return 0;
}
