// Replays of a training run's current policy (foos train --record-every).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "rl/files/checkpoint.h"
#include "rl/train/trainer.h"
#include "view/replay.h"

namespace foos {

// One episode in each of `envs` environments of the trainer's current policy, played
// deterministically (the mode of every action) against the run's opponent (`opponent_ckpt`:
// its checkpoint when the opponent is a frozen agent). It plays in its own small batch with
// the trainer's engine config and a copy of the agent (frozen normaliser, own random
// stream), so the training batch, its random streams and its statistics are never touched:
// a run is bit-identical with or without recording. The batch seed is the same for every
// rollout, so successive replays start from the same ball positions.
Replay record_rollout(const Trainer& trainer, const std::optional<AgentCheckpoint>& opponent_ckpt,
                      int64_t rollout, int envs);

// record_rollout saved as DIR/replays/rollout-<N>.foosreplay (atomically); returns the path.
std::string save_rollout_replay(const Trainer& trainer,
                                const std::optional<AgentCheckpoint>& opponent_ckpt,
                                const std::string& dir, int64_t rollout, int envs);

}  // namespace foos
