#include "rl/config/train_config.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

namespace foos {

using json = nlohmann::json;

namespace {

// The single list of keys: parse, dump and the markdown reference all come from it.
struct KeyDoc {
  const char* name;
  const char* doc;
};

template <class F>
void visit(TrainConfig& c, F&& f) {
  f(KeyDoc{"task",
           "`striker` (section 4 single-agent task) or `goalkeeper` (the game task from the "
           "keeper's side)"},
    c.task);
  f(KeyDoc{"opponent",
           "`default` (striker task: `none`; goalkeeper task: `tracker`), `none` (empty goal, "
           "striker task only), `idle`, `random`, `tracker`, a mixture of those joined by `+` "
           "(`tracker+random`: environment i plays the (i mod k)-th), or the path of an agent "
           "checkpoint played frozen"},
    c.opponent);
  f(KeyDoc{"opponent_deterministic",
           "frozen agent opponents take the most likely action instead of sampling"},
    c.opponent_deterministic);
  f(KeyDoc{"env_task",
           "engine task: `striker` (section 4 reward and spawns), `game` (section 5 zero-sum game "
           "with the opponent channel) or `auto` (game for the goalkeeper and for a striker "
           "against a checkpoint, else striker)"},
    c.env_task);
  f(KeyDoc{"action_space",
           "`multi_discrete` (bins per axis) or `continuous` (diagonal Gaussian, clipped to [-1, "
           "1] for the env)"},
    c.action_space);
  f(KeyDoc{"action_bins", "bins per axis of the multi-discrete space (odd, >= 3)"}, c.action_bins);
  f(KeyDoc{"table", "engine config JSON (see docs/config.md); empty: the default table"}, c.table);
  f(KeyDoc{"num_envs", "parallel environments E"}, c.num_envs);
  f(KeyDoc{"n_steps_per_env",
           "steps per environment per rollout (SB3 n_steps); a rollout holds num_envs * "
           "n_steps_per_env transitions"},
    c.n_steps_per_env);
  f(KeyDoc{"learning_rate", "Adam learning rate (constant)"}, c.learning_rate);
  f(KeyDoc{"minibatch_size", "transitions per gradient step (SB3 batch_size)"}, c.minibatch_size);
  f(KeyDoc{"n_epochs", "passes over each rollout"}, c.n_epochs);
  f(KeyDoc{"gamma", "discount; also the engine's reward-shaping gamma"}, c.gamma);
  f(KeyDoc{"gae_lambda", "GAE lambda"}, c.gae_lambda);
  f(KeyDoc{"clip_range", "PPO ratio clip epsilon"}, c.clip_range);
  f(KeyDoc{"clip_range_vf", "value clip around the old value; 0 disables (SB3 None)"},
    c.clip_range_vf);
  f(KeyDoc{"ent_coef", "entropy coefficient"}, c.ent_coef);
  f(KeyDoc{"vf_coef", "value loss coefficient"}, c.vf_coef);
  f(KeyDoc{"max_grad_norm", "global gradient-norm clip"}, c.max_grad_norm);
  f(KeyDoc{"target_kl", "early stop when approx_kl > 1.5 target_kl; 0 disables (SB3 None)"},
    c.target_kl);
  f(KeyDoc{"normalize_advantage", "per-minibatch advantage normalisation"}, c.normalize_advantage);
  f(KeyDoc{"actor_layers", "hidden layer widths of the actor (tanh)"}, c.actor_layers);
  f(KeyDoc{"critic_layers", "hidden layer widths of the critic (tanh)"}, c.critic_layers);
  f(KeyDoc{"ortho_init",
           "orthogonal init with SB3's gains (sqrt 2 hidden, 0.01 action head, 1 value head)"},
    c.ortho_init);
  f(KeyDoc{"log_std_init", "initial log std of the Gaussian head (continuous)"}, c.log_std_init);
  f(KeyDoc{"obs_norm", "running observation normalisation (VecNormalize norm_obs)"}, c.obs_norm);
  f(KeyDoc{"obs_clip", "clip of normalised observations"}, c.obs_clip);
  f(KeyDoc{"reward_norm",
           "reward scaling by the running std of the discounted return (VecNormalize norm_reward)"},
    c.reward_norm);
  f(KeyDoc{"reward_clip", "clip of normalised rewards"}, c.reward_clip);
  f(KeyDoc{"samples", "total learner transitions to train for (rounded up to whole rollouts)"},
    c.samples);
  f(KeyDoc{"seed", "seed of the environments, the initialisation, sampling and minibatch order"},
    c.seed);
  f(KeyDoc{"threads", "worker threads (simulation and the actor/critic update tasks)"}, c.threads);
  f(KeyDoc{"checkpoint_every_rollouts",
           "save DIR/checkpoints/ckpt-N.ckpt every this many rollouts; 0: only the final "
           "DIR/agent.ckpt"},
    c.checkpoint_every_rollouts);
  f(KeyDoc{"checkpoint_keep", "periodic checkpoints kept"}, c.checkpoint_keep);
  f(KeyDoc{"record_obs_histograms",
           "record 64-bin histograms over [-1, 1] of every raw observation dimension the learner "
           "sees (kept across --resume) and write DIR/obs_histograms.json (foos experiment "
           "obs-importance, docs/experiments.md)"},
    c.record_obs_histograms);
  f(KeyDoc{"pretrain",
           "demonstrations file (`foos plan --demos`) to behaviour-clone the fresh agent on "
           "before PPO (docs/training.md, \"Imitation warm start\"); empty: none"},
    c.pretrain);
  f(KeyDoc{"pretrain_epochs", "behaviour-cloning passes over the demonstrations"},
    c.pretrain_epochs);
  f(KeyDoc{"pretrain_learning_rate", "Adam learning rate of the behaviour cloning"},
    c.pretrain_learning_rate);
  f(KeyDoc{"pretrain_minibatch_size", "demonstrated steps per behaviour-cloning gradient step"},
    c.pretrain_minibatch_size);
  f(KeyDoc{"sil_updates",
           "self-imitation (Oh et al. 2018; docs/training.md, \"Self-imitation\"): gradient steps "
           "of minibatch_size stored steps after each PPO update, pulling towards the learner's "
           "own episodes that paid off where they beat the critic; 0: off (the paper)"},
    c.sil_updates);
  f(KeyDoc{"sil_buffer_steps",
           "self-imitation: steps of paying episodes kept (first in, first out)"},
    c.sil_buffer_steps);
  f(KeyDoc{"sil_value_coef", "self-imitation: weight of the critic's term (the paper's 0.01)"},
    c.sil_value_coef);
  f(KeyDoc{"sil_min_return",
           "self-imitation: episodes kept have a raw return above this (0.5: the striker's goals)"},
    c.sil_min_return);
}

template <class V>
const char* type_name() {
  if constexpr (std::is_same_v<V, bool>)
    return "a boolean";
  else if constexpr (std::is_same_v<V, std::string>)
    return "a string";
  else if constexpr (std::is_same_v<V, std::vector<int>>)
    return "an array of integers";
  else if constexpr (std::is_integral_v<V>)
    return "an integer";
  else
    return "a number";
}

template <class V>
bool read_value(const json& j, V& out) {
  if constexpr (std::is_same_v<V, bool>) {
    if (!j.is_boolean()) return false;
    out = j.get<bool>();
  } else if constexpr (std::is_same_v<V, std::string>) {
    if (!j.is_string()) return false;
    out = j.get<std::string>();
  } else if constexpr (std::is_same_v<V, std::vector<int>>) {
    if (!j.is_array()) return false;
    std::vector<int> v;
    for (const auto& e : j) {
      if (!e.is_number_integer()) return false;
      v.push_back(e.get<int>());
    }
    out = v;
  } else if constexpr (std::is_same_v<V, uint64_t>) {
    if (!j.is_number_unsigned()) return false;
    out = j.get<uint64_t>();
  } else if constexpr (std::is_integral_v<V>) {
    if (!j.is_number_integer()) return false;
    out = j.get<V>();
  } else {
    if (!j.is_number()) return false;
    out = j.get<double>();
  }
  return true;
}

}  // namespace

const std::vector<std::string>& train_preset_names() {
  static const std::vector<std::string> names = {"paper", "throughput"};
  return names;
}

TrainConfig train_preset(const std::string& name) {
  TrainConfig c;  // the defaults are the paper preset
  c.preset = name;
  if (name == "paper") return c;
  if (name == "throughput") {
    // Chosen by measurement (docs/training.md, "Presets"): many environments so that the
    // simulator and inference run batched, large minibatches so that the update runs at
    // GEMM speed, fewer epochs per rollout.
    c.num_envs = 64;
    c.n_steps_per_env = 128;
    c.minibatch_size = 1024;
    c.n_epochs = 5;
    c.learning_rate = 1e-3;
    return c;
  }
  std::string all;
  for (const auto& n : train_preset_names()) all += (all.empty() ? "" : ", ") + n;
  throw TrainConfigError(fmt::format("unknown training preset '{}'; use one of {}", name, all));
}

TrainConfig parse_train_config(const std::string& text, const std::string& source,
                               const TrainConfig& base) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw TrainConfigError(fmt::format("{}: not valid JSON: {}", source, e.what()));
  }
  if (!j.is_object())
    throw TrainConfigError(fmt::format("{}: the training config must be a JSON object", source));
  TrainConfig c = base;
  if (j.contains("preset")) {
    if (!j["preset"].is_string())
      throw TrainConfigError(fmt::format("{}: key 'preset' must be a string", source));
    try {
      c = train_preset(j["preset"].get<std::string>());
    } catch (const TrainConfigError& e) {
      throw TrainConfigError(fmt::format("{}: key 'preset': {}", source, e.what()));
    }
  }
  std::set<std::string> known = {"preset", "rollout_transitions"};
  std::string names;
  visit(c, [&](const KeyDoc& k, auto&) {
    known.insert(k.name);
    names += (names.empty() ? "" : ", ") + std::string(k.name);
  });
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!known.count(it.key())) {
      std::string hint;
      if (it.key() == "n_steps")
        hint =
            " (say n_steps_per_env, steps per environment, or rollout_transitions, the total per "
            "rollout)";
      else if (it.key() == "batch_size")
        hint = " (the minibatch size is minibatch_size)";
      throw TrainConfigError(
          fmt::format("{}: unknown key '{}'{}; known keys: preset, rollout_transitions, {}", source,
                      it.key(), hint, names));
    }
  }
  visit(c, [&](const KeyDoc& k, auto& v) {
    if (!j.contains(k.name)) return;
    using V = std::decay_t<decltype(v)>;
    if (!read_value(j[k.name], v))
      throw TrainConfigError(fmt::format("{}: key '{}' must be {}, got {}", source, k.name,
                                         type_name<V>(), j[k.name].dump()));
  });
  if (j.contains("rollout_transitions")) {
    if (!j["rollout_transitions"].is_number_integer())
      throw TrainConfigError(
          fmt::format("{}: key 'rollout_transitions' must be an integer", source));
    const int64_t rt = j["rollout_transitions"].get<int64_t>();
    if (rt <= 0 || rt % c.num_envs != 0)
      throw TrainConfigError(
          fmt::format("{}: rollout_transitions = {} must be a positive multiple of num_envs = {}",
                      source, rt, c.num_envs));
    if (j.contains("n_steps_per_env") && int64_t(c.n_steps_per_env) * c.num_envs != rt)
      throw TrainConfigError(
          fmt::format("{}: rollout_transitions = {} disagrees with num_envs * n_steps_per_env = {} "
                      "* {}; give only one of them",
                      source, rt, c.num_envs, c.n_steps_per_env));
    c.n_steps_per_env = int(rt / c.num_envs);
  }
  validate(c, source);
  return c;
}

TrainConfig load_train_config(const std::string& path, const TrainConfig& base) {
  std::ifstream f(path);
  if (!f) throw TrainConfigError(fmt::format("{}: cannot open the training config", path));
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_train_config(ss.str(), path, base);
}

std::string train_config_to_json(const TrainConfig& cfg) {
  TrainConfig c = cfg;
  json j;
  j["preset"] = c.preset;
  visit(c, [&](const KeyDoc& k, auto& v) { j[k.name] = v; });
  return j.dump(2);
}

void validate(const TrainConfig& c, const std::string& source) {
  auto need = [&](bool ok, const char* key, const std::string& what) {
    if (!ok) throw TrainConfigError(fmt::format("{}: key '{}': {}", source, key, what));
  };
  need(c.task == "striker" || c.task == "goalkeeper", "task",
       "use striker or goalkeeper, got '" + c.task + "'");
  need(!c.opponent.empty(), "opponent",
       "use default, none, idle, random, tracker or a checkpoint path");
  need(!(c.task == "goalkeeper" && c.opponent == "none"), "opponent",
       "the goalkeeper task needs a striker opponent (idle, random, tracker or a checkpoint)");
  need(c.env_task == "auto" || c.env_task == "striker" || c.env_task == "game", "env_task",
       "use auto, striker or game, got '" + c.env_task + "'");
  need(!(c.task == "goalkeeper" && c.env_task == "striker"), "env_task",
       "the goalkeeper trains in the game task (use auto or game)");
  need(c.action_space == "multi_discrete" || c.action_space == "continuous", "action_space",
       "use multi_discrete or continuous, got '" + c.action_space + "'");
  need(c.action_bins >= 3 && c.action_bins % 2 == 1, "action_bins",
       "must be odd and >= 3 (bin (k-c)/c, c = (bins-1)/2)");
  need(c.num_envs >= 1 && c.num_envs <= (1 << 20), "num_envs", "must be in [1, 1048576]");
  need(c.n_steps_per_env >= 1, "n_steps_per_env", "must be >= 1");
  need(c.rollout_transitions() <= (int64_t(1) << 31) - 1, "n_steps_per_env",
       "num_envs * n_steps_per_env must be < 2^31");
  need(c.learning_rate > 0 && std::isfinite(c.learning_rate), "learning_rate", "must be > 0");
  need(c.minibatch_size >= 1, "minibatch_size", "must be >= 1");
  need(c.minibatch_size <= c.rollout_transitions(), "minibatch_size",
       fmt::format("{} exceeds the rollout's {} transitions", c.minibatch_size,
                   c.rollout_transitions()));
  need(c.n_epochs >= 1, "n_epochs", "must be >= 1");
  need(c.gamma > 0 && c.gamma <= 1, "gamma", "must be in (0, 1]");
  need(c.gae_lambda >= 0 && c.gae_lambda <= 1, "gae_lambda", "must be in [0, 1]");
  need(c.clip_range > 0, "clip_range", "must be > 0");
  need(c.clip_range_vf >= 0, "clip_range_vf", "must be >= 0 (0 disables)");
  need(c.ent_coef >= 0 && std::isfinite(c.ent_coef), "ent_coef", "must be >= 0");
  need(c.vf_coef >= 0 && std::isfinite(c.vf_coef), "vf_coef", "must be >= 0");
  need(c.max_grad_norm > 0, "max_grad_norm", "must be > 0");
  need(c.target_kl >= 0, "target_kl", "must be >= 0 (0 disables)");
  for (int w : c.actor_layers)
    need(w >= 1 && w <= 65536, "actor_layers", "widths must be in [1, 65536]");
  for (int w : c.critic_layers)
    need(w >= 1 && w <= 65536, "critic_layers", "widths must be in [1, 65536]");
  need(std::isfinite(c.log_std_init), "log_std_init", "must be finite");
  need(c.obs_clip > 0, "obs_clip", "must be > 0");
  need(c.reward_clip > 0, "reward_clip", "must be > 0");
  need(c.samples >= 1, "samples", "must be >= 1");
  need(c.threads >= 1 && c.threads <= 1024, "threads", "must be in [1, 1024]");
  need(c.checkpoint_every_rollouts >= 0, "checkpoint_every_rollouts", "must be >= 0");
  need(c.checkpoint_keep >= 1, "checkpoint_keep", "must be >= 1");
  need(c.pretrain_epochs >= 1, "pretrain_epochs", "must be >= 1");
  need(c.pretrain_learning_rate > 0 && std::isfinite(c.pretrain_learning_rate),
       "pretrain_learning_rate", "must be > 0");
  need(c.pretrain_minibatch_size >= 1, "pretrain_minibatch_size", "must be >= 1");
  need(c.sil_updates >= 0 && c.sil_updates <= 10000, "sil_updates",
       "must be in [0, 10000] (0 disables self-imitation)");
  need(c.sil_buffer_steps >= 1, "sil_buffer_steps", "must be >= 1");
  need(c.sil_value_coef >= 0 && std::isfinite(c.sil_value_coef), "sil_value_coef", "must be >= 0");
  need(std::isfinite(c.sil_min_return), "sil_min_return", "must be finite");
  need(c.pretrain.empty() || c.task == "striker", "pretrain",
       "demonstrations exist for the striker only (foos plan); remove it for the goalkeeper");
}

std::string train_config_reference_markdown() {
  TrainConfig c = train_preset("paper"), t = train_preset("throughput");
  std::ostringstream o;
  o << "| key | paper | throughput | meaning |\n|---|---|---|---|\n";
  std::vector<std::string> tv;
  visit(t, [&](const KeyDoc&, auto& v) { tv.push_back(json(v).dump()); });
  size_t i = 0;
  visit(c, [&](const KeyDoc& k, auto& v) {
    o << fmt::format("| `{}` | `{}` | `{}` | {} |\n", k.name, json(v).dump(), tv[i++], k.doc);
  });
  o << "| `rollout_transitions` | `2048` | `8192` | alternative to n_steps_per_env: transitions "
       "per rollout over all environments (must divide by num_envs) |\n";
  o << "| `preset` | | | start from this preset, then apply the other keys |\n";
  return o.str();
}

}  // namespace foos
