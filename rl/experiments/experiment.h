// The paper's experiments (sections 4.3 and 4.4, Figs. 3 and 6-8) as sets of ordinary
// `foos train` runs: the definitions, the plan of an experiment folder (what runs it holds,
// which are finished, which to resume), and the summary statistics over seeds
// (docs/experiments.md). The scheduling of the runs as child processes and the report live
// in cli/cmd_experiment.cpp and view/experiment_report.h.
//
// Layout of an experiment folder DIR:
//   DIR/experiment.json                 name, budget, samples, seeds, eval episodes
//   DIR/<variant>/train-config.json     the variant's training config (foos train --config)
//   DIR/<variant>/table-config.json     the variant's table config, where channels differ
//   DIR/<variant>/seed-<s>/             an ordinary foos train run (config.json, progress.csv,
//                                       agent.ckpt, eval.json, train.log ...)
//   DIR/summary.json, DIR/summary.csv   per variant and metric: maxima, finals, goal rates
//   DIR/report.html                     the figures and the summary table
//   DIR/importance.json, .csv           obs-importance: the dropout permutation test (Fig. 4)
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "rl/config/train_config.h"

namespace foos {

// Bad input: an unknown experiment, a folder holding another experiment, a bad budget.
class ExperimentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ExperimentVariant {
  std::string name;                   // folder name under DIR
  std::string label;                  // legend label
  std::string group;                  // variants of one group share a chart (Fig. 7 vs 8)
  std::vector<std::string> channels;  // observation channels; empty: the default table
  // training-config keys over the paper preset (docs/training.md), as in a --config file
  nlohmann::json train = nlohmann::json::object();
};

struct ExperimentDef {
  std::string name, figures, description;
  int64_t paper_rollouts = 0;  // the paper's training length, rollouts of 2048
  // the variants; obs-drop-worst: a template, plan_variants() builds them from the plan
  std::vector<ExperimentVariant> variants;
  bool importance_test = false;  // obs-importance: the permutation test after training
  bool drop_worst = false;       // obs-drop-worst: needs --importance (a finished obs-importance)
};

inline constexpr int64_t kQuickRollouts = 20;

// The implemented experiments, in documentation order.
const std::vector<ExperimentDef>& experiments();
// A file of an experiment folder, whole; throws ExperimentError naming it.
std::string read_experiment_file(const std::string& path);
// Throws ExperimentError listing the available experiments.
const ExperimentDef& find_experiment(const std::string& name);

// What an experiment folder holds; DIR/experiment.json.
struct ExperimentPlan {
  std::string experiment, budget;  // budget: quick | paper | custom (--samples)
  int64_t samples = 0;             // per run
  std::vector<uint64_t> seeds;
  int eval_episodes = 0;
  // each finished run holds report.html (a foos built with the view writes one; not in
  // experiment.json: the same folder is finished by a foos without it)
  bool report = false;
  // obs-drop-worst: the channel removed (the worst of the obs-importance result) and where
  // that result came from (--importance); both in experiment.json only for obs-drop-worst
  std::string drop_channel, importance;
  nlohmann::json to_json() const;
};

// The variants of an experiment for a plan: def.variants, except for obs-drop-worst: the
// full space (`full`) and the space without plan.drop_channel (`without-<channel>`).
std::vector<ExperimentVariant> plan_variants(const ExperimentDef& def, const ExperimentPlan& plan);

// Samples per run of `budget` (quick | paper), or `samples_override` when > 0.
int64_t budget_samples(const ExperimentDef& def, const std::string& budget,
                       int64_t samples_override);

// The training config of one variant (the paper preset with the variant's changes), run for
// `samples`; `table_path` is the variant's table config ("" for the default table).
TrainConfig variant_config(const ExperimentVariant& v, int64_t samples,
                           const std::string& table_path);
// The table config JSON of a variant with its own channels; "" when it uses the default.
std::string variant_table_json(const ExperimentVariant& v);

// One run of an experiment and what is left to do for it.
struct ExperimentRun {
  std::string variant;
  uint64_t seed = 0;
  std::string dir;     // DIR/<variant>/seed-<s>
  std::string config;  // DIR/<variant>/train-config.json
  // the same relative to DIR, the working folder of the run's foos train on every rank
  std::string rel_dir, rel_config;
  enum class State { fresh, resume, evaluate, done } state = State::fresh;
  int64_t samples_done = 0;  // in its newest checkpoint
};

// Creates DIR (or checks that DIR/experiment.json holds the same plan: throws
// ExperimentError naming DIR and the first differing key), writes the variants' configs and
// returns every run with its state: done (agent.ckpt holds the budget, eval.json and
// report.html are there when the plan wants them), evaluate (only those missing: foos train
// --eval-only writes both), resume (a checkpoint short of the budget) or
// fresh.
std::vector<ExperimentRun> prepare_experiment(const std::string& dir, const ExperimentPlan& plan);
// The state of one run folder for a budget of `samples` (the same rules).
ExperimentRun::State run_state(const std::string& run_dir, const ExperimentPlan& plan,
                               int64_t* samples_done);

// ---- statistics over seeds ---------------------------------------------------------------

struct Interval {
  double value = 0, lo = 0, hi = 0;  // statistic of all seeds; percentile bootstrap 95 %
};

// The statistic `stat` of the mean curve over `curves` (one per seed; truncated to the
// shortest; entries where a seed is not finite are NaN in the mean curve), with a percentile
// bootstrap 95 % interval: resample the seeds with replacement `resamples` times
// (mt19937_64 from `seed`, so the same curves give the same interval).
Interval bootstrap_curve_statistic(const std::vector<std::vector<double>>& curves,
                                   const std::function<double(const std::vector<double>&)>& stat,
                                   int resamples = 1000, uint64_t seed = 1);
// The mean of per-seed values with its bootstrap interval (a curve of length one).
Interval bootstrap_mean(const std::vector<double>& values, int resamples = 1000, uint64_t seed = 1);
// Mean over curves at each index (NaN where a curve is not finite), truncated to the shortest.
std::vector<double> mean_curve(const std::vector<std::vector<double>>& curves);
// Largest finite value and its index (NaN, -1 when there is none); last finite value.
double max_finite(const std::vector<double>& v, int64_t* index = nullptr);
double last_finite(const std::vector<double>& v);

// The curves the summary and the figures use: progress.csv columns.
inline const char* const kPrimaryMetric = "rollout/ep_rew_mean";
inline const char* const kSecondaryMetric = "mean_return";

struct VariantMetricSummary {
  std::string metric;
  int64_t rollouts = 0;  // length of the mean curve (shortest seed)
  Interval max, final;
  int64_t max_rollout = 0;  // 1-based rollout of the mean curve's maximum
};

struct VariantSummary {
  std::string variant, label, group;
  std::vector<uint64_t> seeds;                      // with a progress.csv
  std::vector<std::vector<double>> x;               // per seed: rollout number (1-based)
  std::vector<std::vector<std::vector<double>>> y;  // per metric, per seed: the curve
  std::vector<VariantMetricSummary> metrics;        // kPrimaryMetric, kSecondaryMetric
  // deterministic final agents from eval.json, per seed with one: vs the empty goal and vs
  // the tracker goalkeeper
  std::vector<double> goal_rate_empty, goal_rate_tracker;
};

struct ExperimentSummary {
  ExperimentPlan plan;
  std::string description, figures;
  std::vector<std::string> metrics;  // kPrimaryMetric, kSecondaryMetric
  std::vector<VariantSummary> variants;
  nlohmann::json to_json() const;
  std::string to_csv() const;
  // 100 (max / max of the first variant of the same group - 1) of metric m (the paper's
  // "+5.3 %"); NaN unless that maximum is positive.
  double max_vs_group_first_pct(size_t variant, size_t m) const;
};

// Reads every run's progress.csv and eval.json and computes the statistics.
ExperimentSummary summarize_experiment(const std::string& dir, const ExperimentPlan& plan);
// Columns of a numeric CSV with a header (progress.csv); NaN for empty or non-numeric cells.
// Throws ExperimentError naming the file and the missing column.
std::vector<std::vector<double>> read_csv_columns(const std::string& path,
                                                  const std::vector<std::string>& columns);
// Loads DIR/experiment.json (throws ExperimentError naming the file when absent or bad).
ExperimentPlan load_plan(const std::string& dir);

// ---- obs-importance: the dropout permutation test (rl/experiments/importance.h)
// ----------------------

struct ImportanceEntry {
  std::string name;                           // channel, or channel[i] for one dimension
  std::string level;                          // "channel" or "dimension"
  std::vector<double> per_agent;              // score per seed (perturbed - baseline)
  std::vector<double> perturbed;              // perturbed mean return per seed
  double mean = 0, min = 0, max = 0, sd = 0;  // over agents (sd: sample standard deviation)
  Interval ci;                                // bootstrap 95 % of the mean over agents
};

struct ImportanceSummary {
  ExperimentPlan plan;
  std::string variant;  // the trained variant the agents come from
  int episodes = 0;     // per agent and perturbation
  std::vector<uint64_t> seeds;
  std::vector<double> baseline;          // per seed
  std::vector<ImportanceEntry> entries;  // the channels, then the dimensions
  std::string worst_channel;             // highest mean channel score: the least important
  nlohmann::json to_json() const;
  std::string to_csv() const;
};

// The permutation test over every seed's final agent of obs-importance in DIR: the
// histograms from DIR/<variant>/seed-<s>/obs_histograms.json (or, when that file is gone,
// the trainer state in agent.ckpt), `plan.eval_episodes` episodes per agent and perturbation.
// Throws ExperimentError naming the missing or bad file.
ImportanceSummary run_importance_test(const std::string& dir, const ExperimentPlan& plan,
                                      int threads);
// The worst channel of the obs-importance result in `importance_dir` (its importance.json);
// throws ExperimentError naming --importance, the file and the fix.
std::string worst_channel_of(const std::string& importance_dir,
                             const std::vector<std::string>& expected_channels);

}  // namespace foos
