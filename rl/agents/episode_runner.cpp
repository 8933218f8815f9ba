#include "rl/agents/episode_runner.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace foos {

struct EpisodeRunner::Arena {
  explicit Arena(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

EpisodeRunner::EpisodeRunner(BatchEnv& env, std::vector<Match> matches, RunnerOptions opt)
    : env_(env), matches_(std::move(matches)), opt_(opt) {
  const int E = env.num_envs();
  if (opt_.episodes_per_env < 0)
    throw std::invalid_argument("episode runner: episodes_per_env must be >= 0");
  match_of_.assign(size_t(E), -1);
  for (size_t m = 0; m < matches_.size(); ++m) {
    const Match& mt = matches_[m];
    if (mt.begin < 0 || mt.count < 1 || mt.begin + mt.count > E)
      throw std::invalid_argument(fmt::format(
          "episode runner: match {} covers environments [{}, {}) outside the batch of {}", m,
          mt.begin, mt.begin + mt.count, E));
    for (int e = mt.begin; e < mt.begin + mt.count; ++e) {
      if (match_of_[size_t(e)] >= 0)
        throw std::invalid_argument(fmt::format(
            "episode runner: environment {} is in matches {} and {}", e, match_of_[size_t(e)], m));
      match_of_[size_t(e)] = int(m);
    }
    // group the slices of each (policy, rod), in match order
    for (Role r : {Role::striker, Role::goalkeeper}) {
      Policy* p = mt.of(r);
      if (!p) continue;
      auto g = std::find_if(groups_.begin(), groups_.end(),
                            [&](const Group& x) { return x.policy == p && x.role == r; });
      if (g == groups_.end()) g = groups_.insert(groups_.end(), Group{p, r, {}, {}, 0, {}, {}, {}});
      g->slices.push_back({mt.begin, mt.count});
      g->match_ids.push_back(int(m));
      g->rows += mt.count;
    }
  }
  // the runner's buffers: observations only for rods that some policy observes
  bool observed[kNumRoles] = {false, false};
  for (Group& g : groups_) {
    total_rows_ += g.rows;
    g.actions.assign(size_t(g.rows) * 2, 0.0f);
    g.bins.assign(size_t(g.rows) * 2, 0);
    if (g.policy->needs_observations()) {
      observed[int(g.role)] = true;
      if (g.slices.size() > 1) g.gather_obs.assign(size_t(g.rows) * env.obs_dim(g.role), 0.0f);
    }
  }
  for (int r = 0; r < kNumRoles; ++r) {
    if (observed[r]) obs_[r].assign(size_t(E) * env.obs_dim(Role(r)), 0.0f);
    reward_[r].assign(size_t(E), 0.0f);
    ep_return_[r].assign(size_t(E), 0.0);
  }
  if (groups_.size() > 1 && env.threads() > 1) arena_ = std::make_shared<Arena>(env.threads());
  terminated_.assign(size_t(E), 0);
  truncated_.assign(size_t(E), 0);
  events_.assign(size_t(E), 0);
  if (opt_.final_snapshots) finals_.resize(size_t(E));
  ep_steps_.assign(size_t(E), 0);
  done_count_.assign(size_t(E), 0);
  tallies_.assign(matches_.size(), EpisodeTally{});
  reward_sums_.assign(matches_.size(), {0.0, 0.0});
  for (const Match& mt : matches_) remaining_ += opt_.episodes_per_env > 0 ? mt.count : 0;
  for (int r = 0; r < kNumRoles; ++r) cur_.obs[r] = obs_[r].empty() ? nullptr : obs_[r].data();
}

void EpisodeRunner::reset(float* obs_goalkeeper, float* obs_striker) {
  float* into[kNumRoles] = {obs_goalkeeper, obs_striker};
  for (int r = 0; r < kNumRoles; ++r)
    cur_.obs[r] = into[r] ? into[r] : (obs_[r].empty() ? nullptr : obs_[r].data());
  env_.reset(cur_.obs[0], cur_.obs[1]);
}

void EpisodeRunner::write_observations() {
  for (int r = 0; r < kNumRoles; ++r)
    if (!obs_[r].empty()) env_.write_observations(Role(r), obs_[r].data());
}

void EpisodeRunner::act(const float* obs_goalkeeper, const float* obs_striker) {
  const float* given[kNumRoles] = {obs_goalkeeper, obs_striker};
  // Policies act in parallel when there is enough work to share (each writes only its own
  // environments' actions, and none reads another's); the result is the same either way.
  if (arena_ && total_rows_ >= kParallelRows) {
    arena_->arena.execute([&] {
      tbb::parallel_for(size_t(0), groups_.size(), [&](size_t k) { act_group(groups_[k], given); });
    });
  } else {
    for (Group& g : groups_) act_group(g, given);
  }
}

void EpisodeRunner::act_group(Group& g, const float* const given[kNumRoles]) {
  const int r = int(g.role), D = env_.obs_dim(g.role);
  const float* obs = nullptr;
  if (const float* own = g.policy->own_observations()) {
    if (g.slices.size() != 1)
      throw std::logic_error(
          fmt::format("episode runner: {} keeps its own observations, so it plays one slice only",
                      g.policy->name()));
    obs = own;
  } else if (g.policy->needs_observations()) {
    const float* all = given[r] ? given[r] : cur_.obs[r];
    if (!all)
      throw std::logic_error(
          fmt::format("episode runner: no observations for the {} rod", role_name(g.role)));
    if (g.slices.size() == 1) {
      obs = all + size_t(g.slices[0].begin) * D;
    } else {
      // one forward pass over every environment the policy plays
      float* dst = g.gather_obs.data();
      for (const EnvSlice& s : g.slices) {
        std::memcpy(dst, all + size_t(s.begin) * D, sizeof(float) * size_t(s.count) * D);
        dst += size_t(s.count) * D;
      }
      obs = g.gather_obs.data();
    }
  }
  const ActRequest req{env_, g.role, g.slices, g.rows, obs};
  g.policy->act(req, g.bins.data(), g.actions.data());
  size_t row = 0;
  for (const EnvSlice& s : g.slices) {
    switch (g.policy->action_kind()) {
      case ActionKind::bins:
        env_.set_actions_discrete(g.role, s.begin, s.count, &g.bins[row * 2]);
        break;
      case ActionKind::continuous:
        env_.set_actions_continuous(g.role, s.begin, s.count, &g.actions[row * 2]);
        break;
      case ActionKind::commands:
        env_.set_commands(g.role, s.begin, s.count, &g.actions[row * 2]);
        break;
    }
    row += size_t(s.count);
  }
}

void EpisodeRunner::step(const StepOutputs& into) {
  StepOutputs out;
  for (int r = 0; r < kNumRoles; ++r) {
    out.obs[r] = into.obs[r] ? into.obs[r] : (obs_[r].empty() ? nullptr : obs_[r].data());
    out.reward[r] = into.reward[r] ? into.reward[r] : reward_[r].data();
    out.final_obs[r] = into.final_obs[r];
  }
  out.terminated = into.terminated ? into.terminated : terminated_.data();
  out.truncated = into.truncated ? into.truncated : truncated_.data();
  out.events = into.events ? into.events : events_.data();
  out.final_snapshots =
      into.final_snapshots ? into.final_snapshots : (finals_.empty() ? nullptr : finals_.data());
  env_.step(out);
  cur_ = out;
  ++steps_;
  tally_step();
}

void EpisodeRunner::tally_step() {
  ended_.clear();
  const float* rew[kNumRoles] = {cur_.reward[0], cur_.reward[1]};
  for (size_t m = 0; m < matches_.size(); ++m) {
    const Match& mt = matches_[m];
    EpisodeTally& tally = tallies_[m];
    auto& sums = reward_sums_[m];
    const int quota = opt_.episodes_per_env;
    for (int e = mt.begin; e < mt.begin + mt.count; ++e) {
      const size_t i = size_t(e);
      if (quota > 0 && done_count_[i] >= quota) continue;
      for (int r = 0; r < kNumRoles; ++r) {
        ep_return_[r][i] += rew[r][i];
        sums[size_t(r)] += rew[r][i];
      }
      ep_steps_[i] += 1;
      if (!(cur_.terminated[i] || cur_.truncated[i])) continue;
      EndedEpisode ep;
      ep.env = e;
      ep.match = int(m);
      ep.events = cur_.events[i];
      for (int r = 0; r < kNumRoles; ++r) ep.returns[r] = ep_return_[r][i], ep_return_[r][i] = 0;
      ep.steps = ep_steps_[i];
      ep_steps_[i] = 0;
      tally.add(ep.events, ep.returns, ep.steps);
      ended_.push_back(ep);
      if (quota > 0 && ++done_count_[i] == quota) --remaining_;
    }
  }
}

EpisodeTally EpisodeRunner::total() const {
  EpisodeTally t;
  for (const EpisodeTally& x : tallies_) t.add(x);
  return t;
}

void EpisodeRunner::clear_tallies() {
  for (EpisodeTally& t : tallies_) t = EpisodeTally{};
  for (auto& s : reward_sums_) s = {0.0, 0.0};
}

EpisodeRunner first_episode_runner(BatchEnv& env, Policy* striker, Policy* goalkeeper) {
  RunnerOptions opt;
  opt.episodes_per_env = 1;
  EpisodeRunner runner(
      env, {Match(0, env.num_envs()).set(Role::striker, striker).set(Role::goalkeeper, goalkeeper)},
      opt);
  runner.reset();
  return runner;
}

}  // namespace foos
