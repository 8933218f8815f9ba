// Statistics over the seeds of an experiment and the summary of its permutation test
// (rl/experiments/experiment.h, docs/experiments.md).
#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "rl/agents/agent_checkpoint.h"
#include "rl/experiments/experiment.h"
#include "rl/experiments/importance.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/file_io.h"
#include "rl/nets/seeds.h"
#include "rl/train/obs_histogram.h"
#include "rl/train/trainer.h"

namespace foos {

namespace {

namespace fs = std::filesystem;

}  // namespace

// ---- statistics ----------------------------------------------------------------------------

std::vector<double> mean_curve(const std::vector<std::vector<double>>& curves) {
  if (curves.empty()) return {};
  size_t n = curves[0].size();
  for (const auto& c : curves) n = std::min(n, c.size());
  std::vector<double> m(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    for (const auto& c : curves) m[i] += c[i];
    m[i] = std::isfinite(m[i]) ? m[i] / double(curves.size()) : NAN;
  }
  return m;
}

double max_finite(const std::vector<double>& v, int64_t* index) {
  double best = NAN;
  int64_t at = -1;
  for (size_t i = 0; i < v.size(); ++i)
    if (std::isfinite(v[i]) && (at < 0 || v[i] > best)) best = v[i], at = int64_t(i);
  if (index) *index = at;
  return best;
}

double last_finite(const std::vector<double>& v) {
  for (size_t i = v.size(); i-- > 0;)
    if (std::isfinite(v[i])) return v[i];
  return NAN;
}

Interval bootstrap_curve_statistic(const std::vector<std::vector<double>>& curves,
                                   const std::function<double(const std::vector<double>&)>& stat,
                                   int resamples, uint64_t seed) {
  Interval r{NAN, NAN, NAN};
  if (curves.empty() || resamples < 1) return r;
  // every resample is truncated where the shortest of all the curves ends
  size_t n = curves[0].size();
  for (const auto& c : curves) n = std::min(n, c.size());
  std::vector<std::vector<double>> cut;
  for (const auto& c : curves) cut.emplace_back(c.begin(), c.begin() + std::ptrdiff_t(n));
  r.value = stat(mean_curve(cut));
  // mt19937_64 is specified bit for bit by the standard (distributions are not), as in
  // view/report.h's bootstrap_band.
  std::mt19937_64 rng(seed);
  std::vector<double> stats;
  stats.reserve(static_cast<size_t>(resamples));
  std::vector<std::vector<double>> pick(cut.size());
  for (int k = 0; k < resamples; ++k) {
    for (auto& p : pick) p = cut[size_t(rng() % cut.size())];
    const double s = stat(mean_curve(pick));
    if (std::isfinite(s)) stats.push_back(s);
  }
  if (stats.empty()) return r;
  std::sort(stats.begin(), stats.end());
  auto q = [&](double p) { return stats[size_t(std::floor(p * double(stats.size() - 1) + 0.5))]; };
  r.lo = q(0.025);
  r.hi = q(0.975);
  return r;
}

Interval bootstrap_mean(const std::vector<double>& values, int resamples, uint64_t seed) {
  std::vector<std::vector<double>> curves;
  for (double v : values) curves.push_back({v});
  return bootstrap_curve_statistic(
      curves, [](const std::vector<double>& m) { return m.empty() ? NAN : m[0]; }, resamples, seed);
}

std::vector<std::vector<double>> read_csv_columns(const std::string& path,
                                                  const std::vector<std::string>& columns) {
  std::ifstream f(path);
  if (!f) throw ExperimentError(fmt::format("{}: cannot be read", path));
  std::string line;
  std::vector<std::string> header;
  if (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) header.push_back(c);
  }
  std::vector<size_t> idx;
  for (const auto& c : columns) {
    const auto it = std::find(header.begin(), header.end(), c);
    if (it == header.end()) throw ExperimentError(fmt::format("{}: no column '{}'", path, c));
    idx.push_back(size_t(it - header.begin()));
  }
  std::vector<std::vector<double>> out(columns.size());
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    for (size_t k = 0; k < idx.size(); ++k) {
      double v = NAN;
      if (idx[k] < cells.size()) try {
          size_t used = 0;
          v = std::stod(cells[idx[k]], &used);
          if (used != cells[idx[k]].size()) v = NAN;
        } catch (const std::exception&) {
          v = NAN;
        }
      out[k].push_back(v);
    }
  }
  return out;
}

namespace {

double mean_of(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}
double min_of(const std::vector<double>& v) {
  return v.empty() ? NAN : *std::min_element(v.begin(), v.end());
}
double max_of(const std::vector<double>& v) {
  return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
}
std::string num(double v) {
  return std::isfinite(v) ? fmt::format("{:.6g}", v) : "nan";
}
nlohmann::json jnum(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}
std::string csv_cell(const std::string& s) {
  return s.find_first_of(",\"") == std::string::npos ? s : "\"" + s + "\"";  // labels: no quotes
}

// 100 (a / b - 1), for maxima compared with the first variant's; NaN unless b > 0.
double relative_pct(double a, double b) {
  return std::isfinite(a) && std::isfinite(b) && b > 0 ? 100.0 * (a / b - 1.0) : NAN;
}

}  // namespace

ExperimentSummary summarize_experiment(const std::string& dir, const ExperimentPlan& plan) {
  const ExperimentDef& def = find_experiment(plan.experiment);
  ExperimentSummary s;
  s.plan = plan;
  s.description = def.description;
  s.figures = def.figures;
  s.metrics = {kPrimaryMetric, kSecondaryMetric};
  for (const ExperimentVariant& v : plan_variants(def, plan)) {
    VariantSummary vs;
    vs.variant = v.name;
    vs.label = v.label;
    vs.group = v.group;
    vs.y.resize(s.metrics.size());
    for (uint64_t seed : plan.seeds) {
      const fs::path run = fs::path(dir) / v.name / fmt::format("seed-{}", seed);
      const fs::path csv = run / "progress.csv";
      if (!fs::exists(csv)) continue;
      const auto cols = read_csv_columns(csv.string(), s.metrics);
      vs.seeds.push_back(seed);
      std::vector<double> x;
      for (size_t i = 0; i < cols[0].size(); ++i) x.push_back(double(i + 1));
      vs.x.push_back(x);
      for (size_t m = 0; m < s.metrics.size(); ++m) vs.y[m].push_back(cols[m]);
      const fs::path ev = run / "eval.json";
      if (fs::exists(ev)) {
        try {
          const auto j = nlohmann::json::parse(read_experiment_file(ev.string()));
          if (j.contains("none"))
            vs.goal_rate_empty.push_back(
                j.at("none").at("agent_deterministic").at("goal_rate").get<double>());
          if (j.contains("tracker"))
            vs.goal_rate_tracker.push_back(
                j.at("tracker").at("agent_deterministic").at("goal_rate").get<double>());
        } catch (const nlohmann::json::exception& e) {
          throw ExperimentError(fmt::format("{}: {}", ev.string(), e.what()));
        }
      }
    }
    for (size_t m = 0; m < s.metrics.size(); ++m) {
      VariantMetricSummary ms;
      ms.metric = s.metrics[m];
      const auto mc = mean_curve(vs.y[m]);
      ms.rollouts = int64_t(mc.size());
      int64_t at = -1;
      max_finite(mc, &at);
      ms.max_rollout = at + 1;
      ms.max = bootstrap_curve_statistic(vs.y[m], [](const auto& c) { return max_finite(c); });
      ms.final = bootstrap_curve_statistic(vs.y[m], [](const auto& c) { return last_finite(c); });
      vs.metrics.push_back(ms);
    }
    s.variants.push_back(std::move(vs));
  }
  return s;
}

double ExperimentSummary::max_vs_group_first_pct(size_t variant, size_t m) const {
  for (const VariantSummary& f : variants)
    if (f.group == variants[variant].group)
      return relative_pct(variants[variant].metrics[m].max.value, f.metrics[m].max.value);
  return NAN;
}

nlohmann::json ExperimentSummary::to_json() const {
  nlohmann::json j = plan.to_json();
  j["figures"] = figures;
  j["description"] = description;
  j["bootstrap"] = {{"resamples", 1000}, {"seed", 1}, {"level", 0.95}, {"over", "seeds"}};
  j["metrics"] = metrics;
  j["variants"] = nlohmann::json::array();
  auto interval = [](const Interval& i) {
    return nlohmann::json{{"mean", jnum(i.value)}, {"lo", jnum(i.lo)}, {"hi", jnum(i.hi)}};
  };
  auto rates = [](const std::vector<double>& v) {
    const Interval b = bootstrap_mean(v);
    return nlohmann::json{{"mean", jnum(mean_of(v))}, {"lo", jnum(b.lo)},       {"hi", jnum(b.hi)},
                          {"min", jnum(min_of(v))},   {"max", jnum(max_of(v))}, {"per_seed", v}};
  };
  for (const VariantSummary& v : variants) {
    nlohmann::json jv = {
        {"variant", v.variant}, {"label", v.label}, {"group", v.group}, {"seeds", v.seeds}};
    for (size_t m = 0; m < v.metrics.size(); ++m) {
      const auto& ms = v.metrics[m];
      nlohmann::json jm = {{"rollouts", ms.rollouts},
                           {"max", interval(ms.max)},
                           {"max_rollout", ms.max_rollout},
                           {"final", interval(ms.final)}};
      jm["max"]["vs_group_first_pct"] =
          jnum(max_vs_group_first_pct(size_t(&v - variants.data()), m));
      jv["metrics"][ms.metric] = jm;
    }
    jv["goal_rate_deterministic"] = {{"empty_goal", rates(v.goal_rate_empty)},
                                     {"tracker_goalkeeper", rates(v.goal_rate_tracker)}};
    j["variants"].push_back(jv);
  }
  return j;
}

std::string ExperimentSummary::to_csv() const {
  std::string out =
      "experiment,budget,samples,variant,label,group,metric,seeds,rollouts,max_mean,max_lo,max_"
      "hi,max_rollout,max_vs_group_first_pct,final_mean,final_lo,final_hi,goal_rate_empty_mean,"
      "goal_"
      "rate_empty_min,goal_rate_empty_max,goal_rate_tracker_mean,goal_rate_tracker_min,goal_"
      "rate_tracker_max\n";
  for (const VariantSummary& v : variants)
    for (size_t m = 0; m < v.metrics.size(); ++m) {
      const auto& ms = v.metrics[m];
      out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                         plan.experiment, plan.budget, plan.samples, v.variant, csv_cell(v.label),
                         csv_cell(v.group), ms.metric, v.seeds.size(), ms.rollouts,
                         num(ms.max.value), num(ms.max.lo), num(ms.max.hi), ms.max_rollout,
                         num(max_vs_group_first_pct(size_t(&v - variants.data()), m)),
                         num(ms.final.value), num(ms.final.lo), num(ms.final.hi),
                         num(mean_of(v.goal_rate_empty)), num(min_of(v.goal_rate_empty)),
                         num(max_of(v.goal_rate_empty)), num(mean_of(v.goal_rate_tracker)),
                         num(min_of(v.goal_rate_tracker)), num(max_of(v.goal_rate_tracker)));
    }
  return out;
}

// ---- obs-importance -------------------------------------------------------------------------

namespace {

double sd_of(const std::vector<double>& v) {
  if (v.size() < 2) return NAN;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

// The histograms of one run: its obs_histograms.json, or the trainer state of its agent.ckpt.
ObsHistograms load_run_histograms(const fs::path& run) {
  const fs::path file = run / "obs_histograms.json", ckpt = run / "agent.ckpt";
  try {
    if (fs::exists(file))
      return ObsHistograms::from_json(nlohmann::json::parse(read_experiment_file(file.string())),
                                      file.string());
    if (fs::exists(ckpt)) {
      const AgentCheckpoint k = load_agent_checkpoint(ckpt.string());
      if (!k.trainer_state_json.empty()) {
        const auto j = nlohmann::json::parse(k.trainer_state_json);
        if (j.contains("obs_histograms"))
          return ObsHistograms::from_json(j.at("obs_histograms"), ckpt.string() + " trainer state");
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw ExperimentError(fmt::format("{}: {}", file.string(), e.what()));
  } catch (const std::invalid_argument& e) {
    throw ExperimentError(e.what());
  }
  throw ExperimentError(fmt::format(
      "{}: no obs_histograms.json and no histograms in agent.ckpt (the run was trained without "
      "record_obs_histograms); delete {} and re-run the command to retrain it",
      run.string(), run.string()));
}

}  // namespace

ImportanceSummary run_importance_test(const std::string& dir, const ExperimentPlan& plan,
                                      int threads) {
  const ExperimentDef& def = find_experiment(plan.experiment);
  if (!def.importance_test)
    throw ExperimentError(fmt::format("experiment {} has no permutation test", def.name));
  if (plan.eval_episodes < 1)
    throw ExperimentError(
        "obs-importance: --eval-episodes must be >= 1 (the episodes of the permutation test per "
        "agent and perturbation; the paper's 100)");
  const ExperimentVariant& v = def.variants.at(0);
  ImportanceSummary s;
  s.plan = plan;
  s.variant = v.name;
  s.episodes = plan.eval_episodes;
  s.seeds = plan.seeds;
  std::vector<AgentImportance> per;
  for (uint64_t seed : plan.seeds) {
    const fs::path run = fs::path(dir) / v.name / fmt::format("seed-{}", seed);
    const std::string ck = (run / "agent.ckpt").string();
    if (!fs::exists(ck))
      throw ExperimentError(
          fmt::format("{}: missing (the run did not finish); re-run the command", ck));
    const ObsHistograms hist = load_run_histograms(run);
    const AgentCheckpoint k = load_agent_checkpoint(ck);
    TrainConfig cfg;
    try {
      cfg = parse_train_config(k.train_config_json, ck + " train config", TrainConfig{});
    } catch (const TrainConfigError& e) {
      throw ExperimentError(e.what());
    }
    // a relative table path is relative to DIR, the runs' working folder
    if (!cfg.table.empty() && fs::path(cfg.table).is_relative())
      cfg.table = (fs::path(dir) / cfg.table).string();
    const Agent agent = from_checkpoint(k, ck);
    ImportanceOptions o;
    o.episodes = plan.eval_episodes;
    o.seed = derive_seed(seed, SeedUse::importance_batch);
    o.threads = threads;
    try {
      per.push_back(
          permutation_importance(make_env_config(cfg), resolve_setup(cfg).role, agent, hist, o));
    } catch (const std::invalid_argument& e) {
      throw ExperimentError(fmt::format("{}: {}", run.string(), e.what()));
    }
    s.baseline.push_back(per.back().baseline);
  }
  auto collect = [&](const std::vector<PerturbationScore>& (*pick)(const AgentImportance&),
                     const char* level) {
    if (per.empty()) return;
    for (size_t c = 0; c < pick(per[0]).size(); ++c) {
      ImportanceEntry e;
      e.name = pick(per[0])[c].name;
      e.level = level;
      for (const auto& a : per) {
        e.per_agent.push_back(pick(a)[c].score);
        e.perturbed.push_back(pick(a)[c].perturbed);
      }
      e.mean = mean_of(e.per_agent);
      e.min = min_of(e.per_agent);
      e.max = max_of(e.per_agent);
      e.sd = sd_of(e.per_agent);
      e.ci = bootstrap_mean(e.per_agent);
      s.entries.push_back(e);
    }
  };
  collect(
      [](const AgentImportance& a) -> const std::vector<PerturbationScore>& { return a.channels; },
      "channel");
  collect(
      [](const AgentImportance& a) -> const std::vector<PerturbationScore>& {
        return a.dimensions;
      },
      "dimension");
  double worst = -INFINITY;
  for (const auto& e : s.entries)
    if (e.level == "channel" && e.mean > worst) worst = e.mean, s.worst_channel = e.name;
  return s;
}

nlohmann::json ImportanceSummary::to_json() const {
  nlohmann::json j = plan.to_json();
  j["format"] = "foos-importance-1";
  j["variant"] = variant;
  j["score"] =
      "perturbed mean return - unperturbed mean return (per agent; negative: the agent "
      "uses the channel)";
  j["episodes_per_perturbation"] = episodes;
  j["bootstrap"] = {{"resamples", 1000}, {"seed", 1}, {"level", 0.95}, {"over", "agents"}};
  j["baseline"] = {{"mean", jnum(mean_of(baseline))}, {"per_agent", baseline}};
  j["worst_channel"] = worst_channel;
  for (const char* level : {"channel", "dimension"}) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& e : entries)
      if (e.level == level)
        a.push_back({{"name", e.name},
                     {"mean", jnum(e.mean)},
                     {"lo", jnum(e.ci.lo)},
                     {"hi", jnum(e.ci.hi)},
                     {"sd", jnum(e.sd)},
                     {"min", jnum(e.min)},
                     {"max", jnum(e.max)},
                     {"per_agent", e.per_agent},
                     {"perturbed_return", e.perturbed}});
    j[std::string(level) + "s"] = a;
  }
  return j;
}

std::string ImportanceSummary::to_csv() const {
  std::string out =
      "experiment,budget,samples,episodes,level,name,agents,score_mean,score_lo,score_hi,score_sd,"
      "score_min,score_max,baseline_mean,perturbed_mean,per_agent\n";
  for (const auto& e : entries) {
    std::string pa;
    for (size_t i = 0; i < e.per_agent.size(); ++i) pa += (i ? " " : "") + num(e.per_agent[i]);
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", plan.experiment,
                       plan.budget, plan.samples, episodes, e.level, e.name, e.per_agent.size(),
                       num(e.mean), num(e.ci.lo), num(e.ci.hi), num(e.sd), num(e.min), num(e.max),
                       num(mean_of(baseline)), num(mean_of(e.perturbed)), pa);
  }
  return out;
}

std::string worst_channel_of(const std::string& importance_dir,
                             const std::vector<std::string>& expected_channels) {
  if (importance_dir.empty())
    throw ExperimentError(
        "obs-drop-worst needs --importance DIR: the folder of a finished foos experiment "
        "obs-importance (its importance.json names the channel to drop)");
  const std::string path = (fs::path(importance_dir) / "importance.json").string();
  if (!fs::exists(path))
    throw ExperimentError(fmt::format(
        "--importance {}: no {} (run foos experiment obs-importance --out {} to the end first)",
        importance_dir, path, importance_dir));
  std::string worst;
  try {
    const auto j = nlohmann::json::parse(read_experiment_file(path));
    if (j.value("format", "") != "foos-importance-1" ||
        j.value("experiment", "") != "obs-importance")
      throw ExperimentError(fmt::format(
          "--importance {}: {} is not an obs-importance result (format foos-importance-1)",
          importance_dir, path));
    worst = j.at("worst_channel").get<std::string>();
    std::vector<std::string> names;
    for (const auto& c : j.at("channels")) names.push_back(c.at("name").get<std::string>());
    if (names != expected_channels)
      throw ExperimentError(fmt::format(
          "--importance {}: {} scores the channels {}, obs-drop-worst needs {}", importance_dir,
          path, fmt::join(names, ", "), fmt::join(expected_channels, ", ")));
  } catch (const nlohmann::json::exception& e) {
    throw ExperimentError(fmt::format("--importance {}: {}: {}", importance_dir, path, e.what()));
  }
  if (std::find(expected_channels.begin(), expected_channels.end(), worst) ==
      expected_channels.end())
    throw ExperimentError(fmt::format("--importance {}: {}: worst_channel '{}' is not one of {}",
                                      importance_dir, path, worst,
                                      fmt::join(expected_channels, ", ")));
  return worst;
}

}  // namespace foos
