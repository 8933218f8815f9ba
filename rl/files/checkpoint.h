// A trained agent as plain data: what an agent checkpoint file holds (schemas/checkpoint.fbs).
// The PPO side converts its objects to and from this struct; rl/files/checkpoint_io.* reads and
// writes it as a FlatBuffers file (atomic write, verifier on load).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace foos {

struct Tensor {
  std::string name;            // e.g. "actor.0.weight"
  std::vector<int32_t> shape;  // row-major shape, e.g. {out, in}
  std::vector<float> data;     // prod(shape) values
};

struct NormalizerStats {
  std::vector<double> mean, var;  // per dimension (empty when the normaliser is off)
  double count = 0;
  bool enabled = false;
};

struct AgentCheckpoint {
  // identity
  std::string role;                   // "striker" or "goalkeeper"
  std::vector<std::string> channels;  // observation channel groups, in order
  int32_t obs_dim = 0;
  std::string action_space;          // "multi_discrete" or "continuous"
  std::vector<int32_t> action_nvec;  // {11, 11} for multi_discrete; {2} (dims) for continuous
  // networks (actor, critic; log_std for continuous) and optimiser
  std::vector<Tensor> params;          // every parameter, named
  std::vector<Tensor> adam_m, adam_v;  // same names and shapes as params
  int64_t adam_step = 0;
  // normalisers (VecNormalize): observations and (optionally) returns
  NormalizerStats obs_norm;
  NormalizerStats ret_norm;         // mean/var of size 1 when enabled
  std::vector<double> ret_running;  // per-environment discounted return accumulator
  // RNG and counters
  std::vector<uint64_t> rng_state;
  int64_t samples = 0, rollouts = 0, updates = 0;
  double wall_s = 0;
  // configs, as JSON text
  std::string train_config_json;
  std::string table_config_json;
  // the trainer's own state needed for a bit-identical resume (simulator state, episode
  // accumulators...), as JSON text written by the trainer; empty for deployable exports
  std::string trainer_state_json;
};

}  // namespace foos
