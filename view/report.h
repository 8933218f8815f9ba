// The run report: one self-contained report.html (inline SVG charts drawn here, GIFs as
// base64 data URIs), for a training run folder (docs/viewing.md).
//
// Built from sections so that a league run adds its own (round-robin matrices with
// html_matrix, per-agent curves with svg_line_chart) without touching the run sections.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace foos {

// A numeric CSV with a header row (progress.csv). Empty or non-numeric cells are NaN.
struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name) const;                  // -1 when absent
  std::vector<double> values(const std::string& name) const;  // empty when absent
};
CsvTable read_csv(const std::string& path);  // throws std::runtime_error naming the file/line

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string color;  // CSS colour; "" = from the palette
};

// Mean over runs at each index where every run has a finite value, with a percentile
// bootstrap 95% band: resample the runs with replacement `resamples` times (fixed seed, so
// the same runs give the same band) and take the 2.5th and 97.5th percentiles of the mean.
struct Band {
  std::vector<double> x, mean, lo, hi;
  int runs = 0;
};
Band bootstrap_band(const std::vector<Series>& runs, int resamples = 1000, uint64_t seed = 1);

// Built with designated initialisers ({.title = ..., .width = ...}): a member left out is
// empty, or the default size; the {} keep -Wmissing-field-initializers quiet about them.
struct ChartSpec {
  std::string title{}, x_label{}, y_label{};
  std::vector<Series> lines{};
  std::vector<Band> bands{};  // drawn under the lines, with their mean as a line
  std::vector<std::string> band_labels{};
  int width = 600, height = 300;  // SVG viewBox
};
std::string svg_line_chart(const ChartSpec& spec);

// A coloured table of values (e.g. a striker x goalkeeper goal-rate matrix).
std::string html_matrix(const std::string& title, const std::vector<std::string>& row_names,
                        const std::vector<std::string>& col_names,
                        const std::vector<std::vector<double>>& values, double lo, double hi);

std::string base64_encode(const std::vector<uint8_t>& data);
std::string html_escape(const std::string& s);

class Report {
 public:
  explicit Report(std::string title) : title_(std::move(title)) {}
  void add_section(const std::string& heading, const std::string& html_body);
  std::string html() const;

 private:
  std::string title_;
  std::vector<std::pair<std::string, std::string>> sections_;
};

struct ReportOptions {
  bool render_replays = true;  // render replays without a GIF next to them (320x180, 20 fps)
  int gif_width = 320, gif_height = 180;
  double gif_fps = 20;
  long max_gif_frames = 400;
};

// Builds the report of a run folder: DIR/progress.csv, or DIR/*/progress.csv for several
// seeds or agents (one band across them); GIFs in DIR, DIR/replays and DIR/*/.
std::string build_run_report(const std::string& run_dir, const ReportOptions& opt = {});
// Writes DIR/report.html atomically and returns its path.
std::string write_run_report(const std::string& run_dir, const ReportOptions& opt = {});

}  // namespace foos
