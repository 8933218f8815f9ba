// The training configuration of `foos train` (docs/training.md lists every key).
//
// Layering: a preset ("paper" or "throughput") gives every value; a JSON file (--config)
// overrides any subset; command-line flags override last. Unknown keys, wrong types and
// impossible values throw TrainConfigError naming the file, the key and the fix.
//
// "rollout" vs "n_steps": the paper's rollout is 2048 transitions of ONE environment. Here
// a rollout is num_envs * n_steps_per_env transitions (rollout_transitions); the config
// takes either n_steps_per_env or rollout_transitions (which must then divide by num_envs).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace foos {

class TrainConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TrainConfig {
  std::string preset = "paper";  // which preset the values started from (informational)
  // task
  std::string role = "striker";      // striker | goalkeeper: the rod trained
  std::string opponent = "default";  // default | none | idle | random | tracker | path.ckpt
  bool opponent_deterministic = false;
  std::string env_task = "auto";  // auto | striker | game: the engine's task (see docs)  // frozen
                                  // agent opponents: argmax / mean actions
  std::string action_space = "multi_discrete";  // multi_discrete | continuous
  int action_bins = 11;                         // bins per axis (multi_discrete)
  std::string table;                            // engine config JSON ("" = default table)
  // rollout
  int num_envs = 1;
  int n_steps_per_env = 2048;  // rollout_transitions = num_envs * n_steps_per_env
  // PPO (SB3 names)
  double learning_rate = 3e-4;
  int minibatch_size = 64;  // SB3 batch_size
  int n_epochs = 10;
  double gamma = 0.99;
  double gae_lambda = 0.95;
  double clip_range = 0.2;
  double clip_range_vf = 0.2;  // 0: off (SB3 None)
  double ent_coef = 0.01;
  double vf_coef = 0.5;
  double max_grad_norm = 0.5;
  double target_kl = 0.0;  // 0: off (SB3 None)
  bool normalize_advantage = true;
  // networks
  std::vector<int> actor_layers = {128, 128};
  std::vector<int> critic_layers = {128, 128};
  bool ortho_init = true;
  double log_std_init = 0.0;
  // VecNormalize
  bool obs_norm = true;
  double obs_clip = 10.0;
  bool reward_norm = false;
  double reward_clip = 10.0;
  // run
  int64_t samples = 2160000;  // total environment transitions of the learner
  uint64_t seed = 0;
  int threads = 2;
  int checkpoint_every_rollouts = 100;  // 0: only the final checkpoint
  int checkpoint_keep = 3;
  // per-dimension histograms of the raw observations the learner sees, kept in the trainer
  // state and written to DIR/obs_histograms.json (the dropout permutation test,
  // docs/experiments.md)
  bool record_obs_histograms = false;
  // imitation warm start (rl/train/pretrain.h)
  std::string pretrain;  // demonstrations file; "" = none
  int pretrain_epochs = 30;
  double pretrain_learning_rate = 1e-3;
  int pretrain_minibatch_size = 256;
  // self-imitation (rl/train/self_imitation.h): gradient steps on the learner's own episodes that
  // paid off, after each PPO update; 0 = off (the paper)
  int sil_updates = 0;
  int sil_buffer_steps = 50000;
  double sil_value_coef = 0.01;
  double sil_min_return = 0.5;

  int64_t rollout_transitions() const { return int64_t(num_envs) * n_steps_per_env; }
};

// "paper" (Table 4 with section 4.4's final choice) or "throughput".
TrainConfig train_preset(const std::string& name);
const std::vector<std::string>& train_preset_names();

// Applies the keys of a JSON object on top of `base`. `source` names the file in errors.
// A "preset" key, if present, must come from train_preset_names() and is applied first.
TrainConfig parse_train_config(const std::string& json_text, const std::string& source,
                               const TrainConfig& base);
// A file's relative `table` path (the key set in the file at `path`) names a file beside it:
// it is resolved against the file's folder when that table exists there, and otherwise
// stays relative to the current directory (as before 2026-12-24), so old configs still run.
TrainConfig load_train_config(const std::string& path, const TrainConfig& base);
// A run folder's own config.json as foos train wrote it: its paths stay as recorded (no
// table rule), so a resumed run plays the table it started with.
TrainConfig load_run_train_config(const std::string& path);
// `table` as a config file at `config_path` that set it means it (load_train_config's rule).
std::string table_beside_config(const std::string& table, const std::string& config_path);
// Every key with its value (round-trips through parse_train_config).
std::string train_config_to_json(const TrainConfig& cfg);
// Throws TrainConfigError naming `source` and the first impossible value.
void validate(const TrainConfig& cfg, const std::string& source);
// Every key: name, type, range, default, meaning (engine/config_schema.h).
template <class C>
class ConfigSchema;
const ConfigSchema<TrainConfig>& train_config_schema();
// Markdown table of the keys (docs/training.md holds it verbatim).
std::string train_config_reference_markdown();

}  // namespace foos
