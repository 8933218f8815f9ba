#include "rl/config/train_config.h"

#include "engine/config_schema.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

namespace foos {

using json = nlohmann::json;

namespace {

using T = TrainConfig;

// Which rod is trained against what, on which table.
void add_task_keys(ConfigSchema<T>& s) {
  s.text("role", &T::role, {"striker", "goalkeeper"},
         "the rod trained: `striker` (alone in section 4's task, or in the game) or "
         "`goalkeeper` (always in the game); read under its old name `task` too")
      .renamed("task", "role")
      .text("opponent", &T::opponent, {},
            "`default` (the striker: `none`; the goalkeeper: `tracker`), `none` (empty goal, "
            "the striker only), `idle`, `random`, `tracker`, a mixture of those joined by `+` "
            "(`tracker+random`: environment i plays the (i mod k)-th), the path of an agent "
            "checkpoint played frozen, or a mixture with checkpoints among its parts "
            "(`keeper.ckpt+idle`)")
      .boolean("opponent_deterministic", &T::opponent_deterministic,
               "frozen agent opponents take the most likely action instead of sampling")
      .text("env_task", &T::env_task, {"auto", "striker", "game"},
            "engine task: `striker` (section 4 reward and spawns), `game` (section 5 zero-sum "
            "game with the opponent channel) or `auto` (game for the goalkeeper and for a "
            "striker against a checkpoint, else striker)")
      .text("action_space", &T::action_space, {"multi_discrete", "continuous"},
            "`multi_discrete` (bins per axis) or `continuous` (diagonal Gaussian, clipped to "
            "[-1, 1] for the env)")
      .integer("action_bins", &T::action_bins, Range::in(3, 101),
               "bins per axis of the multi-discrete space; odd")
      .text("table", &T::table, {},
            "engine config JSON (see docs/config.md); a relative path is the file beside the "
            "config file that sets it, if there is one, else relative to the current "
            "directory; empty: the default table");
}

// The rollout, PPO's update (SB3's names), the networks and VecNormalize.
void add_ppo_keys(ConfigSchema<T>& s) {
  s.integer("num_envs", &T::num_envs, Range::in(1, 1 << 20), "parallel environments E")
      .integer("n_steps_per_env", &T::n_steps_per_env, Range::at_least(1),
               "steps per environment per rollout (SB3 n_steps); a rollout holds num_envs * "
               "n_steps_per_env transitions, fewer than 2^31")
      .number("learning_rate", &T::learning_rate, Range::above(0), "",
              "Adam learning rate (constant)")
      .integer("minibatch_size", &T::minibatch_size, Range::at_least(1),
               "transitions per gradient step (SB3 batch_size); at most a rollout")
      .integer("n_epochs", &T::n_epochs, Range::at_least(1), "passes over each rollout")
      .number("gamma", &T::gamma, Range::left_open(0, 1), "",
              "discount; also the engine's reward-shaping gamma")
      .number("gae_lambda", &T::gae_lambda, Range::in(0, 1), "", "GAE lambda")
      .number("clip_range", &T::clip_range, Range::above(0), "", "PPO ratio clip epsilon")
      .number("clip_range_vf", &T::clip_range_vf, Range::at_least(0), "",
              "value clip around the old value; 0 disables (SB3 None)")
      .number("ent_coef", &T::ent_coef, Range::at_least(0), "", "entropy coefficient")
      .number("vf_coef", &T::vf_coef, Range::at_least(0), "", "value loss coefficient")
      .number("max_grad_norm", &T::max_grad_norm, Range::above(0), "", "global gradient-norm clip")
      .number("target_kl", &T::target_kl, Range::at_least(0), "",
              "early stop when approx_kl > 1.5 target_kl; 0 disables (SB3 None)")
      .boolean("normalize_advantage", &T::normalize_advantage,
               "per-minibatch advantage normalisation")
      .list("actor_layers", &T::actor_layers, 1, 65536, "",
            "hidden layer widths of the actor (tanh)")
      .list("critic_layers", &T::critic_layers, 1, 65536, "",
            "hidden layer widths of the critic (tanh)")
      .boolean("ortho_init", &T::ortho_init,
               "orthogonal init with SB3's gains (sqrt 2 hidden, 0.01 action head, 1 value head)")
      .number("log_std_init", &T::log_std_init, Range::any(), "",
              "initial log std of the Gaussian head (continuous)")
      .boolean("obs_norm", &T::obs_norm,
               "running observation normalisation (VecNormalize norm_obs)")
      .number("obs_clip", &T::obs_clip, Range::above(0), "", "clip of normalised observations")
      .boolean("reward_norm", &T::reward_norm,
               "reward scaling by the running std of the discounted return (VecNormalize "
               "norm_reward)")
      .number("reward_clip", &T::reward_clip, Range::above(0), "", "clip of normalised rewards");
}

// The run's length, seed, threads and files, and the imitation options.
void add_run_keys(ConfigSchema<T>& s) {
  s.integer("samples", &T::samples, Range::at_least(1),
            "total learner transitions to train for (rounded up to whole rollouts)")
      .integer("seed", &T::seed, Range::at_least(0),
               "seed of the environments, the initialisation, sampling and minibatch order")
      .integer("threads", &T::threads, Range::in(1, 1024),
               "worker threads (simulation and the actor/critic update tasks)")
      .integer("checkpoint_every_rollouts", &T::checkpoint_every_rollouts, Range::at_least(0),
               "save DIR/checkpoints/ckpt-N.ckpt every this many rollouts; 0: only the final "
               "DIR/agent.ckpt")
      .integer("checkpoint_keep", &T::checkpoint_keep, Range::at_least(1),
               "periodic checkpoints kept")
      .boolean("record_obs_histograms", &T::record_obs_histograms,
               "record 64-bin histograms over [-1, 1] of every raw observation dimension the "
               "learner sees (kept across --resume) and write DIR/obs_histograms.json (foos "
               "experiment obs-importance, docs/experiments.md)")
      .text("pretrain", &T::pretrain, {},
            "demonstrations file (`foos plan --demos`) to behaviour-clone the fresh agent on "
            "before PPO (docs/training.md, \"Imitation warm start\"); striker only; empty: none")
      .integer("pretrain_epochs", &T::pretrain_epochs, Range::at_least(1),
               "behaviour-cloning passes over the demonstrations")
      .number("pretrain_learning_rate", &T::pretrain_learning_rate, Range::above(0), "",
              "Adam learning rate of the behaviour cloning")
      .integer("pretrain_minibatch_size", &T::pretrain_minibatch_size, Range::at_least(1),
               "demonstrated steps per behaviour-cloning gradient step")
      .integer("sil_updates", &T::sil_updates, Range::in(0, 10000),
               "self-imitation (Oh et al. 2018; docs/training.md, \"Self-imitation\"): gradient "
               "steps of minibatch_size stored steps after each PPO update, pulling towards the "
               "learner's own episodes that paid off where they beat the critic; 0: off (the "
               "paper)")
      .integer("sil_buffer_steps", &T::sil_buffer_steps, Range::at_least(1),
               "self-imitation: steps of paying episodes kept (first in, first out)")
      .number("sil_value_coef", &T::sil_value_coef, Range::at_least(0), "",
              "self-imitation: weight of the critic's term (the paper's 0.01)")
      .number("sil_min_return", &T::sil_min_return, Range::any(), "",
              "self-imitation: episodes kept have a raw return above this (0.5: the striker's "
              "goals)")
      .handled("rollout_transitions", "an integer", "> 0",
               "instead of n_steps_per_env: transitions per rollout over all environments "
               "(num_envs * n_steps_per_env; must divide by num_envs)")
      .handled("preset", "a string", "paper, throughput",
               "start from this preset, then apply the other keys")
      .hint("n_steps",
            "say n_steps_per_env, steps per environment, or rollout_transitions, the total per "
            "rollout")
      .hint("batch_size", "the minibatch size is minibatch_size");
}

// Every key of the training config: parsing, the JSON a run's config.json and its
// checkpoints hold, validation of each value and docs/training.md's table come from it.
// What relates several keys stays in validate().
ConfigSchema<T> make_train_schema() {
  return schema_of_groups<T>(add_task_keys, add_ppo_keys, add_run_keys);
}

}  // namespace

const ConfigSchema<TrainConfig>& train_config_schema() {
  static const ConfigSchema<TrainConfig> s = make_train_schema();
  return s;
}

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
  const json j = parse_config_object<TrainConfigError>(text, source, "training config");
  TrainConfig c = config_start<TrainConfigError>(
      j, base, source, [](const std::string& n) { return train_preset(n); });
  train_config_schema().read<TrainConfigError>(j, c, source);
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

namespace {
std::string train_config_text(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw TrainConfigError(fmt::format("{}: cannot open the training config", path));
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

TrainConfig load_train_config(const std::string& path, const TrainConfig& base) {
  TrainConfig c = parse_train_config(train_config_text(path), path, base);
  if (c.table != base.table) c.table = table_beside_config(c.table, path);
  return c;
}

TrainConfig load_run_train_config(const std::string& path) {
  return parse_train_config(train_config_text(path), path, TrainConfig{});
}

std::string table_beside_config(const std::string& table, const std::string& config_path) {
  namespace fs = std::filesystem;
  if (table.empty() || fs::path(table).is_absolute()) return table;
  const fs::path beside = fs::path(config_path).parent_path() / table;
  std::error_code ec;
  return fs::is_regular_file(beside, ec) ? fs::absolute(beside).lexically_normal().string() : table;
}

std::string train_config_to_json(const TrainConfig& cfg) {
  json j = train_config_schema().write(cfg);
  j["preset"] = cfg.preset;
  return j.dump(2);
}

void validate(const TrainConfig& c, const std::string& source) {
  train_config_schema().check<TrainConfigError>(c, source);  // each key's own range
  auto need = [&](bool ok, const char* key, const std::string& what) {
    if (!ok) throw TrainConfigError(fmt::format("{}: key '{}': {}", source, key, what));
  };
  need(!c.opponent.empty(), "opponent",
       "use default, none, idle, random, tracker or a checkpoint path");
  need(!(c.role == "goalkeeper" && c.opponent == "none"), "opponent",
       "the goalkeeper needs a striker opponent (idle, random, tracker or a checkpoint)");
  need(!(c.role == "goalkeeper" && c.env_task == "striker"), "env_task",
       "the goalkeeper trains in the game task (use auto or game)");
  need(c.action_bins % 2 == 1, "action_bins",
       "must be odd (bin (k-c)/c, c = (bins-1)/2), got " + std::to_string(c.action_bins));
  need(c.rollout_transitions() <= (int64_t(1) << 31) - 1, "n_steps_per_env",
       "num_envs * n_steps_per_env must be < 2^31");
  need(c.minibatch_size <= c.rollout_transitions(), "minibatch_size",
       fmt::format("{} exceeds the rollout's {} transitions", c.minibatch_size,
                   c.rollout_transitions()));
  need(c.pretrain.empty() || c.role == "striker", "pretrain",
       "demonstrations exist for the striker only (foos plan); remove it for the goalkeeper");
}

std::string train_config_reference_markdown() {
  return train_config_schema().reference(
      {{"paper", train_preset("paper")}, {"throughput", train_preset("throughput")}});
}

}  // namespace foos
