// The policy interface: whatever drives one rod of a set of environments, scripted or
// learned. Every loop that plays episodes (training, evaluation, foos play, foos sim, the
// league's tournament) drives its rods through it, by way of the episode runner
// (rl/agents/episode_runner.h), which groups all the environments one policy plays into one call.
//
// A policy returns actions; it never sets them. The runner applies them to the batch, so a
// policy can be handed the environments of several slices of one batch at once.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "engine/env.h"
#include "engine/scripted_policy.h"

namespace foos {

// Environments [begin, begin + count) of a batch.
struct EnvSlice {
  int begin = 0, count = 0;
};

// What a policy's actions are, and so how the runner applies them.
enum class ActionKind {
  bins,        // int32 bin indices [rows][2]: BatchEnv::set_actions_discrete
  continuous,  // float actions [rows][2]: BatchEnv::set_actions_continuous (clips to [-1, 1])
  commands,    // float commands in [-1, 1] [rows][2], any action space: BatchEnv::set_commands
};

// One call: the environments of `slices` (their rows in this order) of `env`, rod `role`.
struct ActRequest {
  const BatchEnv& env;
  Role role;
  std::span<const EnvSlice> slices;
  int rows = 0;                // environments in all slices together
  const float* obs = nullptr;  // [rows][obs_dim(role)] when needs_observations(), else null
};

class Policy {
 public:
  virtual ~Policy() = default;
  // What replays, reports and logs call it: a scripted name or a checkpoint path.
  virtual std::string name() const = 0;
  // False for policies that read the batch state instead (scripted ones): the runner then
  // neither writes nor gathers observations for them.
  virtual bool needs_observations() const = 0;
  virtual ActionKind action_kind() const = 0;
  // The observations the policy acts on when it keeps its own (the learner: its normalised
  // rollout slot, the rows of its one slice); null: the runner gathers the batch's.
  virtual const float* own_observations() const { return nullptr; }
  // Writes [rows][2] actions into `bins` (ActionKind::bins) or `actions` (the others).
  virtual void act(const ActRequest& req, int32_t* bins, float* actions) = 0;
  // The policy's own random stream, for a bit-identical resume (empty: it has none).
  virtual std::vector<uint64_t> rng_state() const { return {}; }
  virtual void set_rng_state(const std::vector<uint64_t>&) {}
};

// A scripted policy (engine/scripted_policy.h: idle, random, tracker). `random` draws from
// the counter-based stream of (seed, env, episode, step, rod), so its actions do not depend
// on how the environments are grouped.
class ScriptedPolicy : public Policy {
 public:
  ScriptedPolicy(ScriptedKind kind, uint64_t seed) : kind_(kind), seed_(seed) {}
  std::string name() const override { return scripted_kind_name(kind_); }
  bool needs_observations() const override { return false; }
  ActionKind action_kind() const override { return ActionKind::commands; }
  void act(const ActRequest& req, int32_t* bins, float* actions) override;
  ScriptedKind kind() const { return kind_; }

 private:
  ScriptedKind kind_;
  uint64_t seed_;
};

// A mixture of scripted policies over the environments: environment i of the batch
// (numbered like the random streams, BatchEnv::env_id) plays kinds[i % k]. A
// training opponent that is neither only the tracker nor only the empty goal's absence,
// e.g. "tracker+random" (foos train --opponent): each environment keeps its opponent for
// the whole run, and the mixture does not depend on how the environments are grouped.
class MixedScriptedPolicy : public Policy {
 public:
  MixedScriptedPolicy(std::vector<ScriptedKind> kinds, uint64_t seed);
  std::string name() const override;
  bool needs_observations() const override { return false; }
  ActionKind action_kind() const override { return ActionKind::commands; }
  void act(const ActRequest& req, int32_t* bins, float* actions) override;

 private:
  std::vector<ScriptedKind> kinds_;
  uint64_t seed_;
};

// The same mixture over any policies, frozen agents among them ("keeper.ckpt+idle", the
// league's opponent_mix): environment i plays part i % k. Each part acts once per call on
// its own environments (their observations gathered when it reads them); its actions are
// returned as commands (a bin b of n becomes (b - c) / c with c = (n - 1) / 2, as
// BatchEnv::set_actions_discrete maps it; continuous actions clipped to [-1, 1], as
// set_actions_continuous does), so each part moves its rod exactly as it would alone.
class MixedPolicy : public Policy {
 public:
  explicit MixedPolicy(std::vector<std::unique_ptr<Policy>> parts);
  std::string name() const override;
  bool needs_observations() const override { return needs_obs_; }
  ActionKind action_kind() const override { return ActionKind::commands; }
  void act(const ActRequest& req, int32_t* bins, float* actions) override;
  // the parts' streams, each prefixed by its length
  std::vector<uint64_t> rng_state() const override;
  void set_rng_state(const std::vector<uint64_t>& s) override;

 private:
  struct Part {
    std::unique_ptr<Policy> policy;
    std::vector<EnvSlice> slices;
    std::vector<int> rows;  // the request's rows this part plays, in order
    std::vector<float> obs, actions;
    std::vector<int32_t> bins;
  };
  std::vector<Part> parts_;
  bool needs_obs_ = false;
};

// The kinds of a mixture name "a+b[+c...]" (each idle, random or tracker); empty when the
// name has no '+'. Throws std::invalid_argument naming the part that is not scripted.
std::vector<ScriptedKind> scripted_mix_from_name(const std::string& name);

}  // namespace foos
