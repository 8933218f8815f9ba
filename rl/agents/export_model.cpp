#include <fmt/format.h>

#include <Eigen/Core>
#include <algorithm>
#include <cctype>

#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/export.h"
#include "rl/files/checkpoint_io.h"

namespace foos {

int ExportedPolicy::max_width() const {
  int w = obs_dim;
  for (const ExportedLayer& l : layers) w = std::max(w, l.out);
  return w;
}

ExportedPolicy exported_policy(const Agent& agent) {
  const AgentSpec& spec = agent.spec();
  ExportedPolicy p;
  p.role = spec.role;
  p.channels = spec.channels;
  p.obs_dim = spec.net.obs_dim;
  p.obs_norm = agent.obs_norm.enabled();
  if (p.obs_norm) {
    p.obs_shift = agent.obs_norm.shift();
    p.obs_scale = agent.obs_norm.scale();
  }
  // ObsNormalizer::normalize clamps to float(clip)
  p.obs_clip = float(agent.obs_norm.clip());
  // the actor's tensors in layer order: actor.0.weight, actor.0.bias, ..., the head's last
  const float* params = agent.net.params.data();
  for (const ParamInfo& t : agent.net.layout()) {
    if (t.name.rfind("actor.", 0) != 0) continue;
    const float* v = params + t.offset;
    if (t.shape.size() == 2) {
      ExportedLayer e;
      e.out = t.shape[0];
      e.in = t.shape[1];
      e.weight.assign(v, v + t.size);
      p.layers.push_back(std::move(e));
    } else {
      p.layers.back().bias.assign(v, v + t.size);
    }
  }
  p.multi_discrete = spec.net.head == HeadKind::multi_discrete;
  if (p.multi_discrete) p.nvec = spec.net.nvec;
  p.action_dims = spec.net.action_components();
#ifdef EIGEN_VECTORIZE_FMA
  p.fma = true;
#endif
  return p;
}

ExportedPolicy load_exported_policy(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file_bytes(path);
  const AgentCheckpoint ck = parse_agent_checkpoint(bytes.data(), bytes.size(), path);
  ExportedPolicy p;
  try {
    p = exported_policy(from_checkpoint(ck, path));
  } catch (const std::invalid_argument& e) {
    throw CheckpointError(
        fmt::format("{}; use a checkpoint written by foos train or foos league", e.what()));
  }
  p.source = path;
  p.source_sha256 = sha256_hex(bytes.data(), bytes.size());
  return p;
}

bool is_c_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

}  // namespace foos
