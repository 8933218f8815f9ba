// progress.csv: one row per rollout of a learner (foos train, and each agent of a league),
// the columns documented in docs/training.md.
#pragma once

#include <string>

#include "rl/train/trainer.h"

namespace foos {

extern const char* const kProgressCsvHeader;  // with its newline
// One row (with its newline) of `role`'s learner: episode statistics from raw rewards.
std::string progress_csv_row(const RolloutReport& r, Role role);

}  // namespace foos
