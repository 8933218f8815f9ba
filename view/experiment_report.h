// The report of a foos experiment folder (docs/experiments.md): DIR/report.html with the
// paper's figure (the mean curve of every variant over its seeds with a percentile bootstrap
// 95 % band, one chart per group of variants and metric) and the summary table.
#pragma once

#include <string>

#include "rl/experiments/experiment.h"

namespace foos {

// `importance` (obs-importance): adds Fig. 4, the bar chart of the channels' importance
// scores with every agent's score, and its table.
std::string build_experiment_report(const ExperimentSummary& summary,
                                    const ImportanceSummary* importance = nullptr);
// Writes DIR/report.html atomically and returns its path.
std::string write_experiment_report(const std::string& dir, const ExperimentSummary& summary,
                                    const ImportanceSummary* importance = nullptr);

}  // namespace foos
