// Evaluation episodes between two policies (foos play): goal rate with its Wilson 95%
// interval, behind-striker rate, mean return, episode length.
//
// Counting is the episode runner's (rl/agents/episode_runner.h): the batch is stepped in
// lockstep, and every environment counts its first ceil(episodes / envs) episodes
// (RunnerOptions::episodes_per_env), as the tournament counts its two per environment. So
// short and long episodes count alike. (Stopping once `episodes` had ended, as until
// 2026-12-24, counted the quick goals more often than the long episodes still running then,
// and overstated the goal rate when there were few episodes per environment.) A caller that
// records (foos play --record: view/replay.h) watches every step.
#pragma once

#include <functional>
#include <string>

#include "engine/env.h"
#include "rl/agents/policy.h"
#include "rl/agents/stats.h"  // wilson_interval

namespace foos {

struct PlayOptions {
  std::string striker = "tracker";
  std::string goalkeeper = "none";
  // striker | game; "" = the task the checkpoints were trained in (striker when only
  // scripted policies play)
  std::string task;
  std::string config;  // table config JSON file ("" = defaults)
  long episodes = 100;
  int envs = 64;
  uint64_t seed = 1;
  int threads = 0;
};

struct PlayResult {
  std::string task;                           // the task played (after resolving "")
  long steps = 0;                             // lockstep batch steps taken
  EpisodeTally tally;                         // the ended episodes: outcomes, returns, lengths
  double goal_rate_lo = 0, goal_rate_hi = 0;  // Wilson 95% interval of tally.goal_rate()
};

// Called after the reset (final_snapshots null) and after every step with the step's
// final_snapshots ([envs]: the last state of each episode that ended in it).
using PlayWatcher = std::function<void(const BatchEnv&, const EnvSnapshot* final_snapshots)>;

// The engine config of a play: the table of opt.config (or the default), the task, the
// goalkeeper's presence, and, when a checkpoint plays, its observation channels and action
// space (a striker trained alone has no opponent channel, one trained in the game task
// has). Two checkpoints that disagree on these, or on their task when opt.task is "",
// throw std::invalid_argument naming both files.
EnvConfig play_env_config(const PlayOptions& opt);

// The rods' policies are rl/agents/policy_spec.h's (agents deterministic).
PlayResult run_play(const PlayOptions& opt, const PlayWatcher& watch = {});

}  // namespace foos
