// foos config: the table description's keys, defaults and meaning; validates a config file.
#include <fmt/core.h>

#include "cli/command.h"
#include "engine/table.h"

namespace foos::cli {
namespace {

Registrar reg("", [](CLI::App& app) {
  auto file = std::make_shared<std::string>();
  auto reference = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand(
      "config",
      "Print the effective table config as JSON (defaults, or FILE validated), or --reference");
  c->add_option("file", *file, "Config JSON to validate and print with defaults filled in");
  c->add_flag("--reference", *reference, "Markdown table of every key (docs/config.md)");
  c->callback([file, reference] {
    if (*reference) {
      fmt::print("{}", config_reference_markdown());
      return;
    }
    EnvConfig cfg = file->empty() ? EnvConfig{} : load_config(*file);
    fmt::print("{}\n", config_to_json(cfg));
  });
});

}  // namespace
}  // namespace foos::cli
