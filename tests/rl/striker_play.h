// The section 4.3 striker task and observation histograms of scripted play, shared by the
// tests of the histograms and of the dropout permutation test.
#pragma once

#include <vector>

#include "rl/agents/episode_runner.h"
#include "rl/agents/policy.h"
#include "rl/train/obs_histogram.h"
#include "rl/train/trainer.h"

namespace foos::test {

// The striker task of section 4.3: empty goal, continuous, the players space.
inline EnvConfig striker_env() {
  EnvConfig cfg;
  cfg.task = Task::striker;
  cfg.action_space = ActionSpace::continuous;
  cfg.goalkeeper_present = false;
  cfg.channels = {Channel::own_rod, Channel::player_positions, Channel::ball};
  return cfg;
}

// Histograms of the striker's observations under the scripted random policy.
inline ObsHistograms random_play_histograms(const EnvConfig& cfg, int steps) {
  BatchEnv env(cfg, 16, 3, 1);
  ScriptedPolicy random(ScriptedKind::random, 3);
  EpisodeRunner runner(env, {Match(0, 16).set(Role::striker, &random)});
  runner.reset();
  ObsHistograms h(env.obs_dim(Role::striker));
  std::vector<float> obs(size_t(16) * size_t(h.dims));
  for (int t = 0; t <= steps; ++t) {
    if (t > 0) runner.play_step();
    env.write_observations(Role::striker, obs.data());  // scripted: the runner writes none
    h.add(obs.data(), 16);
  }
  return h;
}

}  // namespace foos::test
