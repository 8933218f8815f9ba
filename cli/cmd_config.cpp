// foos config: the table description's keys, defaults and meaning; validates a config file.
// --reference prints the key table of the table, training or league config, each from its
// schema (engine/config_schema.h); docs/ holds them verbatim.
#include <fmt/core.h>

#include "cli/command.h"
#include "engine/table.h"
#include "rl/config/league_config.h"
#include "rl/config/train_config.h"

namespace foos::cli {
namespace {

Registrar reg("", [](CLI::App& app) {
  auto file = std::make_shared<std::string>();
  auto reference = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand(
      "config",
      "Print the effective table config as JSON (defaults, or FILE validated), or --reference");
  c->add_option("file", *file, "Config JSON to validate and print with defaults filled in");
  c->add_option("--reference", *reference,
                "Markdown table of every key of the table (the default; docs/config.md), train "
                "(docs/training.md) or league (docs/league.md) config")
      ->expected(0, 1)
      ->check(CLI::IsMember({"table", "train", "league"}));
  c->callback([c, file, reference] {
    if (c->count("--reference") > 0) {
      const std::string which = reference->empty() ? "table" : *reference;
      fmt::print("{}", which == "train"    ? train_config_reference_markdown()
                       : which == "league" ? league_config_reference_markdown()
                                           : config_reference_markdown());
      return;
    }
    EnvConfig cfg = file->empty() ? EnvConfig{} : load_config(*file);
    fmt::print("{}\n", config_to_json(cfg));
  });
});

}  // namespace
}  // namespace foos::cli
