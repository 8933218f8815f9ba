// Demonstrations: the striker's (observation, action, reward) steps along the sequences the
// open-loop search found (rl/search/planner.h), saved as a FlatBuffers .demos file
// (schemas/demonstrations.fbs) for behaviour cloning (rl/train/pretrain.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/env.h"
#include "rl/files/file_io.h"
#include "rl/search/planner.h"

namespace foos {

struct DemoEpisode {
  BallStart start{};           // the spawn its plan replays from (after a prefix: see below)
  std::vector<float> obs;      // [steps][obs_dim], raw (unnormalised)
  std::vector<int32_t> bins;   // [steps][2] (multi_discrete)
  std::vector<float> actions;  // [steps][2] (continuous)
  std::vector<float> rewards;  // [steps]
  uint8_t events = 0;          // of the last step
  int steps() const { return int(rewards.size()); }
};

struct Demonstrations {
  std::string role = "striker";
  std::vector<std::string> channels;
  int obs_dim = 0;
  ActionSpace action_space = ActionSpace::multi_discrete;
  int action_bins = 11;
  std::string table_config_json;
  std::string opponent = "none";
  std::string created_by;
  std::vector<DemoEpisode> episodes;
  int64_t total_steps() const;
};

// Replays every solved plan from its spawn in a batch of one environment (the engine does
// not depend on the batch size, so it follows the same trajectory) and records the
// striker's raw observation, action and reward at each step. A plan whose replay does not
// end in a goal at its step (an opponent that is not deterministic) is left out and counted
// in `not_reproduced`. A plan searched after a prefix (SpawnPlan::prefix_steps) keeps the
// steps from the prefix's end: its episode starts in the state the prefix reached, not at
// `start`; one whose prefix alone scored keeps nothing.
Demonstrations record_demonstrations(const EnvConfig& cfg, const std::vector<SpawnPlan>& plans,
                                     const OpponentFactory& opponent,
                                     const std::string& opponent_name,
                                     int* not_reproduced = nullptr);

// FlatBuffers file identifier "FDEM", schema version 1.
std::vector<uint8_t> serialize_demonstrations(const Demonstrations& d);
// Verifier, identifier and version first, then every size against obs_dim and the action
// space, and every value finite; throws FileError naming `source` and what is wrong.
Demonstrations parse_demonstrations(const uint8_t* data, size_t size, const std::string& source);
// Atomic (temporary file, then rename).
void save_demonstrations(const std::string& path, const Demonstrations& d);
Demonstrations load_demonstrations(const std::string& path);

}  // namespace foos
