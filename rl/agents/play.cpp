#include "rl/agents/play.h"

#include <fmt/core.h>

#include <fmt/ranges.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>
#include <vector>

#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/episode_runner.h"
#include "rl/agents/policy_spec.h"
#include "rl/files/checkpoint_io.h"

namespace foos {

namespace {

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

}  // namespace

namespace {

struct Loaded {
  std::string flag, path;
  AgentCheckpoint ckpt;
};

// The checkpoints among the two policies, with the flag that named them.
std::vector<Loaded> loaded_checkpoints(const PlayOptions& o) {
  std::vector<Loaded> ck;
  for (const auto& [flag, spec] : {std::pair<std::string, std::string>{"--striker", o.striker},
                                   {"--goalkeeper", o.goalkeeper}}) {
    PolicySpec p = parse_policy_spec(spec);
    p.load_checkpoint(flag);
    if (p.is_agent()) ck.push_back({flag, spec, *p.loaded});
    for (const PolicySpec& part : p.parts)  // a mixture's agents
      if (part.is_agent()) ck.push_back({flag, part.path, *part.loaded});
  }
  return ck;
}

// The table: --config when given, else the one the checkpoints were trained on (stored in
// them; two must agree), else the default. *source names it.
EnvConfig play_table(const PlayOptions& o, const std::vector<Loaded>& ck, std::string* source) {
  *source = "default table";
  if (!o.config.empty()) {
    *source = o.config;
    return load_config(o.config);
  }
  if (ck.empty()) return EnvConfig{};
  auto stored = [](const Loaded& l) {
    if (l.ckpt.table_config_json.empty()) return EnvConfig{};  // none stored: the default
    return parse_config(l.ckpt.table_config_json, l.path + " (its stored engine config)");
  };
  const EnvConfig cfg = stored(ck[0]);
  *source = ck[0].path + " (its stored engine config)";
  // task, channels and action space are settled by the caller; the physical table must agree
  nlohmann::json a = nlohmann::json::parse(config_to_json(cfg));
  a.erase("task"), a.erase("observation");
  for (size_t i = 1; i < ck.size(); ++i) {
    nlohmann::json b = nlohmann::json::parse(config_to_json(stored(ck[i])));
    b.erase("task"), b.erase("observation");
    if (a == b) continue;
    std::string key;
    for (const auto& [group, values] : a.items())
      for (const auto& [name, v] : values.items())
        if (key.empty() && (!b.contains(group) || !b[group].contains(name) || b[group][name] != v))
          key = group + "." + name;
    throw std::invalid_argument(fmt::format(
        "{} {} and {} {} were trained on different tables ({} differs); pass --config FILE to "
        "play both on one table",
        ck[0].flag, ck[0].path, ck[i].flag, ck[i].path, key.empty() ? "a key" : key));
  }
  return cfg;
}

// The task: --task, else the one the checkpoints were trained in (two must agree).
std::string play_task(const PlayOptions& o, const std::vector<Loaded>& ck) {
  if (!o.task.empty()) return o.task;
  const std::string task = ck.empty() ? "striker" : trained_task(ck[0].ckpt, ck[0].path);
  for (size_t i = 1; i < ck.size(); ++i)
    if (trained_task(ck[i].ckpt, ck[i].path) != task)
      throw std::invalid_argument(fmt::format(
          "{} {} was trained in the {} task, {} {} in the {} task; pass --task striker|game",
          ck[0].flag, ck[0].path, task, ck[i].flag, ck[i].path,
          trained_task(ck[i].ckpt, ck[i].path)));
  return task;
}

// Both rods of one batch share the observation channels and the action space.
void expect_same_spaces(const std::vector<Loaded>& ck) {
  for (size_t i = 1; i < ck.size(); ++i) {
    const AgentCheckpoint &a = ck[0].ckpt, &b = ck[i].ckpt;
    if (a.channels != b.channels)
      throw std::invalid_argument(fmt::format(
          "{} {} observes [{}], {} {} observes [{}]: both rods of one batch get the same "
          "observation channels; play checkpoints trained with the same channels",
          ck[0].flag, ck[0].path, fmt::join(a.channels, ", "), ck[i].flag, ck[i].path,
          fmt::join(b.channels, ", ")));
    if (a.action_space != b.action_space || a.action_nvec != b.action_nvec)
      throw std::invalid_argument(fmt::format(
          "{} {} acts in {} [{}], {} {} in {} [{}]: both rods of one batch share the action "
          "space; play checkpoints trained with the same one",
          ck[0].flag, ck[0].path, a.action_space, fmt::join(a.action_nvec, ", "), ck[i].flag,
          ck[i].path, b.action_space, fmt::join(b.action_nvec, ", ")));
  }
}

}  // namespace

EnvConfig play_env_config(const PlayOptions& o) {
  const std::vector<Loaded> ck = loaded_checkpoints(o);
  std::string table_source;
  EnvConfig cfg = play_table(o, ck, &table_source);
  cfg.task = task_from_name(play_task(o, ck));
  cfg.goalkeeper_present = o.goalkeeper != "none";
  expect_same_spaces(ck);
  if (!ck.empty()) {
    // The environment the checkpoint was trained in: its channels (explicit, so that a
    // striker trained alone keeps observing without the opponent channel in the game task)
    // and its action space. Mismatches the engine cannot express fail in make_policy.
    const AgentCheckpoint& a = ck[0].ckpt;
    cfg.channels.clear();
    for (const std::string& c : a.channels) cfg.channels.push_back(channel_from_name(c));
    // the loader has checked the name and that a multi-discrete agent has its bins
    cfg.action_space = action_space_from_name(a.action_space);
    if (cfg.action_space == ActionSpace::multi_discrete) cfg.action_bins = a.action_nvec[0];
  }
  validate(cfg, table_source);
  return cfg;
}

PlayResult run_play(const PlayOptions& o, const PlayWatcher& watch) {
  if (o.episodes < 1) throw std::invalid_argument("--episodes must be at least 1");
  if (o.envs < 1) throw std::invalid_argument("--envs must be at least 1");
  const EnvConfig cfg = play_env_config(o);
  if (cfg.task == Task::game && !cfg.goalkeeper_present)
    throw std::invalid_argument(
        "--task game needs a goalkeeper (idle, random, tracker or a checkpoint), not none");
  const PolicySpec striker_spec = parse_policy_spec(o.striker);
  if (striker_spec.kind == PolicySpec::Kind::none)
    throw std::invalid_argument(
        "--striker none: the striker needs a policy (idle, random, tracker or a checkpoint)");
  std::unique_ptr<Policy> striker = make_policy(striker_spec, Role::striker, cfg, o.seed);
  std::unique_ptr<Policy> keeper =
      make_policy(parse_policy_spec(o.goalkeeper), Role::goalkeeper, cfg, o.seed);

  BatchEnv env(cfg, o.envs, o.seed, o.threads);
  const int E = o.envs;
  RunnerOptions ropt;
  ropt.final_snapshots = bool(watch);
  // every environment's first ceil(episodes / E) episodes: stopping once N episodes have
  // ended would count the short ones (quick goals) more often than the long ones still
  // running at that moment, and overstate the goal rate
  const long per_env = (o.episodes + E - 1) / E;
  if (per_env > (1L << 30))
    throw std::invalid_argument(fmt::format(
        "--episodes {} over --envs {}: at most 2^30 episodes per environment", o.episodes, E));
  ropt.episodes_per_env = int(per_env);
  EpisodeRunner runner(
      env, {Match(0, E).set(Role::striker, striker.get()).set(Role::goalkeeper, keeper.get())},
      ropt);
  runner.write_observations();
  if (watch) watch(env, nullptr);

  PlayResult r;
  r.task = task_name(cfg.task);
  while (!runner.quota_met()) {
    runner.play_step();
    if (watch) watch(env, runner.final_snapshots());
  }
  r.steps = long(runner.steps());
  r.tally = runner.tally(0);
  wilson_interval(long(r.tally.goals), long(r.tally.episodes), &r.goal_rate_lo, &r.goal_rate_hi);
  return r;
}

}  // namespace foos
