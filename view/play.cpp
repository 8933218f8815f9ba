#include "view/play.h"

#include <fmt/core.h>

#include <fmt/ranges.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>
#include <vector>

#include "engine/scripted_policy.h"
#include "rl/agent.h"
#include "rl/agent_checkpoint.h"
#include "rl/checkpoint_io.h"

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

// A frozen trained agent: it reads the rod's observation from the batch state (the same
// function of the state the trainer's step outputs are) and sets that rod's actions.
class AgentRodPolicy : public RodPolicy {
 public:
  AgentRodPolicy(std::string path, Agent agent, uint64_t seed, bool deterministic)
      : path_(std::move(path)), frozen_(std::move(agent), seed, deterministic) {}
  void act(Role r, BatchEnv& env) override {
    const int E = env.num_envs(), D = env.obs_dim(r);
    if (D != frozen_.obs_dim())
      throw std::invalid_argument(fmt::format("{}: the {} rod observes {} values, the agent {}",
                                              path_, role_name(r), D, frozen_.obs_dim()));
    obs_.resize(size_t(E) * size_t(D));
    env.write_observations(r, obs_.data());
    if (frozen_.agent().spec().net.head == HeadKind::multi_discrete) {
      bins_.resize(size_t(E) * 2);
      frozen_.act(obs_.data(), E, bins_.data(), nullptr);
      env.set_actions_discrete(r, 0, E, bins_.data());
    } else {
      cmd_.resize(size_t(E) * 2);
      frozen_.act(obs_.data(), E, nullptr, cmd_.data());
      env.set_actions_continuous(r, 0, E, cmd_.data());
    }
  }
  std::string name() const override { return path_; }

 private:
  std::string path_;
  FrozenPolicy frozen_;
  std::vector<float> obs_, cmd_;
  std::vector<int32_t> bins_;
};

// The task a checkpoint was trained in: task.mode of the engine config stored in it.
std::string trained_task(const AgentCheckpoint& c, const std::string& path) {
  try {
    return nlohmann::json::parse(c.table_config_json).at("task").at("mode").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw CheckpointError(
        fmt::format("{}: its stored engine config has no task.mode ({}); pass --task striker|game",
                    path, e.what()));
  }
}

// Independent sampling streams for the two rods when agents play stochastically.
constexpr uint64_t kAgentStream[kNumRoles] = {0x676f616c6b656570ull, 0x737472696b657221ull};

}  // namespace

std::unique_ptr<RodPolicy> make_frozen_policy(Agent agent, std::string name, uint64_t seed,
                                              bool deterministic) {
  return std::make_unique<AgentRodPolicy>(std::move(name), std::move(agent), seed, deterministic);
}

bool is_scripted_spec(const std::string& spec) {
  return spec == "none" || is_scripted_policy_name(spec);
}

std::unique_ptr<RodPolicy> make_agent_policy(const std::string& path, Role role,
                                             const EnvConfig& cfg, uint64_t seed,
                                             bool deterministic) {
  const AgentCheckpoint ck = load_agent_checkpoint(path);
  // obs_dim depends on the table (figures per rod) and the channels: ask the engine
  const BatchEnv probe(cfg, 1, seed, 1);
  std::vector<std::string> channels;
  for (Channel c : cfg.effective_channels()) channels.push_back(channel_name(c));
  expect_observation_spec(ck, role_name(role), channels, probe.obs_dim(role), path);
  const bool continuous = cfg.action_space == ActionSpace::continuous;
  expect_action_spec(
      ck, action_space_name(cfg.action_space),
      continuous ? std::vector<int32_t>{2} : std::vector<int32_t>{cfg.action_bins, cfg.action_bins},
      path);
  return std::make_unique<AgentRodPolicy>(path, from_checkpoint(ck, path),
                                          seed ^ kAgentStream[int(role)], deterministic);
}

std::unique_ptr<RodPolicy> make_play_policy(const std::string& spec, Role role,
                                            const EnvConfig& cfg, uint64_t seed) {
  if (is_scripted_spec(spec)) return make_scripted_policy(spec, role, cfg, seed);
  return make_agent_policy(spec, role, cfg, seed, true);
}

EnvConfig play_env_config(const PlayOptions& o) {
  struct Loaded {
    std::string flag, path;
    AgentCheckpoint ckpt;
  };
  std::vector<Loaded> ck;
  for (const auto& [flag, spec] : {std::pair<std::string, std::string>{"--striker", o.striker},
                                   {"--goalkeeper", o.goalkeeper}}) {
    if (is_scripted_spec(spec)) continue;
    if (!std::filesystem::is_regular_file(spec))
      throw std::invalid_argument(
          fmt::format("{} {}: not a policy (idle, random, tracker{}) and no such checkpoint file",
                      flag, spec, flag == "--goalkeeper" ? ", none" : ""));
    ck.push_back({flag, spec, load_agent_checkpoint(spec)});
  }
  // The table: --config when given, else the one the checkpoints were trained on (stored in
  // them), else the default.
  EnvConfig cfg;
  std::string table_source = "default table";
  if (!o.config.empty()) {
    cfg = load_config(o.config);
    table_source = o.config;
  } else if (!ck.empty()) {
    auto stored = [](const Loaded& l) {
      if (l.ckpt.table_config_json.empty()) return EnvConfig{};  // none stored: the default
      return parse_config(l.ckpt.table_config_json, l.path + " (its stored engine config)");
    };
    cfg = stored(ck[0]);
    table_source = ck[0].path + " (its stored engine config)";
    if (ck.size() == 2) {
      // task, channels and action space are settled below; the physical table must agree
      nlohmann::json a = nlohmann::json::parse(config_to_json(cfg)),
                     b = nlohmann::json::parse(config_to_json(stored(ck[1])));
      for (nlohmann::json* j : {&a, &b}) j->erase("task"), j->erase("observation");
      if (a != b) {
        std::string key;
        for (const auto& [group, values] : a.items())
          for (const auto& [name, v] : values.items())
            if (key.empty() &&
                (!b.contains(group) || !b[group].contains(name) || b[group][name] != v))
              key = group + "." + name;
        throw std::invalid_argument(fmt::format(
            "{} {} and {} {} were trained on different tables ({} differs); pass --config FILE "
            "to play both on one table",
            ck[0].flag, ck[0].path, ck[1].flag, ck[1].path, key.empty() ? "a key" : key));
      }
    }
  }
  std::string task = o.task;
  if (task.empty()) {
    task = ck.empty() ? "striker" : trained_task(ck[0].ckpt, ck[0].path);
    if (ck.size() == 2 && trained_task(ck[1].ckpt, ck[1].path) != task)
      throw std::invalid_argument(fmt::format(
          "{} {} was trained in the {} task, {} {} in the {} task; pass --task striker|game",
          ck[0].flag, ck[0].path, task, ck[1].flag, ck[1].path,
          trained_task(ck[1].ckpt, ck[1].path)));
  }
  cfg.task = task_from_name(task);
  cfg.goalkeeper_present = o.goalkeeper != "none";
  if (ck.size() == 2) {
    const AgentCheckpoint &a = ck[0].ckpt, &b = ck[1].ckpt;
    if (a.channels != b.channels)
      throw std::invalid_argument(fmt::format(
          "{} {} observes [{}], {} {} observes [{}]: both rods of one batch get the same "
          "observation channels; play checkpoints trained with the same channels",
          ck[0].flag, ck[0].path, fmt::join(a.channels, ", "), ck[1].flag, ck[1].path,
          fmt::join(b.channels, ", ")));
    if (a.action_space != b.action_space || a.action_nvec != b.action_nvec)
      throw std::invalid_argument(fmt::format(
          "{} {} acts in {} [{}], {} {} in {} [{}]: both rods of one batch share the action "
          "space; play checkpoints trained with the same one",
          ck[0].flag, ck[0].path, a.action_space, fmt::join(a.action_nvec, ", "), ck[1].flag,
          ck[1].path, b.action_space, fmt::join(b.action_nvec, ", ")));
  }
  if (!ck.empty()) {
    // The environment the checkpoint was trained in: its channels (explicit, so that a
    // striker trained alone keeps observing without the opponent channel in the game task)
    // and its action space. Mismatches the engine cannot express fail in make_agent_policy.
    const AgentCheckpoint& a = ck[0].ckpt;
    cfg.channels.clear();
    for (const std::string& c : a.channels) cfg.channels.push_back(channel_from_name(c));
    if (a.action_space == "continuous") {
      cfg.action_space = ActionSpace::continuous;
    } else if (a.action_space == "multi_discrete" && !a.action_nvec.empty()) {
      cfg.action_space = ActionSpace::multi_discrete;
      cfg.action_bins = a.action_nvec[0];
    }
  }
  validate(cfg, table_source);
  return cfg;
}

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
        "--{} {}: unknown policy; use idle, random or tracker{}, or an agent checkpoint file",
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
  const EnvConfig cfg = play_env_config(o);
  if (cfg.task == Task::game && !cfg.goalkeeper_present)
    throw std::invalid_argument(
        "--task game needs a goalkeeper (idle, random, tracker or a checkpoint), not none");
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
  r.task = task_name(cfg.task);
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
