// Evaluation episodes between two policies (foos play): goal rate with its Wilson 95%
// interval, behind-striker rate, mean return, episode length; optionally recorded.
//
// Counting is the one of foos sim: the batch is stepped in lockstep and every episode that
// ends in a step is counted. play stops after the first step at which at least `episodes`
// episodes have ended, so `foos sim --steps <steps of play>` with the same seed, batch
// size and policies counts exactly the same episodes.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "engine/env.h"
#include "view/replay.h"

namespace foos {

// One rod's controller for a whole batch. A trained agent (checkpoint) implements the
// same interface; the factory below decides which one a name on the command line means.
class RodPolicy {
 public:
  virtual ~RodPolicy() = default;
  // Sets rod r's commands or actions for every environment of the batch.
  virtual void act(Role r, BatchEnv& env) = 0;
  virtual std::string name() const = 0;
};

// spec: a policy name. Returns null for "none" (no goalkeeper: an empty goal).
using PolicyFactory = std::function<std::unique_ptr<RodPolicy>(
    const std::string& spec, Role role, const EnvConfig& cfg, uint64_t seed)>;

// Scripted policies (engine/scripted_policy.h): idle, random, tracker; "none" for the
// goalkeeper. Anything else throws std::invalid_argument naming the choices.
std::unique_ptr<RodPolicy> make_scripted_policy(const std::string& spec, Role role,
                                                const EnvConfig& cfg, uint64_t seed);

struct PlayOptions {
  std::string striker = "tracker";
  std::string goalkeeper = "none";
  std::string task = "striker";  // striker | game
  std::string config;            // table config JSON file ("" = defaults)
  long episodes = 100;
  int envs = 64;
  uint64_t seed = 1;
  int threads = 0;
  std::string record;   // replay file ("" = none)
  int record_envs = 1;  // environments [0, record_envs) are recorded
};

struct PlayResult {
  long episodes = 0, goals = 0, behind_striker = 0, stopped = 0, timeouts = 0;
  long steps = 0;          // lockstep batch steps taken
  double mean_return = 0;  // striker's raw return per ended episode
  double mean_episode_steps = 0;
  double goal_rate = 0, goal_rate_lo = 0, goal_rate_hi = 0;  // Wilson 95% interval
  double behind_striker_rate = 0;
  std::optional<Replay> replay;
};

// Wilson score interval for k successes in n trials at z = 1.96 (95%).
void wilson_interval(long k, long n, double* lo, double* hi);

PlayResult run_play(const PlayOptions& opt, const PolicyFactory& factory = make_scripted_policy);

}  // namespace foos
