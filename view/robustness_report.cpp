#include "view/robustness_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <vector>

#include "view/report.h"

namespace foos {

using json = nlohmann::json;

namespace {

std::string value_text(double v) {
  return fmt::format("{:.4g}", v);
}

}  // namespace

std::string robustness_report_html(const json& m) {
  const std::string metric =
      m.at("metric").get<std::string>() == "goal_rate" ? "goal rate" : "conceded rate";
  Report report(fmt::format("Robustness of {} ({}) against {}", m.at("agent").get<std::string>(),
                            m.at("role").get<std::string>(), m.at("opponent").get<std::string>()));
  const json& nominal = m.at("nominal");
  std::string intro = fmt::format(
      "<p>{} on the nominal table: <b>{:.3f}</b> (95 % Wilson interval {:.3f} to {:.3f}), "
      "{} episodes per setting, {} task, seed {}; {} settings in {:.0f} s.</p>",
      metric, nominal.at("rate").get<double>(), nominal.at("ci95")[0].get<double>(),
      nominal.at("ci95")[1].get<double>(), m.at("episodes_per_setting").get<long>(),
      m.at("task").get<std::string>(), m.at("seed").get<uint64_t>(), m.at("settings").get<long>(),
      m.at("wall_s").get<double>());
  if (m.contains("worst_inside_ranges") && !m["worst_inside_ranges"].is_null()) {
    const json& w = m["worst_inside_ranges"];
    const bool striker = m.at("metric").get<std::string>() == "goal_rate";
    intro += fmt::format(
        "<p>Worst setting inside the ranges, one parameter at a time: {} = {} with {} "
        "{:.3f}; {} {:.0f} %.</p>",
        html_escape(w.at("param").get<std::string>()), value_text(w.at("value").get<double>()),
        metric, w.at("rate").get<double>(),
        striker ? "as a share of the nominal rate," : "the nominal conceded rate as a share of it,",
        100 * w.at("ratio").get<double>());
  }
  if (m.contains("against_target")) {
    // every setting inside the ranges: what the agent keeps of its nominal rate, on the
    // episodes paired with the nominal table's, and the verdict against the target
    const json& t = m["against_target"];
    intro += fmt::format(
        "<p>Against the target of {:.2f} of the nominal rate, on each setting's paired 95 % "
        "interval: {} settings inside the ranges meet it, {} miss it, {} are undecided (more "
        "episodes decide).</p>",
        m.at("target").get<double>(), t.at("meets").size(), t.at("misses").size(),
        t.at("undecided").size());
    std::string rows;
    for (const json& s : m.at("singles"))
      for (const json& p : s.at("points")) {
        if (!p.at("inside_range").get<bool>() || !p.contains("kept")) continue;
        rows += fmt::format(
            "<tr><td>{}</td><td>{}</td><td>{:.4f}</td><td>{:.3f}</td><td>{:.3f} to "
            "{:.3f}</td><td>{}</td></tr>",
            html_escape(s.at("param").get<std::string>()), value_text(p.at("value").get<double>()),
            p.at("rate").get<double>(), p.at("kept").get<double>(),
            p.at("kept_ci95")[0].get<double>(), p.at("kept_ci95")[1].get<double>(),
            html_escape(p.at("verdict").get<std::string>()));
      }
    intro += "<table><tr><th>parameter</th><th>value</th><th>" + metric +
             "</th><th>kept</th><th>95 % interval</th><th>verdict</th></tr>" + rows + "</table>";
  }
  report.add_section("Summary", intro);

  std::string charts;
  for (const json& s : m.at("singles")) {
    Series rate{.label = metric, .x = {}, .y = {}, .color = ""};
    Band band;
    for (const json& p : s.at("points")) {
      const double v = p.at("value").get<double>();
      rate.x.push_back(v), rate.y.push_back(p.at("rate").get<double>());
      band.x.push_back(v), band.mean.push_back(p.at("rate").get<double>());
      band.lo.push_back(p.at("ci95")[0].get<double>());
      band.hi.push_back(p.at("ci95")[1].get<double>());
    }
    band.runs = 1;
    Series at_nominal{.label = "nominal table", .x = {}, .y = {}, .color = "#888"};
    for (double x : rate.x) at_nominal.x.push_back(x), at_nominal.y.push_back(nominal["rate"]);
    const std::string name = s.at("param").get<std::string>();
    // the title short enough for the chart's width; the ranges go under the axis
    const std::string title = fmt::format("{} ({})", name, s.at("unit").get<std::string>());
    const std::string x_label = fmt::format(
        "nominal {}, {} [{}, {}]", value_text(s.at("nominal").get<double>()),
        s.at("randomized_in_config").get<bool>() ? "trained on" : "default range",
        value_text(s.at("range")[0].get<double>()), value_text(s.at("range")[1].get<double>()));
    charts += svg_line_chart({.title = title,
                              .x_label = x_label,
                              .y_label = metric,
                              .lines = {at_nominal},
                              .bands = {band},
                              .band_labels = {metric + ", 95 % interval"},
                              .width = 420,
                              .height = 240});
  }
  report.add_section("One parameter at a time", charts);

  std::string maps;
  for (const json& p : m.at("pairs")) {
    const std::string a = p.at("params")[0], b = p.at("params")[1];
    std::vector<std::string> rows, cols;
    for (const json& y : p.at("y")) rows.push_back(b + " " + value_text(y.get<double>()));
    for (const json& x : p.at("x")) cols.push_back(value_text(x.get<double>()));
    std::vector<std::vector<double>> values;
    double lo = 1, hi = 0;  // the colours span the map's own rates
    for (const json& r : p.at("rate")) {
      values.push_back(r.get<std::vector<double>>());
      for (double v : values.back()) lo = std::min(lo, v), hi = std::max(hi, v);
    }
    maps += html_matrix(fmt::format("{} by {} ({}; {} trained on [{}, {}], {} on [{}, {}])", a, b,
                                    metric, a, value_text(p["x_range"][0].get<double>()),
                                    value_text(p["x_range"][1].get<double>()), b,
                                    value_text(p["y_range"][0].get<double>()),
                                    value_text(p["y_range"][1].get<double>())),
                        rows, cols, values, lo, hi);
  }
  if (!maps.empty()) report.add_section("Pairs", maps);
  return report.html();
}

}  // namespace foos
