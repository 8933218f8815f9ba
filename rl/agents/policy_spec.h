// A rod's player as the command line and the configs name it, parsed once at the boundary
// (parse_policy_spec), and the one factory that makes it a policy (make_policy):
//   none                   no rod (an empty goal; the goalkeeper only)
//   idle | random | tracker   a scripted policy (engine/scripted_policy.h)
//   tracker+random ...     a scripted mixture, one kind per environment in turn
//   PATH                   a frozen agent from its checkpoint file
//   PATH+idle ...          a mixture with frozen agents among its parts (MixedPolicy)
// and, from code, a frozen agent in memory (evaluation, the league's opponents). A new kind
// is one more Kind here, its parse and its case in make_policy.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/env.h"
#include "engine/scripted_policy.h"
#include "rl/agents/agent.h"
#include "rl/agents/policy.h"
#include "rl/files/checkpoint.h"

namespace foos {

struct PolicySpec {
  enum class Kind { none, scripted, mixture, checkpoint, agent };
  Kind kind = Kind::none;
  std::vector<ScriptedKind> scripted;  // scripted: its kind; mixture: the kinds in turn
  // mixture with an agent among its parts: every part in turn (then `scripted` is empty)
  std::vector<PolicySpec> parts;
  std::string path;  // checkpoint: the file; agent: its name
  // checkpoint: the file's contents once read (load_checkpoint), shared by every policy
  // made from this spec; read by make_policy when absent
  std::shared_ptr<const AgentCheckpoint> loaded;
  const Agent* agent = nullptr;  // agent: not owned; make_policy copies it
  bool deterministic = true;     // agents: the most likely action, else sampled

  bool is_agent() const { return kind == Kind::checkpoint || kind == Kind::agent; }
  // an agent alone or in a mixture (it plays the game: its observations have the opponent)
  bool has_agent() const;
  // deterministic for this spec and every part of a mixture
  void set_deterministic(bool d);
  // The name as given: none, tracker, tracker+random, the path.
  std::string name() const;
  // Reads a checkpoint spec's file (a no-op for the other kinds); throws
  // std::invalid_argument naming `option` and the choices when there is no such file.
  void load_checkpoint(const std::string& option);
};

// none, a scripted name, a mixture "a+b[+c...]" or else a checkpoint path (deterministic;
// a file whose name has a '+' is a checkpoint). A mixture's parts are scripted names or
// checkpoint files; throws std::invalid_argument naming a part that is neither.
PolicySpec parse_policy_spec(const std::string& text);
// The parts in turn, environment i playing part i % k (scripted parts only: a scripted
// mixture, as parse_policy_spec gives it).
PolicySpec mixture_policy_spec(std::vector<PolicySpec> parts);
PolicySpec checkpoint_policy_spec(std::string path, bool deterministic);
PolicySpec scripted_policy_spec(ScriptedKind kind);
PolicySpec agent_policy_spec(const Agent& agent, std::string name, bool deterministic);

// The one compatibility check of a frozen agent and a rod: its role, observation channels
// and size, and action space must be those `cfg` gives rod `role`. Throws CheckpointError
// naming `source` and what differs.
void expect_plays(const AgentCheckpoint& ck, Role role, const EnvConfig& cfg,
                  const std::string& source);

// The policy of `spec` on rod `role` of `cfg` (null for none), its random stream keyed by
// `seed`. Agents are checked with expect_plays.
std::unique_ptr<Policy> make_policy(const PolicySpec& spec, Role role, const EnvConfig& cfg,
                                    uint64_t seed);

}  // namespace foos
