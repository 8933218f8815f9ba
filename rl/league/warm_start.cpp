// The league's warm start (LeagueConfig::warm_start, docs/league.md "Warm start"): the
// iteration-0 ensemble is trained before the league instead of starting from scratch.
//   demonstrations  foos plan's search from warm_start_spawns striker spawns of the game
//                   against warm_start_demos_opponent (deterministic scripted keepers, so
//                   every plan replays; with k of them spawn j is planned against part
//                   j mod k), up to warm_start_demos_per_spawn scoring sequences each; made
//                   once and kept in warm-start/striker.demos (a resumed league reads them)
//   cloning         every striker is behaviour-cloned on them (rl/train/pretrain.h), each
//                   with its own minibatch stream, the strikers in parallel
//   closed loop     warm_start_dagger_rounds rounds (as in DAgger, Ross, Gordon and Bagnell
//                   2011): every clone plays the spawns against the same keepers; from each
//                   spawn it missed, the search plans after warm_start_dagger_prefixes steps
//                   of its own play (planner.h, prefixes), from the states it reached; the
//                   scoring sequences join the demonstrations, labelling those states with
//                   what scores from them, and every striker is cloned on all of them for
//                   warm_start_dagger_epochs more passes. Open-loop plans start with the
//                   rods at rest; a clone that drifts from them stands where no plan
//                   started, and these rounds plan from there
//   settings        the cloning and the training below use train with warm_start_train's
//                   optimisation keys over it; the league's iterations use train
//   training        every agent trains warm_start_rollouts rollouts against a scripted
//                   opponent (the strikers against warm_start_striker_opponent, the
//                   goalkeepers against warm_start_goalkeeper_opponent) in one batch, as an
//                   iteration of the league does, on the league's spawns or, with
//                   warm_start_game_spawns "striker", in front of the striker only; then
//                   the strikers alone train warm_start_striker_extra_rollouts more, in a
//                   batch of their own (its own seeds), their progress rows after the first
// The result replaces iteration 0's agents; warm-start/report.json marks it done. Every
// step is a function of the fresh agents and seeds derived from the league seed, so a
// league stopped during its warm start does it again on resume with the same numbers.
#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "rl/agents/agent_policy.h"
#include "rl/league/league_run.h"
#include "rl/nets/seeds.h"
#include "rl/search/demonstrations.h"
#include "rl/search/planner.h"
#include "rl/train/pretrain.h"

namespace foos {

namespace fs = std::filesystem;

namespace {

PolicySpec warm_start_opponent(const std::string& text, const char* key) {
  try {
    PolicySpec s = parse_policy_spec(text);
    s.load_checkpoint(key);
    if (s.kind == PolicySpec::Kind::none)
      throw std::invalid_argument("the game needs both rods; use a scripted kind or a checkpoint");
    return s;
  } catch (const std::invalid_argument& e) {
    throw LeagueConfigError(fmt::format("league config: key '{}': {}", key, e.what()));
  }
}

// The keepers warm_start_demos_opponent names: one kind, or the parts of a mixture (spawn j
// is planned against part j mod k).
std::vector<ScriptedKind> demos_keepers(const std::string& text) {
  std::vector<ScriptedKind> keepers = scripted_mix_from_name(text);
  if (keepers.empty()) keepers = {scripted_kind_from_name(text)};
  return keepers;
}

}  // namespace

Demonstrations LeagueRun::warm_start_demonstrations() {
  const std::string file = path("warm-start/striker.demos");
  if (root() && fs::exists(file)) return load_demonstrations(file);
  report("warm start: search", 0, cfg_.ensemble);
  const std::vector<ScriptedKind> keepers = demos_keepers(cfg_.warm_start_demos_opponent);
  const size_t k = keepers.size();
  PlanConfig pc;
  pc.goals_kept = cfg_.warm_start_demos_per_spawn;
  pc.simplify = cfg_.warm_start_demos_simplify;
  pc.seed = derive_seed(cfg_.seed, SeedUse::league_plan);
  pc.threads = cfg_.threads;
  // the first episodes of a game batch: all of them in front of the striker
  const std::vector<BallStart> starts =
      sample_spawns(env_cfg_, cfg_.warm_start_spawns, derive_seed(cfg_.seed, SeedUse::league_plan));
  Demonstrations d;
  for (size_t part = 0; part < k; ++part) {
    const PolicySpec keeper = scripted_policy_spec(keepers[part]);
    const OpponentFactory opponent = [&]() -> std::unique_ptr<Policy> {
      return make_policy(keeper, Role::goalkeeper, env_cfg_, 0);
    };
    std::vector<BallStart> mine;
    for (size_t j = part; j < starts.size(); j += k) mine.push_back(starts[j]);
    if (mine.empty()) continue;
    Demonstrations p = record_demonstrations(env_cfg_, plan_spawns(env_cfg_, mine, opponent, pc),
                                             opponent, keeper.name());
    if (d.episodes.empty() && d.obs_dim == 0) {
      d = std::move(p);
    } else {
      for (auto& e : p.episodes) d.episodes.push_back(std::move(e));
    }
  }
  d.opponent = cfg_.warm_start_demos_opponent;
  d.created_by = "foos league (warm start)";
  if (root()) {
    fs::create_directories(path("warm-start"));
    save_demonstrations(file, d);
  }
  return d;
}

nlohmann::json LeagueRun::warm_start_closed_loop(int round, bool search, Demonstrations& demos) {
  const auto start = Clock::now();
  const int n = cfg_.ensemble;
  const std::vector<ScriptedKind> keepers = demos_keepers(cfg_.warm_start_demos_opponent);
  const size_t k = keepers.size();
  const int spawns = cfg_.warm_start_spawns;
  // the warm start's spawns (warm_start_demonstrations): environment j of a batch of this
  // seed starts from spawn j, so policy_sequences plays each clone from the same ones
  const uint64_t spawn_seed = derive_seed(cfg_.seed, SeedUse::league_plan);
  const std::vector<BallStart> starts = sample_spawns(env_cfg_, spawns, spawn_seed);
  PlanConfig pc;
  pc.population = cfg_.warm_start_dagger_population;
  pc.goals_kept = cfg_.warm_start_dagger_demos_per_state;
  pc.simplify = cfg_.warm_start_demos_simplify;
  pc.seed = derive_seed(cfg_.seed, SeedUse::league_dagger, uint64_t(round));
  pc.threads = cfg_.threads;
  nlohmann::json scored_by = nlohmann::json::array();
  int64_t searched = 0, solved = 0, episodes = 0, steps = 0;
  arena_.execute([&] {
    for (int i = 0; i < n; ++i) {
      int scored_all = 0;
      for (size_t part = 0; part < k; ++part) {
        const PolicySpec keeper = scripted_policy_spec(keepers[part]);
        const OpponentFactory opponent = [&]() -> std::unique_ptr<Policy> {
          return make_policy(keeper, Role::goalkeeper, env_cfg_, 0);
        };
        AgentPolicy me(ens_.agents[int(Role::striker)][size_t(i)], "clone", 0, true);
        std::vector<uint8_t> scored;
        const std::vector<ActionSequence> own = policy_sequences(
            env_cfg_, spawns, spawn_seed, me, opponent, pc.horizon, cfg_.threads, &scored);
        std::vector<BallStart> from;
        std::vector<ActionSequence> prefixes;
        for (size_t j = part; j < size_t(spawns); j += k) {
          scored_all += scored[j];
          if (scored[j] || !search) continue;
          for (int m : cfg_.warm_start_dagger_prefixes) {
            // a state the clone reached before its episode ended (or its horizon)
            if (m >= own[j].steps()) continue;
            ActionSequence q = own[j];
            q.bins.resize(q.space == ActionSpace::multi_discrete ? size_t(m) * 2 : 0);
            q.values.resize(q.space == ActionSpace::multi_discrete ? 0 : size_t(m) * 2);
            from.push_back(starts[j]);
            prefixes.push_back(std::move(q));
          }
        }
        if (from.empty()) continue;
        const std::vector<SpawnPlan> plans =
            plan_spawns(env_cfg_, from, opponent, pc, {}, nullptr, &prefixes);
        searched += int64_t(plans.size());
        for (const SpawnPlan& p : plans) solved += p.solved;
        Demonstrations d = record_demonstrations(env_cfg_, plans, opponent, keeper.name());
        episodes += int64_t(d.episodes.size());
        steps += d.total_steps();
        for (auto& e : d.episodes) demos.episodes.push_back(std::move(e));
      }
      scored_by.push_back(scored_all);
    }
  });
  return {{"round", round},
          {"clones_scored", scored_by},
          {"spawns", spawns},
          {"states_searched", searched},
          {"states_solved", solved},
          {"demonstration_episodes_added", episodes},
          {"demonstration_steps_added", steps},
          {"search_s", seconds_since(start)}};
}

bool LeagueRun::warm_start() {
  const int n = cfg_.ensemble;
  const auto start = Clock::now();
  const PolicySpec keeper =
      warm_start_opponent(cfg_.warm_start_striker_opponent, "warm_start_striker_opponent");
  const PolicySpec striker =
      warm_start_opponent(cfg_.warm_start_goalkeeper_opponent, "warm_start_goalkeeper_opponent");
  const TrainConfig warm = warm_start_train_config(cfg_);
  const Demonstrations demos = warm_start_demonstrations();
  const double search_s = seconds_since(start);
  report("warm start: cloning", 0, n);
  for (int i = 0; i < n; ++i)
    check_demonstrations(demos, ens_.agents[int(Role::striker)][size_t(i)],
                         path("warm-start/striker.demos"));
  // the clones in parallel on the league's threads: each is a function of its agent and
  // its own seed alone, so the thread count changes no number
  std::vector<PretrainReport> cloned(static_cast<size_t>(n));
  arena_.execute([&] {
    tbb::parallel_for(0, n, [&](int i) {
      TrainConfig t = agent_train_config(Role::striker, "", &warm);
      t.seed = derive_seed(cfg_.seed, SeedUse::league_clone, uint64_t(i));
      cloned[size_t(i)] = pretrain_agent(ens_.agents[int(Role::striker)][size_t(i)], demos, t);
    });
  });
  nlohmann::json clones = nlohmann::json::array();
  for (int i = 0; i < n; ++i)
    clones.push_back({{"striker", i},
                      {"first_nll", cloned[size_t(i)].first_nll},
                      {"final_nll", cloned[size_t(i)].final_nll},
                      {"accuracy", cloned[size_t(i)].accuracy}});
  // the closed-loop rounds, then the clones' spawns scored after the last
  Demonstrations all = cfg_.warm_start_dagger_rounds > 0 ? demos : Demonstrations{};
  nlohmann::json closed_loop = nlohmann::json::array();
  for (int r = 1; r <= cfg_.warm_start_dagger_rounds + 1 && cfg_.warm_start_dagger_rounds > 0;
       ++r) {
    const bool search = r <= cfg_.warm_start_dagger_rounds;
    report(search ? fmt::format("warm start: closed loop {}/{}", r, cfg_.warm_start_dagger_rounds)
                  : std::string("warm start: closed loop, the clones' play"),
           0, n);
    nlohmann::json j = warm_start_closed_loop(r, search, all);
    if (search) {
      const auto t0 = Clock::now();
      arena_.execute([&] {
        tbb::parallel_for(0, n, [&](int i) {
          TrainConfig t = agent_train_config(Role::striker, "", &warm);
          t.pretrain_epochs = cfg_.warm_start_dagger_epochs;
          t.seed = derive_seed(cfg_.seed, SeedUse::league_dagger, uint64_t(1000 * r + i));
          pretrain_agent(ens_.agents[int(Role::striker)][size_t(i)], all, t);
        });
      });
      j["cloning_s"] = seconds_since(t0);
      j["demonstration_episodes"] = int64_t(all.episodes.size());
    }
    closed_loop.push_back(std::move(j));
  }
  const double clone_s = seconds_since(start) - search_s;
  std::vector<PolicySpec> opponents(size_t(n), keeper);
  opponents.insert(opponents.end(), size_t(n), striker);
  // the spawns the warm start trains on: the league's, or only the striker's line, where
  // every striker's episode is a ball at its feet and every keeper's a shot to stop
  EnvConfig table = env_cfg_;
  if (cfg_.warm_start_game_spawns == "striker") table.table.game_spawns = GameSpawns::striker;
  if (!train(0, opponents, cfg_.warm_start_rollouts, &table, &warm)) return false;
  if (cfg_.warm_start_striker_extra_rollouts > 0) {
    if (!train(0, opponents, cfg_.warm_start_striker_extra_rollouts, &table, &warm,
               strikers_alone_phase(n, "warm start: strikers")))
      return false;
  }
  if (!root()) return true;
  save_league(0, nullptr, nullptr);
  int64_t episodes = int64_t(demos.episodes.size());
  nlohmann::json j = {{"spawns", cfg_.warm_start_spawns},
                      {"demonstration_episodes", episodes},
                      {"demonstration_steps", demos.total_steps()},
                      {"cloning_epochs", warm.pretrain_epochs},
                      {"demonstrations_opponent", cfg_.warm_start_demos_opponent},
                      {"train", nlohmann::json::parse(cfg_.warm_start_train)},
                      {"clones", clones},
                      {"closed_loop", closed_loop},
                      {"rollouts", cfg_.warm_start_rollouts},
                      {"striker_extra_rollouts", cfg_.warm_start_striker_extra_rollouts},
                      {"striker_opponent", keeper.name()},
                      {"goalkeeper_opponent", striker.name()},
                      {"search_s", search_s},
                      {"cloning_s", clone_s},
                      {"total_s", seconds_since(start)}};
  write_text_atomic(path("warm-start/report.json"), j.dump(2) + "\n");
  return true;
}

}  // namespace foos
