// Agents exported for a controller (foos export, docs/export.md): an agent's deterministic
// policy, from the raw observation the env gives to the action, as a dependency-free C header
// or an ONNX model, and the test vectors that check a port of it against foos.
//
// What foos computes (rl/agents/agent.cpp, FrozenPolicy::act with deterministic = true):
//   x   = clamp((o - shift) * scale, -clip, clip)   the frozen normaliser, in float
//   h_l = tanh(W_l h_{l-1} + b_l)                    hidden layers (Eigen's rational tanh)
//   y   = W_L h_{L-1} + b_L                          the head
//   multi_discrete: bin_d = the first argmax of axis d's logits; continuous: clamp(y + 0, -1, 1)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rl/agents/agent.h"

namespace foos {

struct ExportedLayer {
  int in = 0, out = 0;
  std::vector<float> weight;  // [out][in], row-major (nn.Linear)
  std::vector<float> bias;    // [out]
};

// An agent's deterministic policy as plain arrays.
struct ExportedPolicy {
  std::string role;                   // striker | goalkeeper
  std::vector<std::string> channels;  // observation channel groups, in order
  int obs_dim = 0;
  bool obs_norm = false;                    // false: x = o
  std::vector<float> obs_shift, obs_scale;  // [obs_dim], ObsNormalizer's float copies
  float obs_clip = 10;
  std::vector<ExportedLayer> layers;  // the actor: hidden (tanh) layers, then the head
  bool multi_discrete = true;         // else continuous
  std::vector<int> nvec;              // multi_discrete: bins per axis
  int action_dims = 2;                // axes (lateral, angular)
  // Whether this build's Eigen kernels fuse multiply-adds (EIGEN_VECTORIZE_FMA): its GEMM
  // accumulates with FMA and its tanh evaluates its polynomials with FMA and clamps at
  // +/-7.99881172 (else +/-7.90531111).
  bool fma = false;
  std::string source;         // the checkpoint file
  std::string source_sha256;  // of its bytes

  int head_outputs() const { return layers.empty() ? 0 : layers.back().out; }
  int max_width() const;  // the widest of obs_dim and every layer's output
};

// The policy of `agent` (its normaliser's float shift and scale, the actor's tensors).
ExportedPolicy exported_policy(const Agent& agent);
// Reads an agent checkpoint; a missing, foreign, truncated or corrupted file throws
// load_agent_checkpoint's CheckpointError (naming the file and the fix).
ExportedPolicy load_exported_policy(const std::string& path);

// A C identifier: [A-Za-z_][A-Za-z0-9_]*.
bool is_c_identifier(const std::string& s);

// The C99 / C++ header: the weights and `PREFIX_act(obs, action)` (docs/export.md). `prefix`
// must be a C identifier.
std::string c_header_text(const ExportedPolicy& policy, const std::string& prefix);

// The ONNX model (opset 13): input "observation" [batch, obs_dim], outputs "head" [batch,
// head_outputs] and "bins" (int64 [batch, axes]) or "command" (float [batch, axes]).
std::vector<uint8_t> onnx_model_bytes(const ExportedPolicy& policy);

// Test vectors: observations from episodes the agent plays, and what the foos policy makes
// of them.
struct ExportVectorsOptions {
  long count = 10000;                // observations
  std::string opponent = "tracker";  // the other rod (a policy spec: none, tracker, a file...)
  int envs = 64;                     // environments stepped in lockstep
  uint64_t seed = 1;
  int threads = 0;
};

struct ExportVectors {
  int count = 0, obs_dim = 0, head_outputs = 0, action_dims = 0;
  bool multi_discrete = true;
  std::vector<float> obs;         // [count][obs_dim] raw, as the env gives them
  std::vector<float> normalized;  // [count][obs_dim] the normaliser's output
  std::vector<float> head;        // [count][head_outputs] logits or Gaussian means
  std::vector<int32_t> bins;      // multi_discrete: [count][axes]
  std::vector<float> commands;    // continuous: [count][axes], clipped to [-1, 1]
};

// Plays the agent (deterministic) against opt.opponent in the task, table, channels and
// action space it was trained with, records the first opt.count observations of its rod and
// computes the policy's outputs on all of them as one batch (FrozenPolicy::act).
ExportVectors make_export_vectors(const std::string& agent_path, const ExportVectorsOptions& opt);
// DIR/obs.npy, normalized.npy, head.npy and bins.npy (int32) or commands.npy (float32),
// little-endian NumPy files, each written atomically; DIR is created.
void write_export_vectors(const ExportVectors& v, const std::string& dir);

}  // namespace foos
