#include "rl/config/league_config.h"

#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace foos {

using json = nlohmann::json;

namespace {

struct Key {
  const char* name;
  const char* doc;
};
template <class C, class F>
void visit(C& c, F&& f) {
  f(Key{"ensemble", "n: strikers and goalkeepers in the ensemble"}, c.ensemble);
  f(Key{"iterations", "N: league iterations (sweep, opponent selection, training)"}, c.iterations);
  f(Key{"rollouts_per_iteration",
        "l: rollouts each agent trains per iteration (of train.num_envs * train.n_steps_per_env "
        "transitions)"},
    c.rollouts_per_iteration);
  f(Key{"episodes_per_pair",
        "m: episodes per striker-goalkeeper pair in the sweep (rounded up "
        "to even: one spawn on each side per environment)"},
    c.episodes_per_pair);
  f(Key{"cross_episodes_per_pair",
        "episodes per pair of the cross-iteration tournament after the last iteration (0: none)"},
    c.cross_episodes_per_pair);
  f(Key{"selection",
        "what makes an opponent the strongest: `return` (the paper: the striker's mean return "
        "in the sweep) or `goal_rate` (goals only; the shaping cannot reward a stalled ball)"},
    c.selection);
  f(Key{"seed", "seed of the agents' initialisation, the sweeps and the training batches"}, c.seed);
  f(Key{"threads", "worker threads (simulation, the agents' updates)"}, c.threads);
}

}  // namespace

const std::vector<std::string>& league_preset_names() {
  static const std::vector<std::string> names = {"quick", "fast", "paper"};
  return names;
}

LeagueConfig league_preset(const std::string& name) {
  LeagueConfig c;
  c.preset = name;
  if (name == "paper") {
    // Table 4 with section 4.4's final choice (lr 3e-4, [128, 128]): rollouts of 2048
    // transitions of one environment, minibatch 64, 10 epochs; l = 1200, m = 100.
    c.train = train_preset("paper");
    c.rollouts_per_iteration = 1200;
  } else if (name == "fast" || name == "quick") {
    // The throughput PPO settings (64 environments x 128 steps = 8192 transitions per rollout,
    // minibatch 1024, 5 epochs, lr 1e-3): 300 of its rollouts are the paper's 1200 x 2048
    // samples per agent and iteration; quick trains half of that (3.5 minutes here).
    c.train = train_preset("throughput");
    c.rollouts_per_iteration = name == "fast" ? 300 : 150;
  } else {
    std::string all;
    for (const auto& n : league_preset_names()) all += (all.empty() ? "" : ", ") + n;
    throw LeagueConfigError(fmt::format("unknown league preset '{}'; use one of {}", name, all));
  }
  c.train.env_task = "game";
  c.train.checkpoint_every_rollouts = 0;
  return c;
}

void validate(const LeagueConfig& c, const std::string& source) {
  auto need = [&](bool ok, const char* key, const std::string& what) {
    if (!ok) throw LeagueConfigError(fmt::format("{}: key '{}': {}", source, key, what));
  };
  need(c.ensemble >= 1 && c.ensemble <= 64, "ensemble", "must be in [1, 64] agents per role");
  need(c.iterations >= 1, "iterations", "must be >= 1");
  need(c.rollouts_per_iteration >= 1, "rollouts_per_iteration", "must be >= 1");
  need(c.selection == "return" || c.selection == "goal_rate", "selection",
       "use return (the paper) or goal_rate, got '" + c.selection + "'");
  need(c.episodes_per_pair >= 1, "episodes_per_pair", "must be >= 1 (the sweep plays each pair)");
  need(c.cross_episodes_per_pair >= 0, "cross_episodes_per_pair", "must be >= 0 (0: none)");
  need(c.threads >= 1 && c.threads <= 1024, "threads", "must be in [1, 1024]");
  need(int64_t(c.ensemble) * 2 * c.train.num_envs <= (1 << 22), "train.num_envs",
       "2 x ensemble x num_envs environments must fit one batch (<= 4194304)");
  try {
    TrainConfig t = c.train;
    t.task = "striker";
    foos::validate(t, source + " (train)");
  } catch (const TrainConfigError& e) {
    throw LeagueConfigError(e.what());
  }
}

LeagueConfig parse_league_config(const std::string& text, const std::string& source,
                                 const LeagueConfig& base) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw LeagueConfigError(fmt::format("{}: not valid JSON: {}", source, e.what()));
  }
  if (!j.is_object())
    throw LeagueConfigError(fmt::format("{}: the league config must be a JSON object", source));
  LeagueConfig c = base;
  if (j.contains("preset")) {
    if (!j["preset"].is_string())
      throw LeagueConfigError(fmt::format("{}: key 'preset' must be a string", source));
    try {
      c = league_preset(j["preset"].get<std::string>());
    } catch (const LeagueConfigError& e) {
      throw LeagueConfigError(fmt::format("{}: key 'preset': {}", source, e.what()));
    }
  }
  std::string names = "preset, train";
  visit(c, [&](const Key& k, auto&) { names += std::string(", ") + k.name; });
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = it.key() == "preset" || it.key() == "train";
    visit(c, [&](const Key& k, auto&) { known |= it.key() == k.name; });
    if (!known)
      throw LeagueConfigError(
          fmt::format("{}: unknown key '{}'; known keys: {}", source, it.key(), names));
  }
  visit(c, [&](const Key& k, auto& v) {
    if (!j.contains(k.name)) return;
    using V = std::decay_t<decltype(v)>;
    const json& x = j[k.name];
    const bool ok = std::is_same_v<V, std::string> ? x.is_string()
                    : std::is_same_v<V, uint64_t>  ? x.is_number_unsigned()
                                                   : x.is_number_integer();
    if (!ok)
      throw LeagueConfigError(fmt::format("{}: key '{}' must be {}, got {}", source, k.name,
                                          std::is_same_v<V, std::string> ? "a string"
                                          : std::is_same_v<V, uint64_t>  ? "an unsigned integer"
                                                                         : "an integer",
                                          x.dump()));
    v = x.get<V>();
  });
  if (j.contains("train")) {
    if (!j["train"].is_object())
      throw LeagueConfigError(fmt::format(
          "{}: key 'train' must be an object of training-config keys (docs/training.md)", source));
    try {
      c.train = parse_train_config(j["train"].dump(), source + " (train)", c.train);
    } catch (const TrainConfigError& e) {
      throw LeagueConfigError(e.what());
    }
  }
  validate(c, source);
  return c;
}

LeagueConfig load_league_config(const std::string& path, const LeagueConfig& base) {
  std::ifstream f(path);
  if (!f) throw LeagueConfigError(fmt::format("{}: cannot open the league config", path));
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_league_config(ss.str(), path, base);
}

std::string league_config_to_json(const LeagueConfig& cfg) {
  LeagueConfig c = cfg;
  json j;
  j["preset"] = c.preset;
  visit(c, [&](const Key& k, auto& v) { j[k.name] = v; });
  j["train"] = json::parse(train_config_to_json(c.train));
  return j.dump(2);
}

}  // namespace foos
