#include "rl/config/league_config.h"

#include "engine/config_schema.h"
#include "engine/scripted_policy.h"
#include "engine/table.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace foos {

using json = nlohmann::json;

namespace {

using L = LeagueConfig;

// Every key of the league config (docs/league.md holds its reference); `train` is an
// object of training-config keys read by parse_train_config (presets and
// rollout_transitions included).
ConfigSchema<L> make_league_schema() {
  ConfigSchema<L> s;
  s.handled("preset", "a string", "quick, fast, paper",
            "start from this preset, then apply the other keys")
      .integer("ensemble", &L::ensemble, Range::in(1, 64),
               "n: strikers and goalkeepers in the ensemble")
      .integer("iterations", &L::iterations, Range::at_least(1),
               "N: league iterations (sweep, opponent selection, training)")
      .integer("rollouts_per_iteration", &L::rollouts_per_iteration, Range::at_least(1),
               "l: rollouts each agent trains per iteration (of train.num_envs * "
               "train.n_steps_per_env transitions)")
      .integer("striker_extra_rollouts_per_iteration", &L::striker_extra_rollouts_per_iteration,
               Range::at_least(0),
               "rollouts the strikers alone train after each iteration's "
               "`rollouts_per_iteration`, against the same opponents on the same spawns; the "
               "goalkeepers wait (docs/league.md, \"Where the strikers fall short\")")
      .integer("episodes_per_pair", &L::episodes_per_pair, Range::at_least(1),
               "m: episodes per striker-goalkeeper pair in the sweep (rounded up to even: one "
               "spawn on each side per environment)")
      .integer("cross_episodes_per_pair", &L::cross_episodes_per_pair, Range::at_least(0),
               "episodes per pair of the cross-iteration tournament after the last iteration "
               "(0: none)")
      .text("selection", &L::selection, {"return", "goal_rate", "event_return"},
            "what makes an opponent the strongest in the sweep: `return` (the paper: the "
            "striker's mean return, shaping included), `goal_rate` (goals alone) or "
            "`event_return` (the events' rewards alone: goals, balls behind the striker, "
            "fouls), so that the zero-sum shaping's reward for a stalled ball cannot make a "
            "striker look strong (docs/league.md)")
      .text("opponent_pool", &L::opponent_pool, {"ensemble", "history"},
            "where the strongest opponent is chosen from: `ensemble` (the paper: the other "
            "side's current agents) or `history` (also every earlier iteration's agents, the "
            "`tracker` striker and the `idle` and `tracker` goalkeepers: what an iteration "
            "learned against older play is not forgotten; docs/league.md)")
      .integer("strongest_opponents", &L::strongest_opponents, Range::in(1, 64),
               "k: each learner trains against the k strongest opponents the sweep found for "
               "it in the pool, one per environment in turn (then the opponent mix's scripted "
               "players): a striker's environment i plays [1st, 2nd, idle, tracker][i mod 4] "
               "with k = 2 and `idle+tracker`; 1: the strongest alone (the paper); at most "
               "`ensemble`")
      .integer("history_opponents", &L::history_opponents, Range::in(0, 63),
               "h: each learner also trains against h more opponents, drawn uniformly from "
               "its other candidates (not among its k strongest) afresh every iteration, after "
               "the strongest in its environments: the older and weaker play the strongest "
               "leave out, as fictitious play samples the history; without replacement, in "
               "rounds when h exceeds the other candidates; 0: none (the paper)")
      .text("striker_opponent_mix", &L::striker_opponent_mix, {},
            "scripted goalkeepers that share every striker's training environments with its "
            "chosen opponent, one per environment in turn: `idle+tracker` makes environment i "
            "play [chosen, idle, tracker][i mod 3]; empty: the chosen opponent alone (the paper)")
      .text("goalkeeper_opponent_mix", &L::goalkeeper_opponent_mix, {},
            "scripted strikers that share every goalkeeper's training environments with its "
            "chosen opponent, in the same way (e.g. `tracker`); empty: the chosen opponent alone")
      .text("striker_training_spawns", &L::striker_training_spawns, {"alternate", "striker"},
            "where the strikers' training episodes of the iterations start: `alternate` (the "
            "game's spawns, half of them at the keeper's feet) or `striker` (every ball in "
            "front of the striker); the keepers' training, the sweeps and the ratings keep "
            "the game's")
      .boolean("warm_start", &L::warm_start,
               "before iteration 1: clone the strikers on the search's demonstrations against "
               "scripted goalkeepers (`warm_start_demos_opponent`), then train every agent "
               "against a scripted opponent "
               "(docs/league.md, \"Warm start\"); iteration 0 is that ensemble")
      .integer("warm_start_rollouts", &L::warm_start_rollouts, Range::at_least(0),
               "rollouts each agent trains in the warm start (of train.num_envs * "
               "train.n_steps_per_env transitions)")
      .integer("warm_start_striker_extra_rollouts", &L::warm_start_striker_extra_rollouts,
               Range::at_least(0),
               "rollouts the strikers alone train in the warm start after those, against "
               "`warm_start_striker_opponent` on the same spawns; the goalkeepers wait")
      .integer("warm_start_spawns", &L::warm_start_spawns, Range::in(1, 100000),
               "striker spawns the warm start's search plans from (foos plan --spawns)")
      .integer("warm_start_demos_per_spawn", &L::warm_start_demos_per_spawn, Range::in(1, 4096),
               "scoring sequences kept per spawn as demonstrations (foos plan "
               "--demos-per-spawn)")
      .boolean("warm_start_demos_simplify", &L::warm_start_demos_simplify,
               "reduce every demonstration to the actions its goal needs, the others holding "
               "the rod still, so that a clone can fit them (foos plan --simplify)")
      .text("warm_start_striker_opponent", &L::warm_start_striker_opponent, {},
            "the goalkeeper the strikers train against in the warm start: a scripted kind or "
            "mixture (`tracker+random`), or a checkpoint")
      .text("warm_start_goalkeeper_opponent", &L::warm_start_goalkeeper_opponent, {},
            "the striker the goalkeepers train against in the warm start")
      .text("warm_start_game_spawns", &L::warm_start_game_spawns, {"alternate", "striker"},
            "where the warm start's training episodes start: `alternate` (as the league's "
            "game) or `striker` (every ball in front of the striker: twice the strikers' "
            "samples of their own spawns; the keepers learn to stop its shots)")
      .text("warm_start_demos_opponent", &L::warm_start_demos_opponent,
            {"tracker", "idle", "idle+tracker", "tracker+idle"},
            "the goalkeepers the warm start's search plans its demonstrations against: "
            "deterministic scripted keepers, so that every plan replays; with both, spawn j is "
            "planned against part j mod k: the clone sees the keepers it then trains against "
            "(docs/league.md)")
      .integer("warm_start_dagger_rounds", &L::warm_start_dagger_rounds, Range::in(0, 10),
               "closed-loop rounds after the cloning (as in DAgger): play each clone from the "
               "warm start's spawns, search from the states it reached where it did not score, "
               "and clone again on all the demonstrations (docs/league.md, \"Closed-loop "
               "demonstrations\"); 0: none")
      .list("warm_start_dagger_prefixes", &L::warm_start_dagger_prefixes, 1, 30, "",
            "the clone's own steps after which each round searches, per spawn it missed (a "
            "state a clone reached, then planned from)")
      .integer("warm_start_dagger_demos_per_state", &L::warm_start_dagger_demos_per_state,
               Range::in(1, 4096), "scoring sequences kept per searched state")
      .integer("warm_start_dagger_epochs", &L::warm_start_dagger_epochs, Range::in(1, 10000),
               "cloning passes over all the demonstrations after each round")
      .integer("warm_start_dagger_population", &L::warm_start_dagger_population,
               Range::in(2, 65536),
               "sequences per iteration of each closed-loop search (foos plan's population; "
               "the warm start's own search plays 4096)")
      .handled("warm_start_train", "an object", "training-config keys",
               "training-config keys over `train` for the warm start alone (its cloning and "
               "PPO), e.g. `{\"n_epochs\": 20, \"ent_coef\": 0.001}`: only the "
               "optimisation's keys (learning_rate, minibatch_size, n_epochs, ent_coef, "
               "clip_range, clip_range_vf, vf_coef, max_grad_norm, target_kl, gae_lambda, "
               "sil_*, pretrain_*); `{}`: train's own")
      .integer("seed", &L::seed, Range::at_least(0),
               "seed of the agents' initialisation, the sweeps and the training batches")
      .integer("threads", &L::threads, Range::in(1, 1024),
               "worker threads (simulation, the agents' updates)")
      .handled("train", "an object", "training-config keys",
               "every agent's `foos train` config keys (docs/training.md): PPO settings, "
               "networks, `num_envs`, `n_steps_per_env`, `table`, `opponent_deterministic`; "
               "`role`, `opponent` and `env_task` are the league's")
      .handled("game", "an object", "table-config keys",
               "the game's rules over the agents' table (`train.table`): table-config keys "
               "(docs/config.md), e.g. `{\"reward\": {\"terminal_shaping\": \"invariant\"}, "
               "\"episode\": {\"possession_limit\": 3}}`; `{}`: the table's own");
  return s;
}

}  // namespace

const ConfigSchema<LeagueConfig>& league_config_schema() {
  static const ConfigSchema<LeagueConfig> s = make_league_schema();
  return s;
}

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
    // samples per agent and iteration; quick trains half of that over four agents per side,
    // then all of it over two (league N2, below).
    c.train = train_preset("throughput");
    c.rollouts_per_iteration = name == "fast" ? 300 : 150;
    // What measured best (docs/league.md, "The game's rules and the warm start" and "A foul
    // that costs more than a lost ball"): the policy-invariant terminal, a 3 s possession
    // rule whose foul costs the striker 1 (seen through the discount, 0.99^180 = 0.16 of it,
    // it is worse than a blocked shot's -0.1 a few steps away), selection by the events'
    // return, and the warm start with striker C's cloning and self-imitation
    // (docs/training.md). The paper preset keeps the paper's reward, start and selection.
    c.selection = "event_return";
    c.game = R"({"episode":{"possession_limit":3},)"
             R"("reward":{"terminal_shaping":"invariant","striker_foul":-1.0}})";
    c.warm_start = true;
    c.train.pretrain_epochs = 90;
    c.train.sil_updates = 4;
    // League Z5 (docs/league.md, "Demonstrations against the idle keeper"; the default since
    // 2026-12-24, "League Z5 becomes the default"): the strikers' demonstrations are planned
    // against the idle keeper from 1000 spawns, the fastest 32 scoring sequences of each
    // (64 cost 2.5 times the cloning and cloned into weaker strikers on both seeds
    // measured), and cloned; then 264 rollouts (2.16 M samples, as striker M trained alone) with
    // 10 epochs and ent_coef 0.001 against tracker+idle, on the striker's spawns. In the
    // iterations every striker's environments mix idle and tracker keepers with its chosen
    // opponent, and opponents come from every earlier iteration and the scripted players.
    // Over five seeds its final strikers score 69 % against idle and against tracker (the
    // previous default's 28 and 22 %), and its keepers' rating rises with every iteration.
    c.warm_start_spawns = 1000;
    c.warm_start_demos_per_spawn = 32;
    c.warm_start_rollouts = 264;
    c.warm_start_game_spawns = "striker";
    c.warm_start_demos_opponent = "idle";
    c.warm_start_train = R"({"n_epochs":10,"ent_coef":0.001})";
    c.warm_start_striker_opponent = "tracker+idle";
    c.striker_opponent_mix = "idle+tracker";
    c.opponent_pool = "history";
    // League K (docs/league.md, "League K", 2026-12-24): every keeper's environments
    // alternate its chosen striker with the tracker striker, and the iterations train with
    // the warm start's ent_coef 0.001 (with the throughput preset's 0.01 the strikers' policy
    // entropy grows through the iterations). Over five seeds the final keepers concede 2.5 %
    // to the tracker striker (Z5: 3.6 %), both sides' ratings rise at every iteration, the
    // strikers' by +36 from iteration 1 to 3 (Z5: +19), at the same cost.
    c.goalkeeper_opponent_mix = "tracker";
    c.train.ent_coef = 0.001;
    if (name == "quick") {
      // League H (docs/league.md, "League H", 2026-12-24): after its
      // strongest opponent each learner trains against 3 more drawn afresh every iteration
      // from the rest of the pool (fictitious play), with the mixes repeated once per learned
      // opponent to keep K's learned share (a third of a striker's environments, half of a
      // keeper's). Over five seeds the strikers' rating rises +54 from iteration 1 to 3 (K:
      // +36) and the keepers' +199 (K: +171), every iteration on every seed, the rates
      // against the scripted players K's, at K's cost. `fast` keeps K's keys: it was not
      // measured with them.
      c.history_opponents = 3;
      c.striker_opponent_mix = "idle+tracker+idle+tracker+idle+tracker+idle+tracker";
      c.goalkeeper_opponent_mix = "tracker+tracker+tracker+tracker";
      // League HS ("League HS becomes the default"): the strikers' training episodes of the
      // iterations start in front of the striker (half of the game's start at the keeper's
      // feet, where a striker learns little); the keepers, the sweeps and the ratings keep
      // the game's spawns. Over five seeds its final strikers score 80.6 % against idle (H:
      // 71.4 %) and 46.2 % against a keeper trained alone (H: 36.7 %), its keepers concede
      // 2.2 % (H: 2.4 %), at H's cost; the strikers' rating gains less from iteration 1 to 3
      // (+34 against +54): most of their gain comes at iteration 1.
      c.striker_training_spawns = "striker";
      // League N2 ("League N2 becomes the default", 2026-12-24): HS's samples over half the
      // agents, each trained twice as long (528 warm-start rollouts, 4.3 M samples, and 300
      // per iteration). Over five seeds its final strikers score 84.0 % against idle and
      // 81.2 % against tracker (HS: 80.6 and 70.2 %), 66.5 % from the middle figure (HS:
      // 52.5 %); its keepers concede 1.7 % (HS: 2.2 %); the strikers' rating gains +51 from
      // iteration 1 to 3 (HS: +34). Against a keeper trained alone its strikers score 42.1 %
      // (HS: 46.2 %). The paper chose n = 4 for stability (section 5.2); fast and paper keep
      // it.
      c.ensemble = 2;
      c.warm_start_rollouts = 528;
      c.rollouts_per_iteration = 300;
      // League NM ("League NM becomes the default", 2026-12-24): the strikers' mix twice,
      // not four times, so half of a striker's environments play its 4 learned opponents
      // (N2: a third). Over five seeds (from N2's warm starts) the strikers' rating rises at
      // every iteration on every seed, +64 from iteration 1 to 3 (N2: +51), its strikers
      // score 46.1 % against a keeper trained alone (N2: 42.1 %) and 85.0 % against idle
      // (N2: 84.0 %), 80.3 % against tracker (N2: 81.2 %); its keepers concede 1.7 %.
      c.striker_opponent_mix = "idle+tracker+idle+tracker";
      // League I5 ("League I5 becomes the default", 2026-12-24): NM with 5 iterations, not 3.
      // Over five seeds the strikers' mean rating rises at every iteration, +87 from
      // iteration 1 to 5 (NM: +64 from 1 to 3); its final strikers score 85.9 % against idle
      // and 83.4 % against tracker (NM: 85.0 and 80.3 %), 67.7 and 51.9 % from the middle
      // figure (NM: 66.2 and 44.4 %); its keepers concede 1.5 % (NM: 1.7 %). Two more
      // iterations cost about two minutes.
      c.iterations = 5;
      // League CD2S ("League CD2S becomes the default", 2026-12-25): I5 with a [64, 64]
      // critic (the actor keeps [128, 128]), whose cheaper updates pay for two closed-loop
      // rounds of the warm start's demonstrations (1024 sequences per searched state), and
      // a third of the keepers' rollouts moved to the strikers at the same total: a keeper
      // trains 400 warm-start rollouts and 200 per iteration, a striker 656 and 400. Over
      // five seeds its final strikers score more against idle and tracker than I5's, and its
      // keepers concede less (docs/league.md); examples/league-i5.json restores I5.
      c.train.critic_layers = {64, 64};
      c.warm_start_dagger_rounds = 2;
      c.warm_start_dagger_population = 1024;
      c.warm_start_rollouts = 400;
      c.warm_start_striker_extra_rollouts = 256;
      c.rollouts_per_iteration = 200;
      c.striker_extra_rollouts_per_iteration = 200;
    }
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
  league_config_schema().check<LeagueConfigError>(c, source);  // each key's own range
  auto need = [&](bool ok, const char* key, const std::string& what) {
    if (!ok) throw LeagueConfigError(fmt::format("{}: key '{}': {}", source, key, what));
  };
  need(int64_t(c.ensemble) * 2 * c.train.num_envs <= (1 << 22), "train.num_envs",
       "2 x ensemble x num_envs environments must fit one batch (<= 4194304)");
  need(c.strongest_opponents <= c.ensemble, "strongest_opponents",
       fmt::format("{} exceeds the ensemble's {}: a pool may hold no more candidates than "
                   "that; use at most {}",
                   c.strongest_opponents, c.ensemble, c.ensemble));
  try {
    TrainConfig t = c.train;
    t.role = "striker";
    foos::validate(t, source + " (train)");
  } catch (const TrainConfigError& e) {
    throw LeagueConfigError(e.what());
  }
  for (auto [text, key] : {std::pair{&c.striker_opponent_mix, "striker_opponent_mix"},
                           {&c.goalkeeper_opponent_mix, "goalkeeper_opponent_mix"}}) {
    if (text->empty()) continue;
    bool scripted = true;
    for (size_t start = 0;;) {
      const size_t end = text->find('+', start);
      scripted = scripted && is_scripted_policy_name(
                                 text->substr(start, end == std::string::npos ? end : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    need(scripted, key,
         fmt::format("'{}' is not a scripted policy or mixture (idle, random, tracker joined by "
                     "'+', e.g. idle+tracker; empty: none)",
                     *text));
  }
  const json warm = json::parse(c.warm_start_train, nullptr, false);
  need(warm.is_object(), "warm_start_train", "must be an object of training-config keys");
  const auto& allowed = warm_start_train_keys();
  for (const auto& [k, v] : warm.items())
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
      throw LeagueConfigError(
          fmt::format("{}: key 'warm_start_train.{}': not an optimisation key; the warm start "
                      "trains the league's agents in the league's batch, so only these may "
                      "differ: {}",
                      source, k, fmt::join(allowed, ", ")));
  try {
    warm_start_train_config(c, source + " (warm_start_train)");
  } catch (const TrainConfigError& e) {
    throw LeagueConfigError(e.what());
  }
  try {
    parse_config(c.game, source + " (game)", EnvConfig{});
  } catch (const ConfigError& e) {
    throw LeagueConfigError(e.what());
  }
}

LeagueConfig parse_league_config(const std::string& text, const std::string& source,
                                 const LeagueConfig& base) {
  const json j = parse_config_object<LeagueConfigError>(text, source, "league config");
  LeagueConfig c = config_start<LeagueConfigError>(
      j, base, source, [](const std::string& n) { return league_preset(n); });
  league_config_schema().read<LeagueConfigError>(j, c, source);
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
  if (j.contains("warm_start_train")) {
    const json& w = j["warm_start_train"];
    if (!w.is_object())
      throw LeagueConfigError(fmt::format(
          "{}: key 'warm_start_train' must be an object of training-config keys", source));
    c.warm_start_train = w.dump();  // its keys are checked by validate
  }
  if (j.contains("game")) {
    if (!j["game"].is_object())
      throw LeagueConfigError(fmt::format(
          "{}: key 'game' must be an object of table-config keys (docs/config.md)", source));
    c.game = j["game"].dump();
  }
  validate(c, source);
  return c;
}

LeagueConfig load_league_config(const std::string& path, const LeagueConfig& base) {
  std::ifstream f(path);
  if (!f) throw LeagueConfigError(fmt::format("{}: cannot open the league config", path));
  std::stringstream ss;
  ss << f.rdbuf();
  LeagueConfig c = parse_league_config(ss.str(), path, base);
  if (c.train.table != base.train.table)  // train.table beside the file (load_train_config)
    c.train.table = table_beside_config(c.train.table, path);
  return c;
}

const std::vector<std::string>& warm_start_train_keys() {
  static const std::vector<std::string> keys = {"learning_rate",
                                                "minibatch_size",
                                                "n_epochs",
                                                "ent_coef",
                                                "clip_range",
                                                "clip_range_vf",
                                                "vf_coef",
                                                "max_grad_norm",
                                                "target_kl",
                                                "gae_lambda",
                                                "sil_updates",
                                                "sil_buffer_steps",
                                                "sil_value_coef",
                                                "sil_min_return",
                                                "pretrain_epochs",
                                                "pretrain_learning_rate",
                                                "pretrain_minibatch_size"};
  return keys;
}

TrainConfig warm_start_train_config(const LeagueConfig& cfg, const std::string& source) {
  TrainConfig base = cfg.train;
  const std::string role = base.role;
  base.role = "striker";  // validated as the league validates train
  TrainConfig t = parse_train_config(cfg.warm_start_train, source, base);
  t.role = role;
  return t;
}

std::string league_config_to_json(const LeagueConfig& cfg) {
  json j = league_config_schema().write(cfg);
  j["warm_start_train"] = json::parse(cfg.warm_start_train);
  j["preset"] = cfg.preset;
  j["train"] = json::parse(train_config_to_json(cfg.train));
  j["game"] = json::parse(cfg.game);
  return j.dump(2);
}

std::string league_config_reference_markdown() {
  return league_config_schema().reference({{"quick", league_preset("quick")},
                                           {"fast", league_preset("fast")},
                                           {"paper", league_preset("paper")}});
}

}  // namespace foos
