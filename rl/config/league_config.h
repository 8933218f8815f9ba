// The league's configuration (docs/league.md lists every key): the ensemble, iterations,
// rollouts per iteration, sweep episodes, opponent selection, seed, threads, and the
// training config every agent trains with.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "rl/config/train_config.h"

namespace foos {

class LeagueConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LeagueConfig {
  std::string preset = "quick";
  int ensemble = 4;                  // n strikers and n goalkeepers
  int iterations = 3;                // N
  int rollouts_per_iteration = 150;  // l, per agent (rollouts of train.rollout_transitions())
  // rollouts the strikers alone train after each iteration's l, against the same opponents
  int striker_extra_rollouts_per_iteration = 0;
  int episodes_per_pair = 100;       // m, of the round-robin sweep (rounded up to even)
  int cross_episodes_per_pair = 50;  // of the cross-iteration tournament (0: none)
  // The strongest opponent is the one with the lowest striker return against it (a
  // goalkeeper) or the highest (a striker): "return", the paper's. "goal_rate" ranks by
  // goals alone: the zero-sum shaping pays a striker that keeps the ball in front of its
  // own rod (docs/league.md, "What the ensembles learned"), which "return" then rewards.
  // "event_return" ranks by the events' return alone (goals, balls behind the striker,
  // fouls), without the shaping.
  std::string selection = "return";
  // Where the strongest opponents come from: "ensemble" (the paper: the other side's current
  // ensemble) or "history" (also every earlier iteration's agents and the scripted ones, the
  // tracker striker and the idle and tracker goalkeepers), against forgetting.
  std::string opponent_pool = "ensemble";
  // k: each learner trains against the k strongest opponents the sweep finds for it (from
  // the pool above), one per environment in turn before the opponent mix's scripted players;
  // 1 is the paper's single strongest opponent. At most the ensemble's n, so that every
  // pool has k candidates.
  int strongest_opponents = 1;
  // h: and h more, drawn uniformly from its other candidates (not among its k strongest),
  // afresh every iteration: the older and weaker play that the strongest k leave out, as
  // fictitious play samples the whole history; in rounds over them when h exceeds them.
  int history_opponents = 0;
  // Scripted players that share each learner's training environments with its chosen
  // opponent, one per environment in turn ("" none): "idle+tracker" makes a striker's
  // environment i play [chosen, idle, tracker][i % 3] (rl/agents/policy.h, MixedPolicy).
  std::string striker_opponent_mix;     // goalkeepers, for the strikers' training
  std::string goalkeeper_opponent_mix;  // strikers, for the goalkeepers' training
  // Where the strikers' training episodes of the iterations start: "alternate" (the game's
  // spawns, both lines) or "striker" (every ball in front of the striker); the keepers'
  // training, the sweeps and the ratings keep the game's.
  std::string striker_training_spawns = "alternate";
  uint64_t seed = 1;
  int threads = 2;
  // Every agent's PPO settings, networks and table (task, opponent and env_task are the
  // league's: each agent plays its rod of the game against a frozen opponent).
  TrainConfig train;
  // The game's rules over the agents' table (train.table): a JSON object of table-config
  // keys (docs/config.md), e.g. {"reward": {"terminal_shaping": "invariant"}}; "{}": the
  // table's own.
  std::string game = "{}";
  // The warm start (docs/league.md, "Warm start"): before iteration 1, the strikers are
  // cloned on demonstrations that foos plan's search finds against scripted goalkeepers
  // (warm_start_spawns striker spawns, up to warm_start_demos_per_spawn scoring sequences
  // each, train.pretrain_epochs passes), then every agent trains warm_start_rollouts
  // rollouts against a scripted opponent. Iteration 0 is the warm-started ensemble.
  bool warm_start = false;
  int warm_start_rollouts = 50;
  // then the strikers alone train this many more rollouts, against the same goalkeepers:
  // a striker needs far more samples than a keeper against scripted opponents
  int warm_start_striker_extra_rollouts = 0;
  int warm_start_spawns = 300;
  int warm_start_demos_per_spawn = 16;
  // reduce every demonstration to the actions its goal needs (foos plan --simplify,
  // rl/search/planner.h): the rest holds the rod still, so a clone can fit them
  bool warm_start_demos_simplify = false;
  std::string warm_start_striker_opponent = "tracker+random";  // the strikers' goalkeeper
  std::string warm_start_goalkeeper_opponent = "tracker";      // the goalkeepers' striker
  // the spawns of the warm start's training: "alternate" (the league's) or "striker"
  std::string warm_start_game_spawns = "alternate";
  // the goalkeepers the search plans against: "tracker", "idle", or both joined by '+'
  // (spawn j is planned against part j mod k); deterministic, so every plan replays
  std::string warm_start_demos_opponent = "tracker";
  // Closed-loop demonstrations (docs/league.md, as in DAgger): after the cloning, this many
  // rounds each play every clone from the warm start's spawns against the demonstrations'
  // keepers, search from the states it reached after each of warm_start_dagger_prefixes
  // steps of every spawn it did not score from (rl/search/planner.h, prefixes), add up to
  // warm_start_dagger_demos_per_state scoring sequences per state to the demonstrations, and
  // clone every striker on all of them for warm_start_dagger_epochs more passes. Each
  // state's search plays warm_start_dagger_population sequences per iteration.
  int warm_start_dagger_rounds = 0;
  std::vector<int> warm_start_dagger_prefixes = {1, 2, 4, 8};
  int warm_start_dagger_demos_per_state = 4;
  int warm_start_dagger_epochs = 30;
  int warm_start_dagger_population = 4096;  // sequences per iteration of each state's search
  // Training-config keys over `train` for the warm start alone (cloning and PPO), a JSON
  // object of PPO and cloning keys only (warm_start_train_keys()); "{}": train's own.
  std::string warm_start_train = "{}";
};

// The training-config keys warm_start_train may set: the optimisation's, never the
// networks', the batch's or the table's, so the agents and the batch stay the league's.
const std::vector<std::string>& warm_start_train_keys();
// The warm start's training config: cfg.train with cfg.warm_start_train over it.
// `source` names the league config in errors (TrainConfigError).
TrainConfig warm_start_train_config(const LeagueConfig& cfg,
                                    const std::string& source = "warm_start_train");

// "quick" (the default: a league that means something in minutes here), "fast" (the
// paper's league shape on the throughput PPO settings, the same samples per agent) or
// "paper" (n = 4, N = 3, l = 1200 rollouts of 2048, m = 100, the paper's PPO settings).
LeagueConfig league_preset(const std::string& name);
const std::vector<std::string>& league_preset_names();
// Keys of a JSON object over `base` ("preset" first, "train" an object of training-config
// keys). Unknown keys and impossible values throw LeagueConfigError naming `source`.
LeagueConfig parse_league_config(const std::string& json_text, const std::string& source,
                                 const LeagueConfig& base);
LeagueConfig load_league_config(const std::string& path, const LeagueConfig& base);
std::string league_config_to_json(const LeagueConfig& cfg);
void validate(const LeagueConfig& cfg, const std::string& source);
// Every key: name, type, range, default, meaning (engine/config_schema.h).
const ConfigSchema<LeagueConfig>& league_config_schema();
// Markdown table of the keys and the presets' values (docs/league.md holds it verbatim).
std::string league_config_reference_markdown();

}  // namespace foos
