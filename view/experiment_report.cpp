// The report of a foos experiment folder (view/experiment_report.h).
#include "view/experiment_report.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "rl/files/file_io.h"
#include "view/report.h"

namespace foos {

namespace {

std::string cell(double v, const char* f = "{:.3f}") {
  return std::isfinite(v) ? fmt::format(fmt::runtime(f), v) : "-";
}
std::string pct(double v) {
  return std::isfinite(v) ? fmt::format("{:.1f}%", 100 * v) : "-";
}

std::string interval_cell(const Interval& i) {
  return fmt::format("{} [{}, {}]", cell(i.value), cell(i.lo), cell(i.hi));
}

// Fig. 4: one bar per channel (the mean importance score over agents), its bootstrap 95 %
// interval as a whisker and every agent's score as a dot.
std::string importance_chart(const ImportanceSummary& imp) {
  std::vector<const ImportanceEntry*> ch;
  for (const auto& e : imp.entries)
    if (e.level == "channel") ch.push_back(&e);
  const double W = 640, H = 340, ml = 70, mr = 20, mt = 30, mb = 50;
  double lo = 0, hi = 0;
  for (const auto* e : ch) {
    for (double v : e->per_agent)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    for (double v : {e->ci.lo, e->ci.hi})
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  if (hi - lo < 1e-9) lo -= 1, hi += 1;
  const double pad = 0.08 * (hi - lo);
  lo -= pad, hi += pad;
  auto y = [&](double v) { return mt + (hi - v) / (hi - lo) * (H - mt - mb); };
  std::string svg = fmt::format(
      "<svg class=\"chart importance\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {} {}\" "
      "width=\"{}\" height=\"{}\"><rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" "
      "fill=\"#ffffff\"/>",
      W, H, W, H, W, H);
  svg += fmt::format(
      "<text x=\"{}\" y=\"18\" font-size=\"13\" font-family=\"sans-serif\">Importance score "
      "per channel (perturbed - baseline return), {} agents</text>",
      ml, imp.seeds.size());
  for (int k = 0; k <= 4; ++k) {  // y grid
    const double v = lo + (hi - lo) * k / 4;
    svg += fmt::format(
        "<line x1=\"{}\" x2=\"{}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#ddd\"/><text x=\"{}\" "
        "y=\"{:.1f}\" font-size=\"10\" text-anchor=\"end\" "
        "font-family=\"sans-serif\">{:.3g}</text>",
        ml, W - mr, y(v), y(v), ml - 4, y(v) + 3, v);
  }
  svg += fmt::format("<line x1=\"{}\" x2=\"{}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#333\"/>", ml,
                     W - mr, y(0), y(0));
  const double slot = ch.empty() ? 0 : (W - ml - mr) / double(ch.size());
  for (size_t i = 0; i < ch.size(); ++i) {
    const ImportanceEntry& e = *ch[i];
    const double cx = ml + slot * (double(i) + 0.5), bw = slot * 0.5;
    if (std::isfinite(e.mean))
      svg += fmt::format(
          "<rect class=\"bar\" x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" "
          "fill=\"{}\" fill-opacity=\"0.6\"><title>{}: mean {:.4f}</title></rect>",
          cx - bw / 2, std::min(y(0), y(e.mean)), bw, std::abs(y(0) - y(e.mean)),
          e.name == imp.worst_channel ? "#d62728" : "#1f77b4", html_escape(e.name), e.mean);
    if (std::isfinite(e.ci.lo) && std::isfinite(e.ci.hi))
      svg += fmt::format(
          "<line class=\"ci\" x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"{1:.1f}\" y2=\"{2:.1f}\" "
          "stroke=\"#000\"/><line x1=\"{3:.1f}\" x2=\"{4:.1f}\" y1=\"{1:.1f}\" y2=\"{1:.1f}\" "
          "stroke=\"#000\"/><line x1=\"{3:.1f}\" x2=\"{4:.1f}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" "
          "stroke=\"#000\"/>",
          cx, y(e.ci.lo), y(e.ci.hi), cx - 6, cx + 6);
    for (size_t k = 0; k < e.per_agent.size(); ++k)
      if (std::isfinite(e.per_agent[k]))
        svg += fmt::format(
            "<circle class=\"agent\" cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"#333\"><title>seed "
            "{}: {:.4f}</title></circle>",
            cx + bw * 0.7 * ((double(k) + 0.5) / double(e.per_agent.size()) - 0.5),
            y(e.per_agent[k]), k < imp.seeds.size() ? imp.seeds[k] : 0, e.per_agent[k]);
    svg += fmt::format(
        "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"12\" text-anchor=\"middle\" "
        "font-family=\"sans-serif\">{}</text>",
        cx, H - mb + 18, html_escape(e.name));
  }
  return svg + "</svg>";
}

std::string importance_section(const ImportanceSummary& imp) {
  std::string b = "<div class=\"charts\">" + importance_chart(imp) + "</div>";
  double base = 0;
  for (double v : imp.baseline) base += v;
  base = imp.baseline.empty() ? NAN : base / double(imp.baseline.size());
  b += fmt::format(
      "<p>Dropout permutation test (the paper's reference [15]): for every seed's final agent "
      "(deterministic actions, frozen normaliser) {} episodes unperturbed (mean return "
      "{}) and {} episodes for each channel with its values replaced by draws from the "
      "histograms of the observations seen in training. Score = perturbed - baseline mean "
      "return; negative: the agent uses the channel. Bars: the mean over agents, whiskers: "
      "its bootstrap 95% interval over agents, dots: the agents. Red: the worst channel "
      "(highest score), <b>{}</b>, which obs-drop-worst removes.</p>",
      imp.episodes, cell(base, "{:.4f}"), imp.episodes, html_escape(imp.worst_channel));
  b += "<table><tr><th>level</th><th>name</th><th>mean score [95% CI]</th><th>sd</th><th>min - "
       "max</th><th>per agent</th></tr>";
  for (const auto& e : imp.entries) {
    std::string pa;
    for (size_t k = 0; k < e.per_agent.size(); ++k)
      pa += (k ? ", " : "") + cell(e.per_agent[k], "{:.4f}");
    b += fmt::format(
        "<tr><td>{}</td><td style=\"text-align:left\">{}</td><td>{} [{}, {}]</td><td>{}</td><td>{} "
        "- {}</td><td>{}</td></tr>",
        e.level, html_escape(e.name), cell(e.mean, "{:.4f}"), cell(e.ci.lo, "{:.4f}"),
        cell(e.ci.hi, "{:.4f}"), cell(e.sd, "{:.4f}"), cell(e.min, "{:.4f}"), cell(e.max, "{:.4f}"),
        pa);
  }
  return b + "</table>";
}

}  // namespace

std::string build_experiment_report(const ExperimentSummary& s, const ImportanceSummary* imp) {
  Report rep(fmt::format("foos experiment {} ({})", s.plan.experiment, s.figures));
  rep.add_section("Experiment",
                  fmt::format(
                      "<p>{}.</p><p>Budget <b>{}</b>: {} samples per run ({} rollouts of 2048), "
                      "seeds {}, {} evaluation episodes per final agent.</p>",
                      html_escape(s.description), html_escape(s.plan.budget), s.plan.samples,
                      (s.plan.samples + 2047) / 2048,
                      [&] {
                        std::string t;
                        for (size_t i = 0; i < s.plan.seeds.size(); ++i)
                          t += (i ? ", " : "") + std::to_string(s.plan.seeds[i]);
                        return t;
                      }(),
                      s.plan.eval_episodes));
  std::vector<std::string> groups;
  for (const auto& v : s.variants)
    if (std::find(groups.begin(), groups.end(), v.group) == groups.end()) groups.push_back(v.group);
  std::string body = "<div class=\"charts\">";
  for (size_t m = 0; m < s.metrics.size(); ++m)
    for (const auto& g : groups) {
      ChartSpec c{.title = fmt::format("{}{}",
                                       s.metrics[m] == std::string(kPrimaryMetric)
                                           ? "Average cumulative reward per rollout"
                                           : "Mean return of the episodes ended in the rollout",
                                       g.empty() ? "" : " - " + g),
                  .x_label = "rollout (2048 samples)",
                  .y_label = s.metrics[m],
                  .width = 640,
                  .height = 340};
      for (const auto& v : s.variants) {
        if (v.group != g) continue;
        std::vector<Series> runs;
        for (size_t k = 0; k < v.seeds.size(); ++k)
          runs.push_back({fmt::format("seed {}", v.seeds[k]), v.x[k], v.y[m][k], ""});
        if (runs.empty()) continue;
        c.bands.push_back(bootstrap_band(runs));
        c.band_labels.push_back(fmt::format("{} ({} seeds)", v.label, runs.size()));
      }
      body += svg_line_chart(c);
    }
  body +=
      "</div><p>Lines: the mean over seeds; bands: the 95% percentile bootstrap of the mean "
      "(seeds resampled with replacement, 1000 resamples, fixed seed). The primary metric "
      "is <code>rollout/ep_rew_mean</code> (SB3's mean return of the last 100 episodes, "
      "what SB3 logs per rollout); <code>mean_return</code> is the mean of the episodes "
      "that ended in each rollout.</p>";
  rep.add_section("Learning curves", body);

  std::string t =
      "<table><tr><th>variant</th><th>metric</th><th>seeds</th><th>rollouts</th><th>max of the "
      "mean curve [95% CI]</th><th>at rollout</th><th>max vs the group's first "
      "variant</th><th>final "
      "[95% CI]</th><th>goal rate, empty goal: mean (min-max)</th><th>goal rate vs tracker "
      "keeper: mean (min-max)</th></tr>";
  auto rate_cell = [](const std::vector<double>& v) {
    if (v.empty()) return std::string("-");
    double sum = 0, lo = v[0], hi = v[0];
    for (double x : v) sum += x, lo = std::min(lo, x), hi = std::max(hi, x);
    return fmt::format("{} ({} - {})", pct(sum / double(v.size())), pct(lo), pct(hi));
  };
  for (const auto& v : s.variants)
    for (size_t m = 0; m < v.metrics.size(); ++m) {
      const auto& ms = v.metrics[m];
      const double rel = s.max_vs_group_first_pct(size_t(&v - s.variants.data()), m);
      t += fmt::format(
          "<tr><td style=\"text-align:left\">{}</td><td style=\"text-align:left\">{}</td><td>{}</"
          "td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
          html_escape(v.label), html_escape(ms.metric), v.seeds.size(), ms.rollouts,
          interval_cell(ms.max), ms.max_rollout,
          std::isfinite(rel) ? fmt::format("{:+.1f}%", rel) : "-", interval_cell(ms.final),
          rate_cell(v.goal_rate_empty), rate_cell(v.goal_rate_tracker));
    }
  t += "</table><p>Goal rates: the final agent of each seed, deterministic actions, from its "
       "eval.json. The same numbers are in summary.json and summary.csv.</p>";
  rep.add_section("Summary", t);
  if (imp) rep.add_section("Importance scores (Fig. 4)", importance_section(*imp));
  return rep.html();
}

std::string write_experiment_report(const std::string& dir, const ExperimentSummary& summary,
                                    const ImportanceSummary* importance) {
  const std::string path = (std::filesystem::path(dir) / "report.html").string();
  write_text_atomic(path, build_experiment_report(summary, importance));
  return path;
}

}  // namespace foos
