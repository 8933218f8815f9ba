// foos calibrate TRACKS.csv [--config FILE] [--params a,b] [--out DIR]: the table's
// parameters fitted to recorded ball tracks; foos tracks OUT.csv --config HIDDEN: tracks of
// a table with known parameters and camera noise, to test the fit (rl/sim2real/calibrate.h,
// docs/sim-to-real.md).
#include <fmt/core.h>

#include <filesystem>
#include <memory>
#include <sstream>

#include "cli/command.h"
#include "rl/files/file_io.h"
#include "rl/sim2real/calibrate.h"

namespace foos::cli {

namespace {

namespace fs = std::filesystem;

std::vector<std::string> comma_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string p; std::getline(ss, p, ',');)
    if (!p.empty()) out.push_back(p);
  return out;
}

EnvConfig table_of(const std::string& path) {
  return path.empty() ? EnvConfig{} : load_config(path);
}

Registrar calibrate_reg("", [](CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  auto tracks = std::make_shared<std::string>();
  auto config = std::make_shared<std::string>();
  auto params = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>("calibration");
  auto quiet = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand(
      "calibrate", "Fit the table's parameters to recorded ball tracks (docs/sim-to-real.md)");
  c->add_option("TRACKS", *tracks, "CSV of ball positions: track,t,x,z (foos tracks writes one)")
      ->required();
  c->add_option("--config", *config,
                "Table config JSON: the table, and the randomize ranges searched (default: "
                "the default ranges)");
  c->add_option("--params", *params, "Comma-separated parameters to fit (default: all 11)");
  c->add_option("--population", o->population, "Candidate parameter sets per iteration")
      ->check(CLI::Range(4, 1 << 16))
      ->capture_default_str();
  c->add_option("--iterations", o->iterations, "Cross-entropy iterations")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  c->add_option("--seed", o->seed, "Seed of the search")->capture_default_str();
  c->add_option("--threads", o->threads, "Threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  c->add_option("--out", *out, "Output folder: calibration.json and table.json")
      ->capture_default_str();
  c->add_flag("--quiet", *quiet, "No progress lines");
  c->callback([o, tracks, config, params, out, quiet] {
    o->params = comma_list(*params);
    const EnvConfig cfg = table_of(*config);
    const std::vector<Track> t = read_tracks_csv(*tracks, cfg.table.control_hz);
    const nlohmann::json fit = calibrate(cfg, t, *o, [&](int it, int n, double rmse) {
      if (!*quiet)
        fmt::print(stderr, "foos calibrate: iteration {}/{}  mean track RMS error {:.2f} mm\n", it,
                   n, 1e3 * rmse);
    });
    fs::create_directories(*out);
    const std::string json_path = (fs::path(*out) / "calibration.json").string();
    const std::string table_path = (fs::path(*out) / "table.json").string();
    write_text_atomic(json_path, fit.dump(2) + "\n");
    write_text_atomic(table_path, fit["table"].dump(2) + "\n");
    fmt::print("{} tracks, {} frames: mean track RMS error {:.2f} mm\n",
               fit["tracks"].get<size_t>(), fit["frames"].get<size_t>(),
               1e3 * fit["mean_track_rmse_m"].get<double>());
    fmt::print("  {:<22} {:>10} {:>22}  {:>8}  identified\n", "parameter", "fit", "range", "rise");
    for (const auto& p : fit["params"])
      fmt::print("  {:<22} {:>10.4g} {:>10.4g} .. {:<9.4g}  {:>7.1f} %  {}\n",
                 p["param"].get<std::string>(), p["value"].get<double>(),
                 p["range"][0].get<double>(), p["range"][1].get<double>(),
                 100 * p["rise"].get<double>(),
                 p["identified"].get<bool>() ? "yes" : "no: the tracks cannot tell it apart");
    fmt::print("  wrote {} and {} (the identified values as table keys)\n", json_path, table_path);
  });
});

Registrar tracks_reg("", [](CLI::App& app) {
  auto o = std::make_shared<TrackOptions>();
  auto out = std::make_shared<std::string>();
  auto config = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand(
      "tracks", "Write ball tracks of a table with known parameters, for foos calibrate");
  c->add_option("OUT", *out, "CSV file to write (track,t,x,z)")->required();
  c->add_option("--config", *config, "Table config JSON with the hidden parameters");
  c->add_option("--tracks", o->tracks, "Tracks")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  c->add_option("--seconds", o->seconds, "Length of each track")
      ->check(CLI::Range(0.05, 60.0))
      ->capture_default_str();
  c->add_option("--position-noise", o->position_noise,
                "Standard deviation of the camera's noise on x and z (m)")
      ->check(CLI::Range(0.0, 0.1))
      ->capture_default_str();
  c->add_option("--seed", o->seed, "Seed")->capture_default_str();
  c->callback([o, out, config] {
    const EnvConfig cfg = table_of(*config);
    const std::vector<Track> t = make_tracks(cfg, *o);
    write_tracks_csv(*out, t, cfg.table.control_hz);
    size_t frames = 0;
    for (const Track& k : t) frames += k.x.size();
    fmt::print("wrote {} tracks, {} frames, to {}\n", t.size(), frames, *out);
  });
});

}  // namespace

}  // namespace foos::cli
