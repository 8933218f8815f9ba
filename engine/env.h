// The batch API: E foosball environments stepped in lockstep.
//
// The caller owns every output buffer (PufferLib style): observations, rewards, flags,
// final observations and events are written straight into contiguous arrays, so a
// rollout buffer can be handed over with zero copies. Environment i's trajectory depends
// only on (seed, i, the actions it receives): never on the batch size, on i's position in
// a thread's block, or on the number of threads.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "engine/batch_state.h"
#include "engine/table.h"

namespace foos {

// Bits of the per-environment event code written by step().
enum Event : uint8_t {
  kEventGoal = 1,             // terminal: the ball crossed the goal line inside the mouth
  kEventBehindStriker = 2,    // terminal: the ball got behind the striker rod
  kEventStopped = 4,          // terminal: the ball came to rest out of every rod's reach
  kEventTimeout = 8,          // truncation: the time limit
  kEventContactStriker = 16,  // a striker figure touched the ball during the step
  kEventContactGoalkeeper = 32,
  kEventStrikerFoul = 64,      // terminal: the striker rod held the ball past the possession limit
  kEventGoalkeeperFoul = 128,  // terminal: the goalkeeper rod did
};
// The events that end an episode: those that terminate it, and all of them.
inline constexpr int kTerminalEvents =
    kEventGoal | kEventBehindStriker | kEventStopped | kEventStrikerFoul | kEventGoalkeeperFoul;
inline constexpr int kEndEvents = kTerminalEvents | kEventTimeout;

// Outputs of one step. Any pointer may be null (not written). Rows are per environment:
// obs[r] is [E][obs_dim(r)] row-major, reward[r], terminated, truncated and events are [E].
// final_obs[r] rows are written only for environments whose episode ended in this step
// (terminated or truncated); obs[r] then holds the first observation of the next episode.
struct StepOutputs {
  float* obs[kNumRoles] = {nullptr, nullptr};
  float* reward[kNumRoles] = {nullptr, nullptr};
  uint8_t* terminated = nullptr;
  uint8_t* truncated = nullptr;
  float* final_obs[kNumRoles] = {nullptr, nullptr};
  uint8_t* events = nullptr;
  // [E] snapshots of the last state of every episode that ended in this step (the state
  // before the auto-reset), for traces and replays; other entries are left untouched.
  struct EnvSnapshot* final_snapshots = nullptr;
};

// Outcomes of ended episodes, counted the same way by every loop that plays episodes
// (training, evaluation, foos play, foos sim, the league's tournament).
struct EpisodeTally {
  int64_t episodes = 0;  // ended episodes (terminated or truncated)
  int64_t goals = 0, behind_striker = 0, stopped = 0, timeouts = 0;  // by Event bit
  int64_t fouls[kNumRoles] = {0, 0};      // possession fouls by the rod that held the ball
  double return_sum[kNumRoles] = {0, 0};  // raw (unshaped by training) returns per rod
  int64_t steps_sum = 0;                  // control steps of the ended episodes

  void add(uint8_t events, const double (&returns)[kNumRoles], int64_t steps) {
    episodes += 1;
    goals += (events & kEventGoal) != 0;
    behind_striker += (events & kEventBehindStriker) != 0;
    stopped += (events & kEventStopped) != 0;
    timeouts += (events & kEventTimeout) != 0;
    fouls[int(Role::striker)] += (events & kEventStrikerFoul) != 0;
    fouls[int(Role::goalkeeper)] += (events & kEventGoalkeeperFoul) != 0;
    for (int r = 0; r < kNumRoles; ++r) return_sum[r] += returns[r];
    steps_sum += steps;
  }
  void add(const EpisodeTally& o) {
    episodes += o.episodes, goals += o.goals, behind_striker += o.behind_striker;
    stopped += o.stopped, timeouts += o.timeouts, steps_sum += o.steps_sum;
    for (int r = 0; r < kNumRoles; ++r) return_sum[r] += o.return_sum[r], fouls[r] += o.fouls[r];
  }
  // Per ended episode; NaN when none ended.
  double mean_return(Role r) const { return ratio(return_sum[int(r)]); }
  double goal_rate() const { return ratio(double(goals)); }
  double behind_striker_rate() const { return ratio(double(behind_striker)); }
  double mean_episode_steps() const { return ratio(double(steps_sum)); }
  double foul_rate(Role r) const { return ratio(double(fouls[int(r)])); }
  // The striker's mean return of the events alone, without the shaping: what wins games.
  double event_return(const RewardDesc& w) const {
    return ratio(w.goal * double(goals) + w.behind_striker * double(behind_striker) +
                 w.striker_foul * double(fouls[int(Role::striker)]) +
                 w.goalkeeper_foul * double(fouls[int(Role::goalkeeper)]));
  }

 private:
  double ratio(double x) const { return episodes ? x / double(episodes) : __builtin_nan(""); }
};

// One array of the batch state with the real environments' lanes only (no padding: its
// amount depends on the CPU's chunk width), for checkpoints (BatchEnv::export_state).
struct StateField {
  std::string name;  // BatchState::visit's name, e.g. "px", "rod.striker.angle"
  std::variant<std::vector<float>, std::vector<int32_t>, std::vector<uint32_t>> lanes;
};

// One environment's physical state, for traces, replays and rendering.
struct EnvSnapshot {
  float time = 0;  // s since the episode started
  float ball_pos[3], ball_vel[3], ball_spin[3];
  float rod_lateral[kNumRoles], rod_lateral_vel[kNumRoles];
  float rod_angle[kNumRoles], rod_angular_vel[kNumRoles];
  float command[kNumRoles][2];  // commands in [-1, 1] applied during the last step
  uint8_t events = 0;           // events of the last step
  uint32_t episode = 0;         // episodes this environment has started (0-based)
  int32_t episode_step = 0;     // steps into the current episode
};

// An optional fixed start state for the ball (foos sim --ball), instead of the spawn lines.
struct BallStart {
  float pos[3];
  float vel[3];
};

// Observation values per environment that rod `r` sees under `cfg` (its channels, the
// figures per rod): what BatchEnv::obs_dim(r) gives, without a batch. Validates cfg.
int observation_dim(const EnvConfig& cfg, Role r);

class BatchEnv {
 public:
  // threads: 0 = all cores. The batch is padded internally to a multiple of chunk_lanes().
  // first_env numbers the environments for their random streams: environment i of this
  // batch is environment first_env + i of a larger one with the same seed, and given the
  // same actions follows the same trajectory bit for bit (a slice of a tournament or of a
  // league batch played on its own, or on another machine). env_period P > 0 repeats the
  // numbering: environment i is environment first_env + (i mod P), so every block of P
  // environments draws the same spawns and streams (common random numbers: every pair of
  // a tournament plays the same balls).
  BatchEnv(const EnvConfig& cfg, int num_envs, uint64_t seed, int threads = 0, int first_env = 0,
           int env_period = 0);
  ~BatchEnv();
  BatchEnv(const BatchEnv&) = delete;
  BatchEnv& operator=(const BatchEnv&) = delete;

  int num_envs() const { return num_envs_; }
  int obs_dim(Role r) const { return obs_dim_[int(r)]; }
  const EnvConfig& config() const { return cfg_; }
  const TableDesc& table() const { return cfg_.table; }
  uint64_t seed() const { return seed_; }
  int first_env() const { return first_env_; }
  int env_period() const { return env_period_; }
  // the number of environment (lane) i for its random streams: first_env + i, or
  // first_env + (i mod env_period)
  uint32_t env_id(int i) const {
    return uint32_t(first_env_ + (env_period_ > 0 ? i % env_period_ : i));
  }
  int threads() const;
  // Environments per SIMD chunk: lanes::kLanes, or lanes::kNarrowLanes for a batch smaller
  // than one wide chunk.
  int chunk_lanes() const { return chunk_lanes_; }

  // Starts a fresh episode in every environment (episode counters restart at 0) and writes
  // the first observations. obs[r] may be null.
  void reset(float* obs_goalkeeper, float* obs_striker);

  // Actions for environments [begin, begin + count) of one rod, [count][2] (lateral, angular).
  // multi_discrete: bin indices in [0, bins); continuous: commands, clipped to [-1, 1].
  // NaN, infinities and out-of-range bins throw std::invalid_argument naming the env and axis.
  // Until set, a rod's command is 0 (hold still).
  void set_actions_discrete(Role r, int begin, int count, const int32_t* bins);
  void set_actions_continuous(Role r, int begin, int count, const float* commands);
  // Commands in [-1, 1] regardless of the configured action space (scripted policies).
  void set_commands(Role r, int begin, int count, const float* commands);

  // Advances every environment by one control step (1 / control_hz s) and auto-resets ended ones.
  void step(const StepOutputs& out);

  // Every later episode starts from this ball state instead of the spawn lines; takes effect
  // from the next reset() (call reset() right after to apply it to the current episodes).
  // Throws std::invalid_argument for a non-finite component.
  void set_ball_start(const BallStart& start);

  // Environments [begin, begin + count) start their game episodes by `rule` instead of the
  // table's episode.game_spawns, from their next spawn (call reset() right after to apply it
  // to the current episodes): a league trains its strikers in front of the striker while its
  // keepers alternate, in one batch. Throws std::invalid_argument for a range outside the
  // batch.
  void set_game_spawns(int begin, int count, GameSpawns rule);

  // Environment `env` plays the rest of its current episode with these values of the
  // randomisable parameters (RandomParam order; engine/randomize.h), whatever the config
  // draws; its next episode draws again. For fitting parameters, one candidate per
  // environment (foos calibrate). Throws std::invalid_argument for a value outside its key's
  // range.
  void set_physics(int env, const std::array<float, kNumRandomParams>& values);

  EnvSnapshot snapshot(int env) const;
  // Read access to the arrays, for scripted policies, traces and checkpoints.
  const BatchState& state() const { return state_; }
  // Write access: tests place the ball and the rods; the trainer restores a saved batch
  // state on resume. The arrays are the whole mutable state of the batch (Impl holds only
  // constants), so restoring them restores the simulation exactly.
  BatchState& mutable_state() { return state_; }

  // Every array of the batch state (BatchState::visit), num_envs lanes each. Together with
  // the constant config and seed this is the whole simulation: import_state of an export
  // continues bit-identically.
  std::vector<StateField> export_state() const;
  // Restores an export of a batch of the same config and num_envs. Every field must be
  // present with the array's type and at least num_envs lanes (lanes past num_envs, written
  // by older versions that stored the padding, are ignored); throws std::invalid_argument
  // naming `source` and the field otherwise. Observations are not rewritten: call
  // write_observations for the current ones.
  void import_state(const std::vector<StateField>& fields, const std::string& source);
  // FNV-1a 64 over the bits of every field's real lanes, in visit order: a fingerprint of
  // the simulation state (the golden-hash determinism test pins it).
  uint64_t state_hash() const;

  // Writes role r's observation of environment rows [0, E) into obs ([E][obs_dim]).
  void write_observations(Role r, float* obs) const;
  // One row (obs_dim(r) floats) for environment `env`.
  void write_observation_row(Role r, int env, float* row) const;

 private:
  // One step of every chunk of N lanes (N = chunk_lanes_).
  template <int N>
  void step_chunks(const StepOutputs& out);
  // Rows [base, base + rows) of role r's observations into obs ([E][obs_dim]); base is the
  // first environment of a chunk of N lanes.
  template <int N>
  void write_observation_chunk(Role r, int base, int rows, float* obs) const;

  EnvConfig cfg_;
  int num_envs_;
  int first_env_;
  int env_period_;  // 0: no repetition
  int padded_;
  int chunk_lanes_;  // lanes per chunk: kLanes, or kNarrowLanes for a batch smaller than that
  uint64_t seed_;
  int obs_dim_[kNumRoles];
  BatchState state_;
  bool has_ball_start_ = false;
  BallStart ball_start_{};
  std::vector<GameSpawns> game_spawns_;  // per lane (padded_); the table's until set
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace foos
