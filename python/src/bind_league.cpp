// _league (foos.league): a league run into a folder in this process, with foos league's
// progress line on stderr and its Ctrl-C: the first SIGINT stops after the current phase
// (the last completed phase is saved; resume=True continues), a second ends the process.
#include <fmt/core.h>
#include <pybind11/stl.h>

#include <optional>

#include "cli/interrupt.h"
#include "cli/progress.h"
#include "python/src/bindings.h"
#include "rl/config/league_config.h"
#include "rl/league/league.h"
#ifdef FOOS_HAVE_VIEW
#include "view/league_report.h"
#endif

namespace foos::py {

void bind_league(pyb::module_& m) {
  m.def(
      "_league",
      [](const std::string& dir, bool resume, const std::string& preset,
         const std::string& config_json, const std::string& config_source,
         std::optional<uint64_t> seed, std::optional<int> threads, bool quiet, bool report) {
        if (resume && (!preset.empty() || !config_json.empty() || seed))
          throw std::invalid_argument(fmt::format(
              "resume {}: the league keeps its config.json; preset, config and seed cannot change",
              dir));
        LeagueConfig cfg = league_preset(preset.empty() ? "quick" : preset);
        if (!config_json.empty()) {
          const std::string table = cfg.train.table;
          cfg = parse_league_config(config_json, config_source, cfg);
          // a file's relative train.table is the one beside it (load_league_config's rule)
          if (cfg.train.table != table)
            cfg.train.table = table_beside_config(cfg.train.table, config_source);
        }
        if (seed) cfg.seed = *seed;
        if (threads) cfg.threads = *threads;
        validate(cfg, "foos.league");
        LeagueTiming t;
        bool stopped = false;
        std::string report_path, report_error;
        {
          pyb::gil_scoped_release unlocked;
          cli::LeagueProgressLine progress(quiet);
          {
            cli::SigintStop sigint;
            t = run_league(cfg, dir, resume, progress.callback(), sigint.stop_flag());
            stopped = sigint.stopped();
          }
          progress.finish();
#ifdef FOOS_HAVE_VIEW
          if (report && !stopped) {
            try {
              report_path = write_league_report(dir);
            } catch (const std::exception& e) {
              report_error = e.what();
            }
          }
#endif
        }
        pyb::dict out;
        out["stopped"] = stopped;
        out["total_s"] = t.total_s;
        out["sweep_s"] = t.sweep_s;
        out["sim_s"] = t.sim_s;
        out["inference_s"] = t.inference_s;
        out["update_s"] = t.update_s;
        out["samples"] = t.samples;
        out["report"] = report_path.empty() ? pyb::object(pyb::none()) : pyb::str(report_path);
        out["report_error"] = report_error;
        return out;
      },
      pyb::arg("dir"), pyb::arg("resume"), pyb::arg("preset"), pyb::arg("config_json"),
      pyb::arg("config_source"), pyb::arg("seed"), pyb::arg("threads"), pyb::arg("quiet"),
      pyb::arg("report"));
}

}  // namespace foos::py
