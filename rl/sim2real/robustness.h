// The robustness map of an agent (foos robustness): its goal rate (a striker) or conceded
// rate (a goalkeeper) against one opponent while the table's randomisable parameters and
// the sensors move over and beyond the ranges it was trained on, one at a time and in
// pairs. Every setting is a fixed table: the nominal one with the swept parameters at their
// values, played for a fixed number of episodes (one per environment, so long episodes
// weigh what they should) with deterministic actions. docs/sim-to-real.md.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/table.h"

namespace foos {

struct RobustnessOptions {
  // checkpoint file, or a scripted policy or mixture (then `role` names its rod): the map of
  // a fixed policy says what the table's physics alone does to the rate
  std::string agent;
  std::string role;                  // striker or goalkeeper, for a scripted agent only
  std::string opponent = "tracker";  // the other rod: scripted, mixture or checkpoint
  // the table and its ranges (randomize, sensors); "" = the one stored in the agent
  std::string config;
  long episodes = 500;              // per setting
  int points = 9;                   // values per parameter, one at a time
  int grid = 5;                     // values per axis of a pair
  std::string pairs = "auto";       // auto (the 4 most sensitive), all, none, or a:b,c:d
  std::vector<std::string> params;  // the parameters swept; empty = all
  uint64_t seed = 1;
  int threads = 0;
  // the share of the nominal rate every setting inside the ranges should keep; each setting
  // is judged on the 95 % interval of its paired ratio (rl/agents/stats.h)
  double target = 0.9;
};

// One swept parameter: a table parameter (randomize.NAME) or a sensor (sensors.NAME).
struct RobustnessAxis {
  std::string name;  // "field_friction", "observation_latency", ...
  bool sensor = false;
  int index = 0;            // RandomParam, or the sensor's position in sensor_axis_names()
  double nominal = 0;       // the table's value; 0 for a sensor (perfect)
  DrawRange range;          // the range the config randomises it over, else its default range
  bool randomized = false;  // the config randomises it
  bool integers = false;
  double lo = 0, hi = 0;  // the key's own limits
  // n values from range.lo - span / 2 to range.hi + span / 2 inside [lo, hi] (span =
  // range.hi - range.lo, or a fifth of the nominal value for a range of one point); whole
  // numbers for a latency, each once
  std::vector<double> values(int n) const;
  // compared as the float the table stores: a value computed in double at an end of the
  // range (0.55) lies a few ulps of a float from the end as stored (0.550000012)
  bool inside(double v) const { return float(v) >= range.lo && float(v) <= range.hi; }
};
const std::vector<std::string>& sensor_axis_names();
// Every axis of `cfg` (its ranges, or the defaults: RandomizeDesc::real_table,
// SensorDesc::camera), or those named; throws std::invalid_argument for an unknown name.
std::vector<RobustnessAxis> robustness_axes(const EnvConfig& cfg,
                                            const std::vector<std::string>& names);
// `cfg` with the axis at v, fixed in every episode.
void set_axis(EnvConfig& cfg, const RobustnessAxis& a, double v);

using RobustnessProgress = std::function<void(long done, long total)>;
// The whole map as JSON (docs/sim-to-real.md, "foos robustness"). Throws
// std::invalid_argument or CheckpointError naming the option and the fix.
nlohmann::json run_robustness(const RobustnessOptions& opt,
                              const RobustnessProgress& progress = {});

}  // namespace foos
