// Periodic checkpoints of a training run (foos train --checkpoint-every) and its best one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rl/files/checkpoint_io.h"

namespace foos {

// Periodic checkpoints of one training run in one folder: DIR/ckpt-<rollouts>.ckpt (rollouts
// zero-padded to 9 digits so names sort by age), keeping the newest `keep_last`, plus
// DIR/best.ckpt, a copy of the checkpoint with the highest score so far; the best score is
// kept in DIR/best.json so it survives a resume.
class CheckpointRotation {
 public:
  // Creates `dir` when missing, removes temporary files left by a killed writer (one
  // training run per folder) and the oldest periodic checkpoints beyond keep_last (a kill
  // between a save and its pruning leaves one extra).
  CheckpointRotation(std::string dir, int keep_last);

  // Saves the checkpoint, deletes the oldest ones beyond keep_last, and replaces best.ckpt
  // when `score` is given and is higher than every earlier score. Returns the path written.
  std::string save(const AgentCheckpoint& ckpt, std::optional<double> score = std::nullopt);

  // The periodic checkpoints in the folder, oldest first.
  std::vector<std::string> list() const { return periodic_checkpoints(dir_); }
  // The same for any folder, read only (no rotation is created there).
  static std::vector<std::string> periodic_checkpoints(const std::string& dir);
  // The newest periodic checkpoint (what --resume DIR continues from), if any.
  std::optional<std::string> latest() const;
  std::string best_path() const;
  std::optional<double> best_score() const { return best_score_; }

  static std::string file_name(int64_t rollouts);  // "ckpt-000000123.ckpt"

 private:
  std::string dir_;
  int keep_last_;
  std::optional<double> best_score_;

  void prune(const std::string& keep);  // delete the oldest beyond keep_last_, never `keep`
};

// The checkpoints a training run's folder holds, those that exist: DIR/agent.ckpt (the final
// one) and the newest of DIR/checkpoints/ckpt-*.ckpt (read only).
std::vector<std::string> run_checkpoints(const std::string& run_dir);

}  // namespace foos
