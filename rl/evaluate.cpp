#include "rl/evaluate.h"

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <vector>

namespace foos {

namespace {

class Player {
 public:
  Player(const EvalPlayer& p, Role r, const BatchEnv& env, uint64_t seed)
      : p_(p), role_(r), seed_(seed) {
    const int E = env.num_envs();
    if (p.agent) {
      if (p.agent->spec().net.obs_dim != env.obs_dim(r))
        throw std::invalid_argument(
            "evaluate: the agent's observation size does not match the task's");
      frozen_ = std::make_unique<FrozenPolicy>(*p.agent, seed, p.deterministic);
      obs_.assign(size_t(E) * env.obs_dim(r), 0.0f);
      bins_.assign(size_t(E) * 2, 0);
    }
    cmd_.assign(size_t(E) * 2, 0.0f);
  }
  float* obs() { return frozen_ ? obs_.data() : nullptr; }
  void act(BatchEnv& env) {
    const int E = env.num_envs();
    if (!frozen_) {
      scripted_commands(p_.scripted, role_, env, 0, E, seed_, cmd_.data());
      env.set_commands(role_, 0, E, cmd_.data());
    } else if (frozen_->agent().spec().net.head == HeadKind::multi_discrete) {
      frozen_->act(obs_.data(), E, bins_.data(), nullptr);
      env.set_actions_discrete(role_, 0, E, bins_.data());
    } else {
      frozen_->act(obs_.data(), E, nullptr, cmd_.data());
      env.set_actions_continuous(role_, 0, E, cmd_.data());
    }
  }

 private:
  EvalPlayer p_;
  Role role_;
  uint64_t seed_;
  std::unique_ptr<FrozenPolicy> frozen_;
  AlignedVector<float> obs_, cmd_;
  AlignedVector<int32_t> bins_;
};

}  // namespace

EvalResult evaluate(const EnvConfig& cfg, Role role, const EvalPlayer& player,
                    const std::optional<EvalPlayer>& opponent, int episodes, uint64_t seed,
                    int threads) {
  if (episodes < 1) throw std::invalid_argument("evaluate: episodes must be >= 1");
  const int E = std::min(episodes, 256);
  const int per_env = (episodes + E - 1) / E;
  BatchEnv env(cfg, E, seed, threads);
  Player me(player, role, env, seed ^ 0x1234);
  std::optional<Player> opp;
  if (opponent) opp.emplace(*opponent, other(role), env, seed ^ 0x5678);
  float* obs[kNumRoles] = {nullptr, nullptr};
  obs[int(role)] = me.obs();
  if (opp) obs[int(other(role))] = opp->obs();
  env.reset(obs[0], obs[1]);
  std::vector<float> rew(E);
  std::vector<uint8_t> term(E), trunc(E), ev(E);
  std::vector<int> done_count(E, 0);
  std::vector<double> ret(E, 0), steps(E, 0);
  EvalResult r;
  double rsum = 0, ssum = 0;
  int64_t goals = 0, behind = 0;
  int remaining = E;
  StepOutputs out;
  out.obs[0] = obs[0];
  out.obs[1] = obs[1];
  out.reward[int(role)] = rew.data();
  out.terminated = term.data();
  out.truncated = trunc.data();
  out.events = ev.data();
  while (remaining > 0) {
    me.act(env);
    if (opp) opp->act(env);
    env.step(out);
    for (int e = 0; e < E; ++e) {
      if (done_count[e] >= per_env) continue;
      ret[e] += rew[e];
      steps[e] += 1;
      if (term[e] || trunc[e]) {
        r.episodes += 1;
        rsum += ret[e];
        ssum += steps[e];
        goals += (ev[e] & kEventGoal) ? 1 : 0;
        behind += (ev[e] & kEventBehindStriker) ? 1 : 0;
        ret[e] = steps[e] = 0;
        if (++done_count[e] == per_env) --remaining;
      }
    }
  }
  r.mean_return = rsum / r.episodes;
  r.mean_episode_steps = ssum / r.episodes;
  r.goal_rate = double(goals) / r.episodes;
  r.behind_striker_rate = double(behind) / r.episodes;
  return r;
}

}  // namespace foos
