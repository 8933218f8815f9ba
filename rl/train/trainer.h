// Single-agent PPO training on the batched simulator: the league with one learner. The
// learner plays one rod of every environment against a scripted or frozen opponent; its
// rollouts come from the one collection loop (rl/train/collect.h, zero copies: the engine
// writes observations, rewards and flags straight into the rollout storage), then GAE with
// the truncation bootstrap and the PPO update.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/env.h"
#include "engine/scripted_policy.h"
#include "rl/agents/agent.h"
#include "rl/agents/agent_policy.h"
#include "rl/agents/episode_runner.h"
#include "rl/agents/policy_spec.h"
#include "rl/config/train_config.h"
#include "rl/files/checkpoint.h"
#include "rl/train/collect.h"
#include "rl/train/learner.h"
#include "rl/train/obs_histogram.h"
#include "rl/train/ppo.h"
#include "rl/train/pretrain.h"

namespace foos {

class ArenaHolder;

// The training config's choices as the types the code works with, parsed once here (the
// config itself keeps the strings of its JSON file): the learner's rod, its opponent, the
// engine's task and the action space.
struct TrainSetup {
  Role role = Role::striker;
  PolicySpec opponent;            // "default" resolved per role
  Task env_task = Task::striker;  // env_task, with auto resolved
  ActionSpace action_space = ActionSpace::multi_discrete;
};
// Throws TrainConfigError for a config that validate() would refuse.
TrainSetup resolve_setup(const TrainConfig& cfg);

// The learner's agent (networks, normalisers) from the config.
AgentSpec make_agent_spec(const TrainConfig& cfg, const TrainSetup& setup, int obs_dim,
                          const std::vector<std::string>& channels);

// The engine config of a training run: the table (cfg.table or the default), the task's
// mode, action space, shaping gamma = cfg.gamma and goalkeeper presence.
EnvConfig make_env_config(const TrainConfig& cfg);

class Trainer {
 public:
  // A fresh run (agent initialised from cfg.seed). A frozen agent opponent is loaded from
  // its checkpoint file by the caller (opponent_ckpt) so that rl/ does not depend on files;
  // so are the demonstrations of cfg.pretrain (`demos`): the agent is behaviour-cloned on
  // them (rl/train/pretrain.h) before it takes its first observation.
  // With `init`, the run starts from that agent's networks and its normalisers' statistics
  // instead (foos train --init); the optimiser, the random stream (cfg.seed) and the counts
  // are fresh. Cloned on `demos` first when given. Throws std::invalid_argument naming the
  // first of role, observation size, action space and bins, layers and obs_norm that
  // differs.
  Trainer(const TrainConfig& cfg, const std::optional<AgentCheckpoint>& opponent_ckpt,
          const Demonstrations* demos = nullptr, std::optional<Agent> init = std::nullopt,
          const std::string& init_name = "init agent");
  // Continue from a checkpoint() of this trainer (agent plus trainer_state_json); the
  // continuation is bit-identical to the uninterrupted run.
  Trainer(const TrainConfig& cfg, const std::optional<AgentCheckpoint>& opponent_ckpt,
          const AgentCheckpoint& resume);
  ~Trainer();

  // Collects one rollout and runs the PPO update on it.
  RolloutReport train_rollout();
  PpoMetrics update();

  bool done() const { return agent().samples >= cfg_.samples; }
  const TrainConfig& config() const { return cfg_; }
  const EnvConfig& env_config() const { return env_cfg_; }
  Agent& agent() { return learner_->agent(); }
  const Agent& agent() const { return learner_->agent(); }
  Role role() const { return setup_.role; }
  const TrainSetup& setup() const { return setup_; }
  BatchEnv& env() { return *env_; }
  const RolloutBuffer& buffer() const { return learner_->buffer(); }
  const Learner& learner() const { return *learner_; }
  // What the imitation warm start did (a fresh run with demonstrations), else empty.
  const std::optional<PretrainReport>& pretrain_report() const { return pretrain_; }
  // The histograms of the raw observations the learner saw (cfg.record_obs_histograms; kept
  // in the trainer state, so they continue across a resume), else null.
  const ObsHistograms* obs_histograms() const { return obs_hist_.get(); }

  // The agent plus trainer_state_json (save_state()), so that it can be resumed.
  AgentCheckpoint checkpoint() const;
  // The state outside the agent that a bit-identical resume needs (the batch state of every
  // environment, running episode returns, the episode window, the opponent's random
  // stream), as JSON text (floats round-trip exactly).
  std::string save_state() const;

 private:
  // The batch, the opponent and the learner (playing `agent`, or a fresh agent when null).
  // `source` names the agent in errors (init_name: --init's file); with weights_only only its
  // networks and its normalisers' statistics are taken (--init), else all of it (a resume).
  void init(const std::optional<AgentCheckpoint>& opponent_ckpt, std::optional<Agent> agent,
            const std::string& source = "resume checkpoint", bool weights_only = false);
  void restore_state(const std::string& text);

  TrainConfig cfg_;
  EnvConfig env_cfg_;
  TrainSetup setup_;
  std::unique_ptr<BatchEnv> env_;
  std::unique_ptr<Learner> learner_;
  std::unique_ptr<Policy> opponent_;
  std::unique_ptr<EpisodeRunner> runner_;
  std::unique_ptr<ArenaHolder> arena_;
  std::unique_ptr<Collection> collection_;
  std::optional<PretrainReport> pretrain_;
  std::unique_ptr<ObsHistograms> obs_hist_;
};

}  // namespace foos
