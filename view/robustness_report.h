// report.html of foos robustness: the rate against each parameter with its 95 % interval
// and the range the agent was trained on, and the pairs as heat maps (docs/sim-to-real.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace foos {

// The page of run_robustness's JSON (rl/sim2real/robustness.h).
std::string robustness_report_html(const nlohmann::json& map);

}  // namespace foos
