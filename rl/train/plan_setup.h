// What a search (foos plan, foos.plan) plays, and the search over many spawns: the training
// config whose table, action space and goalkeeper it uses gives the engine config and the
// goalkeeper, played deterministically so that a found sequence replays.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rl/agents/policy_spec.h"
#include "rl/config/train_config.h"
#include "rl/search/planner.h"

namespace foos {

struct PlanSetup {
  EnvConfig env;
  PolicySpec opponent;        // deterministic; a checkpoint is read once (shared)
  std::string opponent_name;  // "none" for the empty goal
  uint64_t seed = 1;
  // One opponent policy per batch (null for the empty goal). The factory holds its own
  // copies, so it outlives the setup.
  OpponentFactory factory() const {
    return [spec = opponent, env = env, seed = seed]() -> std::unique_ptr<Policy> {
      return make_policy(spec, Role::goalkeeper, env, seed);
    };
  }
};

// `tc` as its preset and config give it; `opponent` and `action_space` replace its own when
// not empty. `option` names the opponent in errors (--opponent, opponent). Throws
// std::invalid_argument for the random goalkeeper (its actions differ per environment, so no
// sequence would replay) and TrainConfigError / CheckpointError as the config and the
// checkpoint say.
PlanSetup plan_setup(TrainConfig tc, const std::string& opponent, const std::string& action_space,
                     uint64_t seed, const std::string& option);

// The search from every start in turn (plan_spawns), timed, with its summary as foos plan
// --json writes it (rl/search/plan_summary.h). progress(i, plan) after each spawn.
struct PlanOutcome {
  std::vector<SpawnPlan> plans;
  double wall_s = 0;
  nlohmann::json summary;
};
PlanOutcome search_spawns(const PlanSetup& setup, const std::vector<BallStart>& starts,
                          const PlanConfig& pc,
                          const std::function<void(int, const SpawnPlan&)>& progress,
                          const std::vector<ActionSequence>* priors = nullptr);

// foos plan --prior: the search from a striker checkpoint's own deterministic play
// (policy_sequences against the setup's goalkeeper, from the first `spawns` training spawns
// of `seed`). Its summary also has "prior": the agent, prior_probability, change_cost,
// "scored" (spawns the agent scores from by itself within the horizon), "not_reproduced"
// (spawns where the search's replay of its play ends otherwise: a table or goalkeeper that
// is not deterministic), "kept" (goals that are its play unchanged), "changed" and
// "mean_changes"; and each spawn "prior_scored" and "changes". Throws
// std::invalid_argument naming `option` when there is no such file, CheckpointError when
// the agent does not play the setup's striker rod.
PlanOutcome search_from_prior(const PlanSetup& setup, const std::string& checkpoint, int spawns,
                              uint64_t seed, const PlanConfig& pc, const std::string& option,
                              const std::function<void(int, const SpawnPlan&)>& progress);

}  // namespace foos
