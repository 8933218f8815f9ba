#include "view/play.h"

#include <fmt/core.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "engine/scripted_policy.h"

namespace foos {

namespace {

class ScriptedRodPolicy : public RodPolicy {
 public:
  ScriptedRodPolicy(ScriptedKind k, uint64_t seed) : kind_(k), seed_(seed) {}
  void act(Role r, BatchEnv& env) override { apply_scripted(kind_, r, env, seed_); }
  std::string name() const override { return scripted_kind_name(kind_); }

 private:
  ScriptedKind kind_;
  uint64_t seed_;
};

}  // namespace

std::unique_ptr<RodPolicy> make_scripted_policy(const std::string& spec, Role role,
                                                const EnvConfig&, uint64_t seed) {
  if (spec == "none") {
    if (role == Role::striker)
      throw std::invalid_argument(
          "--striker none: the striker needs a policy (idle, random, tracker)");
    return nullptr;
  }
  if (!is_scripted_policy_name(spec)) {
    throw std::invalid_argument(fmt::format(
        "--{} {}: unknown policy; use idle, random or tracker{} (trained checkpoints are not "
        "playable yet)",
        role_name(role), spec, role == Role::goalkeeper ? ", or none for an empty goal" : ""));
  }
  return std::make_unique<ScriptedRodPolicy>(scripted_kind_from_name(spec), seed);
}

void wilson_interval(long k, long n, double* lo, double* hi) {
  // Wilson (1927): (p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n).
  if (n <= 0) {
    *lo = 0, *hi = 1;
    return;
  }
  const double z = 1.959963984540054, p = double(k) / double(n), nn = double(n);
  const double denom = 1 + z * z / nn;
  const double centre = (p + z * z / (2 * nn)) / denom;
  const double half = z * std::sqrt(p * (1 - p) / nn + z * z / (4 * nn * nn)) / denom;
  *lo = std::max(0.0, centre - half);
  *hi = std::min(1.0, centre + half);
}

PlayResult run_play(const PlayOptions& o, const PolicyFactory& factory) {
  if (o.episodes < 1) throw std::invalid_argument("--episodes must be at least 1");
  if (o.envs < 1) throw std::invalid_argument("--envs must be at least 1");
  EnvConfig cfg = o.config.empty() ? EnvConfig{} : load_config(o.config);
  cfg.task = task_from_name(o.task);
  cfg.goalkeeper_present = o.goalkeeper != "none";
  if (cfg.task == Task::game && !cfg.goalkeeper_present)
    throw std::invalid_argument(
        "--task game needs a goalkeeper policy (idle, random or tracker), not none");
  std::unique_ptr<RodPolicy> striker = factory(o.striker, Role::striker, cfg, o.seed);
  std::unique_ptr<RodPolicy> keeper = factory(o.goalkeeper, Role::goalkeeper, cfg, o.seed);

  BatchEnv env(cfg, o.envs, o.seed, o.threads);
  const int E = o.envs;
  const size_t n_envs = size_t(E);
  std::vector<float> rew(n_envs, 0.0f);
  std::vector<uint8_t> term(n_envs), trunc(n_envs), events(n_envs);
  std::vector<EnvSnapshot> finals(n_envs);
  StepOutputs out;
  out.reward[int(Role::striker)] = rew.data();
  out.terminated = term.data();
  out.truncated = trunc.data();
  out.events = events.data();

  std::unique_ptr<ReplayRecorder> rec;
  if (!o.record.empty()) {
    if (o.record_envs < 1 || o.record_envs > E)
      throw std::invalid_argument(
          fmt::format("--record-envs {} must be in 1..--envs ({})", o.record_envs, E));
    std::vector<int> ids;
    for (int i = 0; i < o.record_envs; ++i) ids.push_back(i);
    rec = std::make_unique<ReplayRecorder>(env, ids, 0, o.striker, o.goalkeeper, o.seed);
    out.final_snapshots = finals.data();
    rec->record(env);
  }

  PlayResult r;
  std::vector<double> ret(n_envs, 0.0);
  std::vector<long> len(n_envs, 0);
  double return_sum = 0;
  long length_sum = 0;
  while (r.episodes < o.episodes) {
    striker->act(Role::striker, env);
    if (keeper) keeper->act(Role::goalkeeper, env);
    env.step(out);
    ++r.steps;
    for (int i = 0; i < E; ++i) {
      ret[size_t(i)] += rew[size_t(i)];
      len[size_t(i)] += 1;
      if (!(term[size_t(i)] || trunc[size_t(i)])) continue;
      const uint8_t ev = events[size_t(i)];
      r.episodes += 1;
      r.goals += (ev & kEventGoal) != 0;
      r.behind_striker += (ev & kEventBehindStriker) != 0;
      r.stopped += (ev & kEventStopped) != 0;
      r.timeouts += (ev & kEventTimeout) != 0;
      return_sum += ret[size_t(i)];
      length_sum += len[size_t(i)];
      ret[size_t(i)] = 0;
      len[size_t(i)] = 0;
    }
    if (rec) rec->record(env, finals.data());
  }
  const double n = double(r.episodes);
  r.mean_return = return_sum / n;
  r.mean_episode_steps = double(length_sum) / n;
  r.goal_rate = double(r.goals) / n;
  r.behind_striker_rate = double(r.behind_striker) / n;
  wilson_interval(r.goals, r.episodes, &r.goal_rate_lo, &r.goal_rate_hi);
  if (rec) {
    r.replay = rec->take();
    save_replay(o.record, *r.replay);
  }
  return r;
}

}  // namespace foos
