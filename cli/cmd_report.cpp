// foos report RUN_DIR: writes RUN_DIR/report.html (docs/viewing.md).
#include <fmt/core.h>

#include <memory>

#include <filesystem>
#include "cli/command.h"

#include "view/league_report.h"
#include "view/report.h"

namespace foos::cli {

namespace {

Registrar reg("", [](CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto opt = std::make_shared<ReportOptions>();
  auto no_render = std::make_shared<bool>(false);
  CLI::App* c =
      app.add_subcommand("report", "Write a self-contained report.html for a training run folder");
  c->add_option("run_dir", *dir,
                "Run folder (foos train --out), a folder of such runs (one per seed), or a "
                "league folder (foos league --out)")
      ->required();
  c->add_flag("--no-render", *no_render, "Do not render replays that have no GIF yet");
  c->callback([dir, opt, no_render] {
    opt->render_replays = !*no_render;
    if (std::filesystem::exists(std::filesystem::path(*dir) / "league.league")) {
      LeagueReportOptions lo;
      if (*no_render) lo.gif_matches = 0;
      fmt::print("{}\n", write_league_report(*dir, lo));
      return;
    }
    fmt::print("{}\n", write_run_report(*dir, *opt));
  });
});

}  // namespace

}  // namespace foos::cli
