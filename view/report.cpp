#include "view/report.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>

#include "rl/files/file_io.h"
#include "view/replay.h"
#include "view/video.h"

namespace foos {

namespace fs = std::filesystem;

namespace {
const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                          "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// "Nice" axis ticks (1, 2, 5 times a power of ten) covering [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int target = 5) {
  const double span = hi - lo;
  const double raw = span / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) t.push_back(v);
  return t;
}

std::string fmt_tick(double v, double span) {
  if (std::abs(v) < 1e-9 * span) v = 0;  // no "-0" from accumulated steps
  const double a = std::abs(v);
  if (a != 0 && (a >= 1e7 || a < 1e-3)) return fmt::format("{:.3g}", v);
  return fmt::format("{:.6g}", v);
}

}  // namespace

int CsvTable::column(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return int(i);
  return -1;
}

std::vector<double> CsvTable::values(const std::string& name) const {
  const int c = column(name);
  std::vector<double> v;
  if (c < 0) return v;
  for (const auto& r : rows) v.push_back(size_t(c) < r.size() ? r[size_t(c)] : kNaN);
  return v;
}

CsvTable read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open", path));
  CsvTable t;
  std::string line;
  if (!std::getline(in, line))
    throw std::runtime_error(fmt::format("{}: empty file (no header row)", path));
  t.columns = split_csv_line(line);
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    auto cells = split_csv_line(line);
    if (cells.size() != t.columns.size()) {
      throw std::runtime_error(fmt::format("{}:{}: {} cells, the header has {} columns", path, n,
                                           cells.size(), t.columns.size()));
    }
    std::vector<double> row;
    for (const auto& c : cells) {
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      row.push_back(c.empty() || end == c.c_str() ? kNaN : v);
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

Band bootstrap_band(const std::vector<Series>& runs, int resamples, uint64_t seed) {
  Band b;
  b.runs = int(runs.size());
  if (runs.empty()) return b;
  size_t n = runs[0].y.size();
  for (const auto& r : runs) n = std::min(n, r.y.size());
  // mt19937_64 is specified bit for bit by the standard (distributions are not), so the
  // band is the same on every standard library.
  std::mt19937_64 rng(seed);
  auto pick = [&](std::mt19937_64& g) { return size_t(g() % runs.size()); };
  std::vector<double> means(static_cast<size_t>(resamples));
  for (size_t i = 0; i < n; ++i) {
    bool finite = true;
    double sum = 0;
    for (const auto& r : runs) finite &= std::isfinite(r.y[i]), sum += r.y[i];
    if (!finite) continue;
    for (int k = 0; k < resamples; ++k) {
      double s = 0;
      for (size_t j = 0; j < runs.size(); ++j) s += runs[pick(rng)].y[i];
      means[size_t(k)] = s / double(runs.size());
    }
    std::sort(means.begin(), means.end());
    auto q = [&](double p) { return means[size_t(std::floor(p * double(resamples - 1) + 0.5))]; };
    b.x.push_back(i < runs[0].x.size() ? runs[0].x[i] : double(i));
    b.mean.push_back(sum / double(runs.size()));
    b.lo.push_back(q(0.025));
    b.hi.push_back(q(0.975));
  }
  return b;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '&':
        o += "&amp;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string svg_line_chart(const ChartSpec& c) {
  const double W = c.width, H = c.height, ml = 64, mr = 16, mt = 28, mb = 44;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto grow = [&](const std::vector<double>& xs, const std::vector<double>& ys) {
    for (size_t i = 0; i < std::min(xs.size(), ys.size()); ++i) {
      if (!std::isfinite(xs[i]) || !std::isfinite(ys[i])) continue;
      x0 = std::min(x0, xs[i]), x1 = std::max(x1, xs[i]);
      y0 = std::min(y0, ys[i]), y1 = std::max(y1, ys[i]);
    }
  };
  for (const auto& l : c.lines) grow(l.x, l.y);
  for (const auto& b : c.bands) grow(b.x, b.lo), grow(b.x, b.hi);
  std::ostringstream s;
  s << fmt::format(
      "<svg class=\"chart\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {} {}\" "
      "width=\"{}\" height=\"{}\">",
      W, H, W, H);
  s << fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>", W, H);
  s << fmt::format(
      "<text x=\"{}\" y=\"18\" font-size=\"14\" font-family=\"sans-serif\" "
      "text-anchor=\"middle\">{}</text>",
      W / 2, html_escape(c.title));
  if (!(x1 >= x0) || !(y1 >= y0)) {
    s << fmt::format(
        "<text x=\"{}\" y=\"{}\" font-size=\"12\" text-anchor=\"middle\" "
        "font-family=\"sans-serif\">no data</text></svg>",
        W / 2, H / 2);
    return s.str();
  }
  if (x1 == x0) x1 = x0 + 1;
  if (y1 == y0) {  // a constant (e.g. the learning rate): centre it with a visible range
    const double d = y0 != 0 ? 0.1 * std::abs(y0) : 0.5;
    y0 -= d, y1 += d;
  }
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad, y1 += pad;
  auto X = [&](double x) { return ml + (x - x0) / (x1 - x0) * (W - ml - mr); };
  auto Y = [&](double y) { return H - mb - (y - y0) / (y1 - y0) * (H - mt - mb); };
  // axes and ticks
  s << fmt::format("<g font-family=\"sans-serif\" font-size=\"11\" fill=\"#333\">");
  for (double t : nice_ticks(y0, y1)) {
    s << fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e5e5e5\"/>", ml,
        Y(t), W - mr, Y(t));
    s << fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>", ml - 4,
                     Y(t) + 4, fmt_tick(t, y1 - y0));
  }
  for (double t : nice_ticks(x0, x1)) {
    s << fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e5e5e5\"/>", X(t),
        mt, X(t), H - mb);
    s << fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>", X(t),
                     H - mb + 14, fmt_tick(t, x1 - x0));
  }
  s << fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#555\"/>", ml, mt,
      W - ml - mr, H - mt - mb);
  s << fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                   ml + (W - ml - mr) / 2, H - 8, html_escape(c.x_label));
  s << fmt::format(
      "<text transform=\"translate(14,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
      mt + (H - mt - mb) / 2, html_escape(c.y_label));
  s << "</g>";
  int colour = 0;
  std::vector<std::pair<std::string, std::string>> legend;
  auto draw_line = [&](const Series& l) {
    const std::string col = l.color.empty() ? kPalette[colour++ % 10] : l.color;
    std::ostringstream pts;
    for (size_t i = 0; i < std::min(l.x.size(), l.y.size()); ++i)
      if (std::isfinite(l.x[i]) && std::isfinite(l.y[i]))
        pts << fmt::format("{:.1f},{:.1f} ", X(l.x[i]), Y(l.y[i]));
    s << fmt::format(
        "<polyline class=\"line\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>",
        pts.str(), col);
    if (!l.label.empty()) legend.emplace_back(col, l.label);
  };
  // Lines with a colour of their own (e.g. the single runs under a band) go underneath.
  for (const auto& l : c.lines)
    if (!l.color.empty()) draw_line(l);
  for (size_t bi = 0; bi < c.bands.size(); ++bi) {
    const Band& b = c.bands[bi];
    const std::string col = kPalette[colour++ % 10];
    std::ostringstream pts;
    for (size_t i = 0; i < b.x.size(); ++i)
      pts << fmt::format("{:.1f},{:.1f} ", X(b.x[i]), Y(b.hi[i]));
    for (size_t i = b.x.size(); i-- > 0;)
      pts << fmt::format("{:.1f},{:.1f} ", X(b.x[i]), Y(b.lo[i]));
    s << fmt::format(
        "<polygon class=\"band\" points=\"{}\" fill=\"{}\" fill-opacity=\"0.22\" stroke=\"none\"/>",
        pts.str(), col);
    std::ostringstream line;
    for (size_t i = 0; i < b.x.size(); ++i)
      line << fmt::format("{:.1f},{:.1f} ", X(b.x[i]), Y(b.mean[i]));
    s << fmt::format(
        "<polyline class=\"line\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.8\"/>",
        line.str(), col);
    legend.emplace_back(col, bi < c.band_labels.size()
                                 ? c.band_labels[bi]
                                 : fmt::format("mean of {} runs, 95% bootstrap band", b.runs));
  }
  for (const auto& l : c.lines)
    if (l.color.empty()) draw_line(l);
  for (size_t i = 0; i < legend.size(); ++i) {
    const double ly = mt + 8 + 14 * double(i);
    s << fmt::format("<rect x=\"{}\" y=\"{:.1f}\" width=\"10\" height=\"3\" fill=\"{}\"/>", ml + 8,
                     ly, legend[i].first);
    s << fmt::format(
        "<text x=\"{}\" y=\"{:.1f}\" font-size=\"11\" font-family=\"sans-serif\">{}</text>",
        ml + 22, ly + 4, html_escape(legend[i].second));
  }
  s << "</svg>";
  return s.str();
}

std::string html_matrix(const std::string& title, const std::vector<std::string>& row_names,
                        const std::vector<std::string>& col_names,
                        const std::vector<std::vector<double>>& values, double lo, double hi) {
  std::ostringstream s;
  s << "<table class=\"matrix\"><caption>" << html_escape(title) << "</caption><tr><th></th>";
  for (const auto& c : col_names) s << "<th>" << html_escape(c) << "</th>";
  s << "</tr>";
  for (size_t r = 0; r < row_names.size(); ++r) {
    s << "<tr><th>" << html_escape(row_names[r]) << "</th>";
    for (size_t c = 0; c < col_names.size(); ++c) {
      const double v = r < values.size() && c < values[r].size() ? values[r][c] : kNaN;
      const double f =
          std::isfinite(v) && hi > lo ? std::clamp((v - lo) / (hi - lo), 0.0, 1.0) : 0.0;
      s << fmt::format("<td style=\"background:rgba(31,119,180,{:.2f})\">{}</td>", 0.1 + 0.8 * f,
                       std::isfinite(v) ? fmt::format("{:.3f}", v) : "-");
    }
    s << "</tr>";
  }
  s << "</table>";
  return s.str();
}

std::string base64_encode(const std::vector<uint8_t>& d) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((d.size() + 2) / 3 * 4);
  for (size_t i = 0; i < d.size(); i += 3) {
    const uint32_t n = uint32_t(d[i]) << 16 | (i + 1 < d.size() ? uint32_t(d[i + 1]) << 8 : 0) |
                       (i + 2 < d.size() ? uint32_t(d[i + 2]) : 0);
    o += t[(n >> 18) & 63];
    o += t[(n >> 12) & 63];
    o += i + 1 < d.size() ? t[(n >> 6) & 63] : '=';
    o += i + 2 < d.size() ? t[n & 63] : '=';
  }
  return o;
}

void Report::add_section(const std::string& heading, const std::string& html_body) {
  sections_.emplace_back(heading, html_body);
}

std::string Report::html() const {
  std::ostringstream s;
  s << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>"
    << html_escape(title_)
    << "</title><style>body{font-family:sans-serif;margin:24px;background:#fafafa;color:#222}"
       "h1{font-size:22px}h2{font-size:18px;border-bottom:1px solid #ccc;padding-bottom:4px}"
       ".charts{display:flex;flex-wrap:wrap;gap:12px}svg.chart{background:#fff;border:1px solid "
       "#ddd}"
       "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px "
       "8px;text-align:right}"
       "figure{display:inline-block;margin:8px}img.replay{border:1px solid "
       "#999}</style></head><body>\n";
  s << "<h1>" << html_escape(title_) << "</h1>\n";
  for (const auto& [h, body] : sections_)
    s << "<section><h2>" << html_escape(h) << "</h2>\n" << body << "\n</section>\n";
  s << "</body></html>\n";
  return s.str();
}

namespace {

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

}  // namespace

std::string build_run_report(const std::string& run_dir, const ReportOptions& opt) {
  if (!fs::is_directory(run_dir))
    throw std::runtime_error(
        fmt::format("{}: not a folder (give the --out folder of foos train)", run_dir));
  std::vector<Run> runs;
  auto try_add = [&](const fs::path& dir, const std::string& name) {
    const fs::path p = dir / "progress.csv";
    if (fs::is_regular_file(p)) runs.push_back({name, read_csv(p.string()), dir});
  };
  try_add(run_dir, fs::path(run_dir).filename().string());
  std::vector<fs::path> subdirs;
  for (const auto& e : fs::directory_iterator(run_dir))
    if (e.is_directory()) subdirs.push_back(e.path());
  std::sort(subdirs.begin(), subdirs.end());
  for (const auto& d : subdirs) try_add(d, d.filename().string());
  if (runs.empty()) {
    throw std::runtime_error(fmt::format(
        "{}: no progress.csv in it or in its sub-folders (foos train --out writes one)", run_dir));
  }

  Report rep(fmt::format("foos training report: {}", fs::path(run_dir).filename().string()));
  {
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
    rep.add_section("Runs", s.str());
  }
  {  // foos train --pretrain: what the behaviour cloning did (pretrain.json)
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
    if (any) {
      s << "</table><p>Behaviour cloning on <code>foos plan</code> demonstrations before PPO "
           "(docs/training.md, \"Imitation warm start\"); demonstrated steps are not counted "
           "in the samples.</p>";
      rep.add_section("Imitation warm start", s.str());
    }
  }
  auto curves = [&](const std::string& col, const std::string& title, const std::string& ylabel) {
    ChartSpec c;
    c.title = title;
    c.x_label = "samples";
    c.y_label = ylabel;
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
  };
  {
    std::string body = "<div class=\"charts\">";
    body += curves("mean_return", "Average cumulative reward per rollout", "mean return");
    body += curves("goal_rate", "Goal rate", "goals per episode");
    body += curves("behind_striker_rate", "Ball behind the striker", "rate per episode");
    body += curves("mean_episode_steps", "Episode length", "steps (1/60 s)");
    body += "</div>";
    if (runs.size() > 1)
      body += fmt::format(
          "<p>Band: 95% percentile bootstrap of the mean over the {} runs (1000 resamples).</p>",
          runs.size());
    rep.add_section("Learning curves", body);
  }
  {
    std::string body = "<div class=\"charts\">";
    for (const auto& col : runs[0].csv.columns)
      if (col.rfind("train/", 0) == 0) body += curves(col, col, col.substr(6));
    body += "</div>";
    rep.add_section("PPO metrics", body);
  }
  {
    ChartSpec c;
    c.title = "Throughput";
    c.x_label = "samples";
    c.y_label = "samples per second";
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
    rep.add_section("Throughput", "<div class=\"charts\">" + svg_line_chart(c) + "</div>");
  }
  {
    // GIFs next to the run; replays without one are rendered first.
    std::vector<fs::path> dirs = {run_dir, fs::path(run_dir) / "replays"};
    for (const auto& d : subdirs) dirs.push_back(d), dirs.push_back(d / "replays");
    for (auto& d : dirs) d = d.lexically_normal();
    std::sort(dirs.begin() + 1, dirs.end());
    dirs.erase(std::unique(dirs.begin(), dirs.end()), dirs.end());
    std::vector<fs::path> gifs;
    for (const auto& d : dirs) {
      if (!fs::is_directory(d)) continue;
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
      for (const auto& p : here)
        if (p.extension() == ".gif") gifs.push_back(p);
    }
    std::string body;
    for (const auto& g : gifs) {
      body += fmt::format(
          "<figure><img class=\"replay\" alt=\"{0}\" "
          "src=\"data:image/gif;base64,{1}\"><figcaption>{0}</figcaption></figure>",
          html_escape(fs::relative(g, run_dir).string()),
          base64_encode(read_file_bytes(g.string())));
    }
    if (body.empty())
      body = "<p>No recorded episodes (foos train --record-every K records some).</p>";
    rep.add_section("Recorded episodes", body);
  }
  return rep.html();
}

std::string write_run_report(const std::string& run_dir, const ReportOptions& opt) {
  const std::string html = build_run_report(run_dir, opt);
  const std::string path = (fs::path(run_dir) / "report.html").string();
  write_file_atomic(path, html.data(), html.size());
  return path;
}

}  // namespace foos
