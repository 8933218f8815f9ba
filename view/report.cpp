// The report's building blocks (view/report.h): CSV tables, the bootstrap band, SVG line
// charts, coloured matrices, base64 and the page; the run report's sections are in
// view/run_report.cpp.
#include "view/report.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>

namespace foos {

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

namespace {

// A chart's data range and its mapping onto the plot area inside the margins (SVG units).
struct Plot {
  static constexpr double ml = 64, mr = 16, mt = 28, mb = 44;  // left, right, top, bottom
  double W, H;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  double X(double x) const { return ml + (x - x0) / (x1 - x0) * (W - ml - mr); }
  double Y(double y) const { return H - mb - (y - y0) / (y1 - y0) * (H - mt - mb); }
  bool empty() const { return !(x1 >= x0) || !(y1 >= y0); }
};

// The bounding box of every finite point of the chart's lines and bands.
Plot data_range(const ChartSpec& c) {
  Plot p{double(c.width), double(c.height)};
  auto grow = [&](const std::vector<double>& xs, const std::vector<double>& ys) {
    for (size_t i = 0; i < std::min(xs.size(), ys.size()); ++i) {
      if (!std::isfinite(xs[i]) || !std::isfinite(ys[i])) continue;
      p.x0 = std::min(p.x0, xs[i]), p.x1 = std::max(p.x1, xs[i]);
      p.y0 = std::min(p.y0, ys[i]), p.y1 = std::max(p.y1, ys[i]);
    }
  };
  for (const auto& l : c.lines) grow(l.x, l.y);
  for (const auto& b : c.bands) grow(b.x, b.lo), grow(b.x, b.hi);
  return p;
}

// A visible range for degenerate data, and a margin above and below the values.
void widen_range(Plot& p) {
  if (p.x1 == p.x0) p.x1 = p.x0 + 1;
  if (p.y1 == p.y0) {  // a constant (e.g. the learning rate): centre it with a visible range
    const double d = p.y0 != 0 ? 0.1 * std::abs(p.y0) : 0.5;
    p.y0 -= d, p.y1 += d;
  }
  const double pad = 0.05 * (p.y1 - p.y0);
  p.y0 -= pad, p.y1 += pad;
}

// The <svg> element's opening, its background and the title.
std::string chart_opening(const ChartSpec& c, double W, double H) {
  std::string s = fmt::format(
      "<svg class=\"chart\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {} {}\" "
      "width=\"{}\" height=\"{}\">",
      W, H, W, H);
  s += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>", W, H);
  s += fmt::format(
      "<text x=\"{}\" y=\"18\" font-size=\"14\" font-family=\"sans-serif\" "
      "text-anchor=\"middle\">{}</text>",
      W / 2, html_escape(c.title));
  return s;
}

// Grid lines with their tick labels, the plot area's frame and the axis labels.
std::string chart_axes(const ChartSpec& c, const Plot& p) {
  const double W = p.W, H = p.H, ml = p.ml, mr = p.mr, mt = p.mt, mb = p.mb;
  std::ostringstream s;
  s << fmt::format("<g font-family=\"sans-serif\" font-size=\"11\" fill=\"#333\">");
  for (double t : nice_ticks(p.y0, p.y1)) {
    s << fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e5e5e5\"/>", ml,
        p.Y(t), W - mr, p.Y(t));
    s << fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>", ml - 4,
                     p.Y(t) + 4, fmt_tick(t, p.y1 - p.y0));
  }
  for (double t : nice_ticks(p.x0, p.x1)) {
    s << fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e5e5e5\"/>",
        p.X(t), mt, p.X(t), H - mb);
    s << fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>", p.X(t),
                     H - mb + 14, fmt_tick(t, p.x1 - p.x0));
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
  return s.str();
}

// Draws lines and bands in the palette's colours, in drawing order, and keeps the legend.
class ChartInk {
 public:
  explicit ChartInk(const Plot& p) : p_(p) {}

  std::string line(const Series& l) {
    const std::string col = l.color.empty() ? kPalette[colour_++ % 10] : l.color;
    std::ostringstream pts;
    for (size_t i = 0; i < std::min(l.x.size(), l.y.size()); ++i)
      if (std::isfinite(l.x[i]) && std::isfinite(l.y[i]))
        pts << fmt::format("{:.1f},{:.1f} ", p_.X(l.x[i]), p_.Y(l.y[i]));
    if (!l.label.empty()) legend_.emplace_back(col, l.label);
    return fmt::format(
        "<polyline class=\"line\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>",
        pts.str(), col);
  }

  // The band's area, then its mean as a line.
  std::string band(const Band& b, const std::string& label) {
    const std::string col = kPalette[colour_++ % 10];
    std::ostringstream pts;
    for (size_t i = 0; i < b.x.size(); ++i)
      pts << fmt::format("{:.1f},{:.1f} ", p_.X(b.x[i]), p_.Y(b.hi[i]));
    for (size_t i = b.x.size(); i-- > 0;)
      pts << fmt::format("{:.1f},{:.1f} ", p_.X(b.x[i]), p_.Y(b.lo[i]));
    std::string s = fmt::format(
        "<polygon class=\"band\" points=\"{}\" fill=\"{}\" fill-opacity=\"0.22\" stroke=\"none\"/>",
        pts.str(), col);
    std::ostringstream line;
    for (size_t i = 0; i < b.x.size(); ++i)
      line << fmt::format("{:.1f},{:.1f} ", p_.X(b.x[i]), p_.Y(b.mean[i]));
    s += fmt::format(
        "<polyline class=\"line\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.8\"/>",
        line.str(), col);
    legend_.emplace_back(col, label);
    return s;
  }

  // The labels of everything drawn so far, top left inside the plot area.
  std::string legend() const {
    std::string s;
    for (size_t i = 0; i < legend_.size(); ++i) {
      const double ly = p_.mt + 8 + 14 * double(i);
      s += fmt::format("<rect x=\"{}\" y=\"{:.1f}\" width=\"10\" height=\"3\" fill=\"{}\"/>",
                       p_.ml + 8, ly, legend_[i].first);
      s += fmt::format(
          "<text x=\"{}\" y=\"{:.1f}\" font-size=\"11\" font-family=\"sans-serif\">{}</text>",
          p_.ml + 22, ly + 4, html_escape(legend_[i].second));
    }
    return s;
  }

 private:
  const Plot& p_;
  int colour_ = 0;
  std::vector<std::pair<std::string, std::string>> legend_;  // (colour, label)
};

}  // namespace

std::string svg_line_chart(const ChartSpec& c) {
  Plot p = data_range(c);
  std::ostringstream s;
  s << chart_opening(c, p.W, p.H);
  if (p.empty()) {
    s << fmt::format(
        "<text x=\"{}\" y=\"{}\" font-size=\"12\" text-anchor=\"middle\" "
        "font-family=\"sans-serif\">no data</text></svg>",
        p.W / 2, p.H / 2);
    return s.str();
  }
  widen_range(p);
  s << chart_axes(c, p);
  ChartInk ink(p);
  // Lines with a colour of their own (e.g. the single runs under a band) go underneath.
  for (const auto& l : c.lines)
    if (!l.color.empty()) s << ink.line(l);
  for (size_t bi = 0; bi < c.bands.size(); ++bi) {
    const Band& b = c.bands[bi];
    s << ink.band(b, bi < c.band_labels.size()
                         ? c.band_labels[bi]
                         : fmt::format("mean of {} runs, 95% bootstrap band", b.runs));
  }
  for (const auto& l : c.lines)
    if (l.color.empty()) s << ink.line(l);
  s << ink.legend();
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

}  // namespace foos
