// Agent <-> AgentCheckpoint (the plain struct of rl/files/checkpoint.h that
// rl/files/checkpoint_io.* writes as a FlatBuffers file).
#pragma once

#include <string>

#include "rl/agents/agent.h"
#include "rl/files/checkpoint.h"

namespace foos {

// What the agent is, without its weights: role, channels, obs_dim, action space and its
// sizes (what expect_plays checks).
AgentCheckpoint checkpoint_header(const Agent& agent);

// Every field of the struct: identity, parameters (named as ActorCritic::layout), Adam
// moments and step, both normalisers and the running returns, the RNG state, counters and
// the two configs as JSON text.
AgentCheckpoint to_checkpoint(const Agent& agent, const std::string& train_config_json,
                              const std::string& table_config_json);

// Rebuilds the agent. `source` names the file in errors; throws std::invalid_argument when
// the checkpoint is inconsistent (a missing or mis-shaped parameter, sizes that disagree).
// The network architecture is read from the parameter shapes; normaliser settings (clip,
// gamma) from train_config_json.
Agent from_checkpoint(const AgentCheckpoint& ckpt, const std::string& source);

}  // namespace foos
