#include "view/record_rollout.h"

#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <vector>

#include "rl/agents/agent_policy.h"
#include "rl/agents/episode_runner.h"
#include "rl/nets/seeds.h"

namespace foos {

Replay record_rollout(const Trainer& tr, const std::optional<AgentCheckpoint>& opponent_ckpt,
                      int64_t rollout, int envs) {
  const TrainConfig& cfg = tr.config();
  const Role role = tr.role(), orole = other(role);
  const uint64_t seed = derive_seed(cfg.seed, SeedUse::recording);
  BatchEnv env(tr.env_config(), envs, seed, 1);
  const std::string me_name = fmt::format("{} (rollout {})", role_name(role), rollout);
  AgentPolicy me(tr.agent(), me_name, seed, true);
  PolicySpec os = resolve_setup(cfg).opponent;
  if (opponent_ckpt) os.loaded = std::make_shared<const AgentCheckpoint>(*opponent_ckpt);
  std::unique_ptr<Policy> them = make_policy(os, orole, tr.env_config(), seed);
  const std::string them_name = them ? them->name() : "none";
  Match m(0, envs);
  m.set(role, &me);
  m.set(other(role), them.get());
  RunnerOptions opt;
  opt.final_snapshots = true;
  EpisodeRunner runner(env, {m}, opt);
  runner.write_observations();
  std::vector<int> ids;
  for (int i = 0; i < envs; ++i) ids.push_back(i);
  ReplayRecorder rec(env, ids, 1, role == Role::striker ? me_name : them_name,
                     role == Role::striker ? them_name : me_name, seed);
  rec.record(env);
  // every episode ends by the time limit at the latest
  const int max_steps = env.config().table.max_episode_steps() + 1;
  for (int t = 0; t < max_steps && !rec.done(); ++t) {
    runner.play_step();
    rec.record(env, runner.final_snapshots());
  }
  return rec.take();
}

std::string save_rollout_replay(const Trainer& tr,
                                const std::optional<AgentCheckpoint>& opponent_ckpt,
                                const std::string& dir, int64_t rollout, int envs) {
  namespace fs = std::filesystem;
  const fs::path replays = fs::path(dir) / "replays";
  fs::create_directories(replays);
  const std::string path = (replays / fmt::format("rollout-{:06}.foosreplay", rollout)).string();
  save_replay(path, record_rollout(tr, opponent_ckpt, rollout, envs));
  return path;
}

}  // namespace foos
