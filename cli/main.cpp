// foos: batched foosball simulation, PPO training and the league.
#include <fmt/core.h>
#include <fmt/ranges.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <exception>

#include "cli/command.h"
#ifdef FOOS_HAVE_VIEW
#include "view/embree_device.h"
#endif

namespace foos::cli {
std::vector<CommandSetup>& registry() {
  static std::vector<CommandSetup> r;
  return r;
}

namespace {

// CLI11 answers an unknown word in a command's place with "A subcommand is required" (and
// `foos nosuch --help` with the main help and status 0): name the word and the commands.
void check_command_names(const CLI::App& app, int argc, char** argv) {
  const CLI::App* at = &app;
  std::string path = "foos";
  for (int i = 1; at->get_require_subcommand_min() > 0; ++i) {
    std::vector<std::string> names;
    for (const CLI::App* c : at->get_subcommands([](const CLI::App*) { return true; }))
      names.push_back(c->get_name());
    std::sort(names.begin(), names.end());
    const std::string list = fmt::format("the commands are: {} ({} --help describes them)",
                                         fmt::join(names, ", "), path);
    if (i >= argc) throw std::invalid_argument(fmt::format("{} needs a command; {}", path, list));
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') return;  // an option (--help): CLI11's own checks apply
    const CLI::App* next = nullptr;
    for (const CLI::App* c : at->get_subcommands([](const CLI::App*) { return true; }))
      if (c->get_name() == word) next = c;
    if (!next)
      throw std::invalid_argument(fmt::format("'{}' is not a {} command; {}", word, path, list));
    at = next;
    path += " " + word;
  }
}

}  // namespace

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
    foos::cli::check_command_names(app, argc, argv);
#ifdef FOOS_HAVE_VIEW
    // A bad FOOS_EMBREE_ISA fails every command at once, not a long run at its report.
    foos::resolved_embree_isa("");
#endif
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    fmt::print(stderr, "foos: error: {}\n", e.what());
    return foos::cli::kExitUserError;
  }
  return 0;
}
