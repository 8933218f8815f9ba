// The report of a foos experiment folder (view/experiment_report.h).
#include "view/experiment_report.h"

#include <fmt/core.h>

#include <cmath>
#include <filesystem>

#include "rl/file_io.h"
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

}  // namespace

std::string build_experiment_report(const ExperimentSummary& s) {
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
      ChartSpec c;
      c.title = fmt::format("{}{}",
                            s.metrics[m] == std::string(kPrimaryMetric)
                                ? "Average cumulative reward per rollout"
                                : "Mean return of the episodes ended in the rollout",
                            g.empty() ? "" : " - " + g);
      c.x_label = "rollout (2048 samples)";
      c.y_label = s.metrics[m];
      c.width = 640;
      c.height = 340;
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
  return rep.html();
}

std::string write_experiment_report(const std::string& dir, const ExperimentSummary& summary) {
  const std::string path = (std::filesystem::path(dir) / "report.html").string();
  write_text_atomic(path, build_experiment_report(summary));
  return path;
}

}  // namespace foos
