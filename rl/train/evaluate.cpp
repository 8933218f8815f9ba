#include "rl/train/evaluate.h"

#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <vector>

#include "rl/agents/agent_policy.h"
#include "rl/agents/episode_runner.h"
#include "rl/nets/seeds.h"
#include "rl/train/trainer.h"

namespace foos {

EvalResult evaluate(const EnvConfig& cfg, Role role, const PolicySpec& player,
                    const PolicySpec& opponent, int episodes, uint64_t seed, int threads) {
  if (episodes < 1) throw std::invalid_argument("evaluate: episodes must be >= 1");
  const int E = std::min(episodes, 256);
  const int per_env = (episodes + E - 1) / E;
  BatchEnv env(cfg, E, seed, threads);
  std::unique_ptr<Policy> me =
      make_policy(player, role, cfg, derive_seed(seed, SeedUse::evaluation_player));
  std::unique_ptr<Policy> opp =
      make_policy(opponent, other(role), cfg, derive_seed(seed, SeedUse::evaluation_opponent));
  Match m(0, E);
  m.set(role, me.get());
  m.set(other(role), opp.get());
  RunnerOptions opt;
  opt.episodes_per_env = per_env;
  EpisodeRunner runner(env, {m}, opt);
  runner.reset();
  while (!runner.quota_met()) runner.play_step();
  const EpisodeTally& t = runner.tally(0);
  EvalResult r;
  r.episodes = t.episodes;
  r.mean_return = t.mean_return(role);
  r.mean_episode_steps = t.mean_episode_steps();
  r.goal_rate = t.goal_rate();
  r.behind_striker_rate = t.behind_striker_rate();
  return r;
}

nlohmann::json evaluate_run(const TrainConfig& cfg, const Agent& agent, int episodes,
                            const std::function<void(const std::string&)>& log) {
  nlohmann::json j;
  const Role role = resolve_setup(cfg).role;
  const std::vector<std::string> opponents = role == Role::striker
                                                 ? std::vector<std::string>{"none", "tracker"}
                                                 : std::vector<std::string>{"tracker"};
  for (const std::string& opp : opponents) {
    TrainConfig c = cfg;
    c.opponent = opp;
    const EnvConfig e = make_env_config(c);
    const PolicySpec o = parse_policy_spec(opp);
    auto put = [&](const std::string& who, const EvalResult& r) {
      j[opp][who] = {{"episodes", r.episodes},
                     {"mean_return", r.mean_return},
                     {"goal_rate", r.goal_rate},
                     {"behind_striker_rate", r.behind_striker_rate},
                     {"mean_episode_steps", r.mean_episode_steps}};
      if (log)
        log(
            fmt::format("vs {:<8} {:<22} goal rate {:5.1f}% | return {:7.3f} | behind striker "
                        "{:5.1f}% | {:.0f} "
                        "steps",
                        opp, who, 100 * r.goal_rate, r.mean_return, 100 * r.behind_striker_rate,
                        r.mean_episode_steps));
    };
    const uint64_t seed = derive_seed(cfg.seed, SeedUse::evaluation_batch);
    put("agent_deterministic", evaluate(e, role, agent_policy_spec(agent, role_name(role), true), o,
                                        episodes, seed, cfg.threads));
    put("agent_sampled", evaluate(e, role, agent_policy_spec(agent, role_name(role), false), o,
                                  episodes, seed, cfg.threads));
    put("scripted_tracker", evaluate(e, role, scripted_policy_spec(ScriptedKind::tracker), o,
                                     episodes, seed, cfg.threads));
  }
  return j;
}

}  // namespace foos
