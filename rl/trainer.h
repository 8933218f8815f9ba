// Single-agent PPO training on the batched simulator: rollout collection (zero copies: the
// engine writes observations, rewards and flags straight into the rollout storage), GAE
// with the truncation bootstrap, and the PPO update.
//
// One step of collection, for all E environments at once:
//   1. inference: one batched actor + critic forward over obs[t] ([E][D], normalised),
//      sampled actions, their log-probs and values written into the rollout;
//   2. the opponent rod: scripted (idle / random / tracker) or a frozen agent;
//   3. env.step writes obs[t+1], reward[t], terminated[t], truncated[t], events[t] and the
//      final observations of ended episodes;
//   4. raw episode statistics, VecNormalize (update with obs[t+1], normalise it in place;
//      optional reward scaling), and the truncation bootstrap r += gamma V(final_obs).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/env.h"
#include "engine/scripted_policy.h"
#include "rl/agent.h"
#include "rl/checkpoint.h"
#include "rl/ppo.h"
#include "rl/train_config.h"

namespace foos {

class ArenaHolder;

// Storage of one rollout of T steps of E environments, [T][E] order.
struct RolloutBuffer {
  int T = 0, E = 0, D = 0, K = 0;
  bool discrete = true;
  AlignedVector<float> obs;      // [(T + 1)][E][D], slot T = the observation after the rollout
  AlignedVector<int32_t> bins;   // [T][E][K] (multi_discrete)
  AlignedVector<float> actions;  // [T][E][K] (continuous, unclipped)
  AlignedVector<float> logp, values, rewards, advantages, returns;  // [T][E]
  std::vector<uint8_t> terminated, truncated, done, events;         // [T][E]
  AlignedVector<float> last_values;                                 // [E]
  void allocate(int T, int E, int D, int K, bool discrete);
  RolloutData data() const;
};

// Episode statistics from raw (unnormalised) rewards.
struct EpisodeStats {
  int64_t episodes = 0, goals = 0, behind_striker = 0;
  double return_sum = 0, steps_sum = 0;
};

struct RolloutReport {
  int64_t samples = 0;  // learner transitions so far
  int64_t rollouts = 0;
  int64_t rollout_samples = 0;  // transitions in this rollout (num_envs * n_steps_per_env)
  double wall_s = 0;            // training time so far (across resumes)
  EpisodeStats episodes;        // episodes that ended during this rollout
  double ep_rew_mean = 0, ep_len_mean = 0;  // SB3 rollout/ep_*_mean: the last 100 episodes
  PpoMetrics ppo;
  double sim_s = 0, inference_s = 0, update_s = 0;  // this rollout's split
};

// The opponent rod: none (absent), scripted or a frozen agent.
struct OpponentSpec {
  enum Kind { kNone, kScripted, kAgent } kind = kNone;
  ScriptedKind scripted = ScriptedKind::tracker;
  std::string path;  // agent checkpoint
};

// Resolves cfg.opponent ("default" per task) and checks that it makes sense for the task.
OpponentSpec resolve_opponent(const TrainConfig& cfg);
// The engine config of a training run: the table (cfg.table or the default), the task's
// mode, action space, shaping gamma = cfg.gamma and goalkeeper presence.
EnvConfig make_env_config(const TrainConfig& cfg);

class Trainer {
 public:
  // A fresh run (agent initialised from cfg.seed). A frozen agent opponent is loaded from
  // its checkpoint file by the caller (opponent_ckpt) so that rl/ does not depend on files.
  Trainer(const TrainConfig& cfg, const std::optional<AgentCheckpoint>& opponent_ckpt);
  // Continue from a checkpoint() of this trainer (agent plus trainer_state_json); the
  // continuation is bit-identical to the uninterrupted run.
  Trainer(const TrainConfig& cfg, const std::optional<AgentCheckpoint>& opponent_ckpt,
          const AgentCheckpoint& resume);
  ~Trainer();

  // Collects one rollout and runs the PPO update on it.
  RolloutReport train_rollout();
  void collect(EpisodeStats& ep, double& sim_s, double& inference_s);
  PpoMetrics update();

  bool done() const { return agent_.samples >= cfg_.samples; }
  const TrainConfig& config() const { return cfg_; }
  const EnvConfig& env_config() const { return env_cfg_; }
  Agent& agent() { return agent_; }
  const Agent& agent() const { return agent_; }
  Role role() const { return role_; }
  BatchEnv& env() { return *env_; }
  const RolloutBuffer& buffer() const { return buf_; }

  // The agent plus trainer_state_json (save_state()), so that it can be resumed.
  AgentCheckpoint checkpoint() const;
  // The state outside the agent that a bit-identical resume needs (the batch state of every
  // environment, running episode returns, the episode window, the opponent's random
  // stream), as JSON text (floats round-trip exactly).
  std::string save_state() const;

 private:
  void init(const std::optional<AgentCheckpoint>& opponent_ckpt);
  void first_observation();
  void restore_state(const std::string& text);

  TrainConfig cfg_;
  EnvConfig env_cfg_;
  Role role_ = Role::striker;
  OpponentSpec opp_;
  std::unique_ptr<BatchEnv> env_;
  Agent agent_;
  std::unique_ptr<FrozenPolicy> opp_policy_;
  uint64_t opp_seed_ = 0;
  RolloutBuffer buf_;
  PpoConfig ppo_;
  PpoScratch scratch_;
  std::unique_ptr<ArenaHolder> arena_;
  // per-step scratch
  AlignedVector<float> final_obs_, opp_obs_, opp_cmd_, cmd_, boot_obs_, boot_val_;
  std::vector<int32_t> opp_bins_, boot_idx_;
  // raw episode accumulators and the last-100 window
  std::vector<double> ep_return_;
  std::vector<int32_t> ep_steps_;
  std::deque<std::pair<double, double>> window_;
};

}  // namespace foos
