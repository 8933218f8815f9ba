// The run report (build_run_report): the sections of a training run folder's report.html,
// built from its progress.csv files, pretrain.json and GIFs with view/report.h's charts.
#include "view/report.h"

#include <fmt/core.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "rl/files/file_io.h"
#include "view/replay.h"
#include "view/video.h"

namespace foos {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Run {
  std::string name;
  CsvTable csv;
  fs::path dir;
};

Series series_of(const Run& r, const std::string& ycol) {
  Series s;
  s.label = r.name;
  s.x = r.csv.values("samples");
  s.y = r.csv.values(ycol);
  if (s.x.empty()) {
    for (size_t i = 0; i < s.y.size(); ++i) s.x.push_back(double(i + 1));
  }
  return s;
}

// The run folder's sub-folders, sorted.
std::vector<fs::path> sorted_subdirs(const std::string& run_dir) {
  std::vector<fs::path> subdirs;
  for (const auto& e : fs::directory_iterator(run_dir))
    if (e.is_directory()) subdirs.push_back(e.path());
  std::sort(subdirs.begin(), subdirs.end());
  return subdirs;
}

// Adds the run in `dir` when it has a progress.csv.
void add_run(std::vector<Run>& runs, const fs::path& dir, const std::string& name) {
  const fs::path p = dir / "progress.csv";
  if (fs::is_regular_file(p)) runs.push_back({name, read_csv(p.string()), dir});
}

std::string runs_table(const std::vector<Run>& runs) {
  std::ostringstream s;
  s << "<table><tr><th>run</th><th>rollouts</th><th>samples</th><th>wall s</th><th>samples/s</th>"
       "<th>final mean return</th><th>final goal rate</th></tr>";
  for (const auto& r : runs) {
    const auto samples = r.csv.values("samples"), wall = r.csv.values("wall_s"),
               ret = r.csv.values("mean_return"), goal = r.csv.values("goal_rate");
    auto last = [](const std::vector<double>& v) { return v.empty() ? kNaN : v.back(); };
    s << fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{:.0f}</td><td>{:.1f}</td><td>{:.0f}</td><td>{:.4f}</"
        "td><td>{:.3f}</td></tr>",
        html_escape(r.name), r.csv.rows.size(), last(samples), last(wall),
        last(samples) / last(wall), last(ret), last(goal));
  }
  s << "</table>";
  return s.str();
}

// foos train --pretrain: what the behaviour cloning did (pretrain.json); "" when no run
// has one.
std::string pretrain_table(const std::vector<Run>& runs) {
  std::ostringstream s;
  int any = 0;
  for (const auto& r : runs) {
    const fs::path p = r.dir / "pretrain.json";
    if (!fs::is_regular_file(p)) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(std::ifstream(p));
    } catch (const std::exception& e) {
      throw std::runtime_error(fmt::format("{}: not valid JSON: {}", p.string(), e.what()));
    }
    if (!any++)
      s << "<table><tr><th>run</th><th>demonstrations</th><th>episodes</th><th>steps</th>"
           "<th>epochs</th><th>NLL before</th><th>NLL after</th><th>mode reproduces</th>"
           "<th>wall s</th></tr>";
    s << fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3f}</td><td>{:.3f}"
        "</td><td>{:.1f} %</td><td>{:.1f}</td></tr>",
        html_escape(r.name), html_escape(j.value("file", "")), j.value("episodes", 0),
        j.value("steps", int64_t(0)), j.value("epochs", 0), j.value("first_nll", kNaN),
        j.value("final_nll", kNaN), 100 * j.value("accuracy", kNaN), j.value("wall_s", kNaN));
  }
  if (!any) return std::string();
  s << "</table><p>Behaviour cloning on <code>foos plan</code> demonstrations before PPO "
       "(docs/training.md, \"Imitation warm start\"); demonstrated steps are not counted "
       "in the samples.</p>";
  return s.str();
}

// One column of progress.csv against the samples for every run that has it; for several
// runs, their mean with its band over the runs drawn faintly. "" when no run has it.
std::string curves(const std::vector<Run>& runs, const std::string& col, const std::string& title,
                   const std::string& ylabel) {
  ChartSpec c{.title = title, .x_label = "samples", .y_label = ylabel};
  std::vector<Series> all;
  for (const auto& r : runs) {
    if (r.csv.column(col) < 0) continue;
    all.push_back(series_of(r, col));
  }
  if (all.empty()) return std::string();
  if (all.size() > 1) {
    c.bands.push_back(bootstrap_band(all));
    for (auto& s : all) s.color = "#bbbbbb", s.label.clear();  // the runs, faintly
  }
  c.lines = all;
  return svg_line_chart(c);
}

std::string learning_curves(const std::vector<Run>& runs) {
  std::string body = "<div class=\"charts\">";
  body += curves(runs, "mean_return", "Average cumulative reward per rollout", "mean return");
  body += curves(runs, "goal_rate", "Goal rate", "goals per episode");
  body += curves(runs, "behind_striker_rate", "Ball behind the striker", "rate per episode");
  body += curves(runs, "mean_episode_steps", "Episode length", "steps (1/60 s)");
  body += "</div>";
  if (runs.size() > 1)
    body += fmt::format(
        "<p>Band: 95% percentile bootstrap of the mean over the {} runs (1000 resamples).</p>",
        runs.size());
  return body;
}

// The train/ columns of the first run's progress.csv.
std::string ppo_metrics(const std::vector<Run>& runs) {
  std::string body = "<div class=\"charts\">";
  for (const auto& col : runs[0].csv.columns)
    if (col.rfind("train/", 0) == 0) body += curves(runs, col, col, col.substr(6));
  body += "</div>";
  return body;
}

// Samples per second of wall time between consecutive rows.
std::string throughput_chart(const std::vector<Run>& runs) {
  ChartSpec c{.title = "Throughput", .x_label = "samples", .y_label = "samples per second"};
  for (const auto& r : runs) {
    const auto samples = r.csv.values("samples"), wall = r.csv.values("wall_s");
    Series s;
    s.label = r.name;
    for (size_t i = 1; i < std::min(samples.size(), wall.size()); ++i) {
      const double dt = wall[i] - wall[i - 1];
      if (dt > 0) s.x.push_back(samples[i]), s.y.push_back((samples[i] - samples[i - 1]) / dt);
    }
    c.lines.push_back(s);
  }
  return "<div class=\"charts\">" + svg_line_chart(c) + "</div>";
}

// The folders whose GIFs the report shows: the run folder first, then the sorted rest.
std::vector<fs::path> gif_dirs(const std::string& run_dir, const std::vector<fs::path>& subdirs) {
  std::vector<fs::path> dirs = {run_dir, fs::path(run_dir) / "replays"};
  for (const auto& d : subdirs) dirs.push_back(d), dirs.push_back(d / "replays");
  for (auto& d : dirs) d = d.lexically_normal();
  std::sort(dirs.begin() + 1, dirs.end());
  dirs.erase(std::unique(dirs.begin(), dirs.end()), dirs.end());
  return dirs;
}

// The GIFs in one folder, sorted, after rendering those of its replays that have none.
std::vector<fs::path> gifs_in(const fs::path& d, const ReportOptions& opt) {
  std::vector<fs::path> here;
  for (const auto& e : fs::directory_iterator(d)) here.push_back(e.path());
  std::sort(here.begin(), here.end());
  std::vector<fs::path> rendered;  // appended after the loop: `here` must not grow under it
  for (const auto& p : here) {
    if (p.extension() == ".foosreplay" && opt.render_replays) {
      fs::path g = p;
      g.replace_extension(".gif");
      if (!fs::exists(g)) {
        VideoOptions v;
        v.out = g.string();
        v.render.width = opt.gif_width;
        v.render.height = opt.gif_height;
        v.fps = opt.gif_fps;
        v.max_frames = opt.max_gif_frames;
        render_replay_video(load_replay(p.string()), v);
        rendered.push_back(g);
      }
    }
  }
  here.insert(here.end(), rendered.begin(), rendered.end());
  std::sort(here.begin(), here.end());
  here.erase(std::unique(here.begin(), here.end()), here.end());
  std::vector<fs::path> gifs;
  for (const auto& p : here)
    if (p.extension() == ".gif") gifs.push_back(p);
  return gifs;
}

// GIFs next to the run; replays without one are rendered first.
std::string recorded_episodes(const std::string& run_dir, const std::vector<fs::path>& subdirs,
                              const ReportOptions& opt) {
  std::vector<fs::path> gifs;
  for (const auto& d : gif_dirs(run_dir, subdirs)) {
    if (!fs::is_directory(d)) continue;
    for (const auto& g : gifs_in(d, opt)) gifs.push_back(g);
  }
  std::string body;
  for (const auto& g : gifs) {
    body += fmt::format(
        "<figure><img class=\"replay\" alt=\"{0}\" "
        "src=\"data:image/gif;base64,{1}\"><figcaption>{0}</figcaption></figure>",
        html_escape(fs::relative(g, run_dir).string()), base64_encode(read_file_bytes(g.string())));
  }
  if (body.empty())
    body = "<p>No recorded episodes (foos train --record-every K records some).</p>";
  return body;
}

}  // namespace

std::string build_run_report(const std::string& run_dir, const ReportOptions& opt) {
  if (!fs::is_directory(run_dir))
    throw std::runtime_error(
        fmt::format("{}: not a folder (give the --out folder of foos train)", run_dir));
  // the run in the folder itself, then one per sub-folder
  std::vector<Run> runs;
  add_run(runs, run_dir, fs::path(run_dir).filename().string());
  const std::vector<fs::path> subdirs = sorted_subdirs(run_dir);
  for (const auto& d : subdirs) add_run(runs, d, d.filename().string());
  if (runs.empty()) {
    throw std::runtime_error(fmt::format(
        "{}: no progress.csv in it or in its sub-folders (foos train --out writes one)", run_dir));
  }

  Report rep(fmt::format("foos training report: {}", fs::path(run_dir).filename().string()));
  rep.add_section("Runs", runs_table(runs));
  const std::string pretrain = pretrain_table(runs);
  if (!pretrain.empty()) rep.add_section("Imitation warm start", pretrain);
  rep.add_section("Learning curves", learning_curves(runs));
  rep.add_section("PPO metrics", ppo_metrics(runs));
  rep.add_section("Throughput", throughput_chart(runs));
  rep.add_section("Recorded episodes", recorded_episodes(run_dir, subdirs, opt));
  return rep.html();
}

std::string write_run_report(const std::string& run_dir, const ReportOptions& opt) {
  const std::string html = build_run_report(run_dir, opt);
  const std::string path = (fs::path(run_dir) / "report.html").string();
  write_file_atomic(path, html.data(), html.size());
  return path;
}

}  // namespace foos
