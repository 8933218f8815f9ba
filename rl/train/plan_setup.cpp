#include "rl/train/plan_setup.h"

#include <fmt/core.h>

#include <stdexcept>

#include "rl/files/clock.h"
#include "rl/search/plan_summary.h"
#include "rl/train/trainer.h"

namespace foos {

PlanSetup plan_setup(TrainConfig tc, const std::string& opponent, const std::string& action_space,
                     uint64_t seed, const std::string& option) {
  tc.role = "striker";
  if (!opponent.empty()) tc.opponent = opponent;
  if (tc.opponent == "default") tc.opponent = "none";
  if (!action_space.empty()) tc.action_space = action_space;
  if (tc.opponent == "random")
    throw std::invalid_argument(fmt::format(
        "{} random: the random goalkeeper draws new actions in every environment, so a "
        "sequence found against it would not replay; plan against none, idle, tracker or a "
        "checkpoint",
        option));
  validate(tc, "foos plan");
  PlanSetup s;
  s.env = make_env_config(tc);
  s.opponent = resolve_setup(tc).opponent;
  s.opponent.load_checkpoint(option);
  // The goalkeeper plays deterministically: a frozen agent takes its most likely action.
  s.opponent.deterministic = true;
  s.opponent_name = s.opponent.kind == PolicySpec::Kind::none ? "none" : tc.opponent;
  s.seed = seed;
  return s;
}

PlanOutcome search_spawns(const PlanSetup& setup, const std::vector<BallStart>& starts,
                          const PlanConfig& pc,
                          const std::function<void(int, const SpawnPlan&)>& progress,
                          const std::vector<ActionSequence>* priors) {
  PlanOutcome o;
  const auto t0 = Clock::now();
  o.plans = plan_spawns(setup.env, starts, setup.factory(), pc, progress, priors);
  o.wall_s = seconds_since(t0);
  o.summary = plan_summary_json(setup.env, pc, setup.opponent_name, pc.seed, o.wall_s, o.plans,
                                summarise(o.plans));
  return o;
}

PlanOutcome search_from_prior(const PlanSetup& setup, const std::string& checkpoint, int spawns,
                              uint64_t seed, const PlanConfig& pc, const std::string& option,
                              const std::function<void(int, const SpawnPlan&)>& progress) {
  PolicySpec spec = checkpoint_policy_spec(checkpoint, true);
  spec.load_checkpoint(option);
  std::unique_ptr<Policy> me = make_policy(spec, Role::striker, setup.env, 0);
  std::vector<uint8_t> scored;
  const std::vector<ActionSequence> priors = policy_sequences(
      setup.env, spawns, seed, *me, setup.factory(), pc.horizon, pc.threads, &scored);
  PlanOutcome o =
      search_spawns(setup, sample_spawns(setup.env, spawns, seed), pc, progress, &priors);
  int by_agent = 0, lost = 0, kept = 0, changed = 0, changes = 0;
  for (size_t i = 0; i < o.plans.size(); ++i) {
    const SpawnPlan& p = o.plans[i];
    by_agent += scored[i];
    lost += p.prior_scored != bool(scored[i]);
    if (p.solved && p.changes == 0) ++kept;
    if (p.solved && p.changes > 0) ++changed, changes += p.changes;
    o.summary["spawns"][i]["prior_scored"] = p.prior_scored;
    o.summary["spawns"][i]["changes"] = p.changes;
  }
  o.summary["prior"] = {{"agent", checkpoint},
                        {"prior_probability", pc.prior_probability},
                        {"change_cost", pc.change_cost},
                        {"scored", by_agent},
                        {"not_reproduced", lost},
                        {"kept", kept},
                        {"changed", changed},
                        {"mean_changes", changed ? double(changes) / changed : 0.0}};
  return o;
}

}  // namespace foos
