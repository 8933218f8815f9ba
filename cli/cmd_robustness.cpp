// foos robustness AGENT --opponent SPEC [--config FILE] [--episodes N] [--out DIR]: the
// agent's rate over and beyond the randomised ranges, one parameter at a time and in pairs
// (rl/sim2real/robustness.h), as robustness.json and report.html (docs/sim-to-real.md).
#include <fmt/core.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <sstream>

#include "cli/command.h"
#include "cli/progress.h"
#include "rl/files/file_io.h"
#include "rl/sim2real/robustness.h"
#include "view/robustness_report.h"

namespace foos::cli {

namespace {

namespace fs = std::filesystem;

Registrar reg("", [](CLI::App& app) {
  auto o = std::make_shared<RobustnessOptions>();
  auto out = std::make_shared<std::string>("robustness");
  auto params = std::make_shared<std::string>();
  auto json_out = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand(
      "robustness",
      "Map an agent's goal or conceded rate over the table's parameters and the sensors "
      "(docs/sim-to-real.md)");
  c->add_option("AGENT", o->agent,
                "The agent's checkpoint (foos train's agent.ckpt), or a scripted policy "
                "(tracker, idle, random, a mixture) with --role: what the physics alone does")
      ->required();
  c->add_option("--role", o->role, "The rod a scripted AGENT plays (a checkpoint knows its own)")
      ->check(CLI::IsMember({"striker", "goalkeeper"}));
  c->add_option("--opponent", o->opponent,
                "The other rod: idle, random, tracker, a mixture or a checkpoint")
      ->capture_default_str();
  c->add_option("--config", o->config,
                "Table config JSON whose randomize and sensors ranges the map spans; default: "
                "the agent's stored table (parameters it does not randomise get their default "
                "ranges)");
  c->add_option("--episodes", o->episodes, "Episodes per setting (one per environment)")
      ->check(CLI::Range(1L, 1L << 22))
      ->capture_default_str();
  c->add_option("--points", o->points, "Values per parameter, one at a time")
      ->check(CLI::Range(2, 101))
      ->capture_default_str();
  c->add_option("--grid", o->grid, "Values per axis of a pair")
      ->check(CLI::Range(2, 21))
      ->capture_default_str();
  c->add_option("--pairs", o->pairs,
                "auto (the 4 parameters that move the rate most, 6 pairs), all, none, or "
                "NAME:NAME,...")
      ->capture_default_str();
  c->add_option("--params", *params,
                "Comma-separated parameters to sweep (default: the 11 table parameters and "
                "the sensors' observation_latency, action_latency, position_noise, frame_drop)");
  c->add_option("--target", o->target,
                "Share of the nominal rate each setting inside the ranges should keep; each is "
                "judged on its paired 95 % interval (meets, misses or undecided)")
      ->capture_default_str();
  c->add_option("--seed", o->seed, "Seed (environments and policies)")->capture_default_str();
  c->add_option("--threads", o->threads, "Threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  c->add_option("--out", *out, "Output folder: robustness.json and report.html")
      ->capture_default_str();
  c->add_flag("--json", *json_out, "Print the map's JSON instead of the summary");
  c->add_flag("--quiet", *quiet, "No progress line");
  c->callback([o, out, params, json_out, quiet] {
    o->params.clear();
    std::stringstream ss(*params);
    for (std::string p; std::getline(ss, p, ',');)
      if (!p.empty()) o->params.push_back(p);
    const bool tty = isatty(fileno(stderr));
    auto last = std::chrono::steady_clock::now();
    const auto t0 = last;
    const nlohmann::json m = run_robustness(*o, [&](long done, long total) {
      const auto now = std::chrono::steady_clock::now();
      if (*quiet || (!tty && done < total && now - last < std::chrono::seconds(5))) return;
      last = now;
      const double el = std::chrono::duration<double>(now - t0).count();
      fmt::print(stderr, "{}foos robustness: setting {}/{}  {}  ETA {}{}", tty ? "\r" : "", done,
                 total, hms(el), hms(el / done * double(total - done)),
                 tty && done < total ? "" : "\n");
      std::fflush(stderr);
    });
    if (tty && !*quiet) fmt::print(stderr, "\n");
    fs::create_directories(*out);
    const std::string json_path = (fs::path(*out) / "robustness.json").string();
    const std::string html_path = (fs::path(*out) / "report.html").string();
    write_text_atomic(json_path, m.dump(2) + "\n");
    write_text_atomic(html_path, robustness_report_html(m));
    if (*json_out) {
      fmt::print("{}\n", m.dump());
      return;
    }
    const char* metric = m["metric"] == "goal_rate" ? "goal rate" : "conceded rate";
    fmt::print("{} ({}) against {}: nominal {} {:.3f} [{:.3f}, {:.3f}], {} episodes per setting\n",
               o->agent, m["role"].get<std::string>(), o->opponent, metric,
               m["nominal"]["rate"].get<double>(), m["nominal"]["ci95"][0].get<double>(),
               m["nominal"]["ci95"][1].get<double>(), o->episodes);
    fmt::print("  {:<22} {:>12} {:>22}   {} inside the range (lowest .. highest)\n", "parameter",
               "nominal", "range", metric);
    for (const auto& s : m["singles"]) {
      double lo = 1, hi = 0;
      for (const auto& p : s["points"])
        if (p["inside_range"].get<bool>())
          lo = std::min(lo, p["rate"].get<double>()), hi = std::max(hi, p["rate"].get<double>());
      fmt::print("  {:<22} {:>12.4g} {:>10.4g} .. {:<9.4g}   {:.3f} .. {:.3f}\n",
                 s["param"].get<std::string>(), s["nominal"].get<double>(),
                 s["range"][0].get<double>(), s["range"][1].get<double>(), lo, hi);
    }
    if (!m["worst_inside_ranges"].is_null())
      fmt::print("  worst inside the ranges: {} = {:.4g}, {} {:.3f} ({:.0f} % of nominal)\n",
                 m["worst_inside_ranges"]["param"].get<std::string>(),
                 m["worst_inside_ranges"]["value"].get<double>(), metric,
                 m["worst_inside_ranges"]["rate"].get<double>(),
                 100 * m["worst_inside_ranges"]["ratio"].get<double>());
    // every setting inside the ranges against the target, on its paired interval
    const nlohmann::json& t = m["against_target"];
    auto listed = [&](const nlohmann::json& names) {
      std::string out;
      for (const auto& n : names) out += (out.empty() ? "" : ", ") + n.get<std::string>();
      return out.empty() ? std::string() : " (" + out + ")";
    };
    fmt::print(
        "  against the target {:.2f} of nominal, {} settings inside the ranges: {} meet it "
        "beyond the noise, {} miss it beyond the noise{}, {} undecided{}\n",
        m["target"].get<double>(), t["meets"].size() + t["misses"].size() + t["undecided"].size(),
        t["meets"].size(), t["misses"].size(), listed(t["misses"]), t["undecided"].size(),
        t["undecided"].empty() ? "" : " (more episodes decide)");
    fmt::print("  {} pairs; wrote {} and {}\n", m["pairs"].size(), json_path, html_path);
  });
});

}  // namespace

}  // namespace foos::cli
