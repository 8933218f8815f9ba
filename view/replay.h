// Replays: a few environments of a BatchEnv recorded step by step (schemas/replay.fbs).
//
// Recording copies EnvSnapshot of the chosen environments after reset and after every
// step: a few hundred bytes per environment and step, independent of the batch size, so
// the batch itself is not slowed down. A replay carries the config JSON it was simulated
// with; rendering and re-simulation use that description, never the current defaults.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/env.h"
#include "engine/table.h"
#include "rl/agents/play.h"

namespace foos {

struct ReplayTrack {
  int env = 0;                     // environment index in the recorded batch
  std::vector<EnvSnapshot> steps;  // steps[0]: state when recording began (after reset)
  // final[k] = 1: steps[k] is the terminal state of an episode (StepOutputs::final_snapshots),
  // shown before the auto-reset state steps[k + 1] that the same engine step produced.
  std::vector<uint8_t> final;
  bool is_final(size_t k) const { return k < final.size() && final[k]; }
};

struct Replay {
  std::string config_json;     // effective EnvConfig (config_to_json)
  uint64_t seed = 0;           // BatchEnv seed
  int num_envs = 0;            // batch size of the recorded run
  uint64_t policy_seed = 0;    // seed the policies were given
  std::string striker_policy;  // scripted policy name or checkpoint path
  std::string goalkeeper_policy;
  std::string created_by;
  std::vector<ReplayTrack> tracks;

  // The config the replay was recorded with (parse_config of config_json).
  EnvConfig config() const;
  size_t total_steps() const;
};

class ReplayError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Serialises to a FlatBuffers buffer (file identifier "FRPL", version 1).
std::vector<uint8_t> serialize_replay(const Replay& r);
// Verifier first, then identifier and version; `source` names the file in errors.
Replay parse_replay(const uint8_t* data, size_t size, const std::string& source);
// Atomic write through rl/files/file_io.h write_file_atomic (temporary file, fsync, rename).
void save_replay(const std::string& path, const Replay& r);
Replay load_replay(const std::string& path);

// Copies the snapshots of a few environments of a batch, after reset and after each step.
class ReplayRecorder {
 public:
  // envs: indices to record (each < env.num_envs()). episodes_per_env: stop recording an
  // environment once it has finished this many episodes (0 = record every step).
  ReplayRecorder(const BatchEnv& env, std::vector<int> envs, int episodes_per_env,
                 std::string striker_policy, std::string goalkeeper_policy,
                 uint64_t policy_seed = 0);
  // Call right after reset() and after every step(). final_snapshots: the step's
  // StepOutputs::final_snapshots buffer ([E], may be null), so that the terminal state of
  // every ended episode is kept too.
  void record(const BatchEnv& env, const EnvSnapshot* final_snapshots = nullptr);
  // True once every recorded environment has finished its episodes.
  bool done() const;
  const Replay& replay() const { return replay_; }
  Replay take() { return std::move(replay_); }

 private:
  Replay replay_;
  std::vector<int> finished_;  // episodes finished per track
  std::vector<bool> stopped_;
  int episodes_per_env_;
};

// Re-simulates a track from a fresh BatchEnv with the replay's config, seed and batch
// size, feeding the recorded commands (set_commands) to both rods. Returns the states the
// engine produced, one per recorded entry; equal to the recorded ones bit for bit when the
// engine is deterministic and the track was recorded from reset with final snapshots (the
// reset clears the commands, so without them the command of an episode's last step is lost).
std::vector<EnvSnapshot> resimulate_track(const Replay& r, size_t track, int threads = 1);

// True when two snapshots are bitwise equal (floats compared by bits, NaN-safe).
bool snapshots_bit_equal(const EnvSnapshot& a, const EnvSnapshot& b);

// foos play --record FILE: the play with environments [0, record_envs) recorded (the
// policies' names and the seed with them) and saved to `path`. record_envs must be in
// 1..opt.envs (std::invalid_argument otherwise).
struct RecordedPlay {
  PlayResult result;
  Replay replay;
};
RecordedPlay run_recorded_play(const PlayOptions& opt, const std::string& path, int record_envs);

}  // namespace foos
