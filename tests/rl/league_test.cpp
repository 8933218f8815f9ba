// foos league and foos tournament end to end: a tiny league runs, is killed mid-training and
// mid-sweep, resumes and ends with the files of an uninterrupted run; bad input fails with
// the file or key named and leaves no league that looks complete.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "rl/agents/policy.h"
#include "rl/league/league.h"
#include "tests/rl/foos_cli.h"
#include "tests/rl/league_files.h"

namespace foos {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

using Cmd = test::FoosRun;

// Files of the running test only: ctest runs the tests of this file in parallel processes.
fs::path test_file(const std::string& suffix) {
  const auto* t = ::testing::UnitTest::GetInstance()->current_test_info();
  return fs::temp_directory_path() /
         (std::string("foos_") + t->test_suite_name() + "_" + t->name() + suffix);
}

Cmd run(const std::string& args, const std::string& env = "") {
  return test::run_foos_killable(args, env, test_file(".log").string());
}

using test::expect_same_league;
using test::league_files;
using test::without_timings;
std::string read(const fs::path& p) {
  return test::read_file_text(p);
}

// the preset's options on, the warm start at a tiny size
const char* kTiny = R"({"ensemble": 2, "iterations": 2, "rollouts_per_iteration": 3,
  "warm_start_rollouts": 2, "warm_start_spawns": 2, "warm_start_demos_per_spawn": 2,
  "episodes_per_pair": 8, "cross_episodes_per_pair": 4,
  "train": {"num_envs": 8, "n_steps_per_env": 32, "minibatch_size": 64, "n_epochs": 2,
            "actor_layers": [16], "critic_layers": [16]}})";

fs::path tiny_config() {
  const fs::path p = test_file("_tiny.json");
  std::ofstream(p) << kTiny;
  return p;
}

TEST(League, TinyLeagueResumesAfterKillsWithTheFilesOfAnUninterruptedRun) {
  const fs::path base = fs::temp_directory_path() / "foos_league_e2e";
  fs::remove_all(base);
  const std::string cfg = tiny_config().string();
  const fs::path whole = base / "whole", train_kill = base / "train_kill",
                 sweep_kill = base / "sweep_kill";
  Cmd c = run("league --config " + cfg + " --no-report --out " + whole.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("iteration 2 | train | 4 agents"));
  // the outputs of every iteration
  for (const char* f : {"config.json", "league.league", "iter-0/strikers/striker-1.ckpt",
                        "iter-1/matrix.json", "iter-1/matrix.csv", "iter-1/opponents.json",
                        "iter-2/progress/goalkeeper-1.csv", "iter-2/goalkeepers/goalkeeper-0.ckpt",
                        "final/matrix.json", "final/play_style.json", "cross/ratings.json"})
    EXPECT_TRUE(fs::exists(whole / f)) << f;
  const auto m = nlohmann::json::parse(read(whole / "iter-2/matrix.json"));
  EXPECT_EQ(m["pairs"].size(), 4u);
  EXPECT_EQ(m["episodes_per_pair"], 8);
  // killed (SIGKILL) before rollout 1 of iteration 2's training, and after iteration 2's
  // sweep wrote its matrix but before it was recorded as done
  for (const auto& [dir, at] :
       {std::pair{train_kill, "train:2:1"}, std::pair{sweep_kill, "sweep:2"}}) {
    c = run("league --config " + cfg + " --no-report --out " + dir.string(),
            std::string("FOOS_LEAGUE_KILL_AT=") + at);
    EXPECT_TRUE(c.killed) << at << ": " << c.out;
    EXPECT_FALSE(fs::exists(dir / "final/matrix.json")) << at;
    c = run("league --no-report --resume " + dir.string());
    ASSERT_EQ(c.rc, 0) << at << ": " << c.out;
    expect_same_league(whole, dir);
  }
  // a finished league resumed again changes nothing
  c = run("league --no-report --resume " + whole.string());
  EXPECT_EQ(c.rc, 0) << c.out;
  expect_same_league(whole, train_kill);
  // --out on a league folder refuses to overwrite it
  c = run("league --config " + cfg + " --no-report --out " + whole.string());
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr("not empty"));
}

TEST(League, EveryKeyIsDocumentedInLeagueMd) {
  const std::string doc = read(std::string(FOOS_SOURCE_DIR) + "/docs/league.md");
  const std::string ref = league_config_reference_markdown();
  EXPECT_NE(doc.find(ref), std::string::npos)
      << "docs/league.md lacks foos config --reference league:\n"
      << ref;
  const auto j = nlohmann::json::parse(league_config_to_json(league_preset("quick")));
  for (auto it = j.begin(); it != j.end(); ++it)
    EXPECT_NE(ref.find("| `" + it.key() + "` |"), std::string::npos) << it.key();
}

// The quick preset holds league CD2S (I5 with a smaller critic, two closed-loop rounds and
// more of the rollouts to the strikers); examples/league-i5.json, league-nm.json,
// league-n2.json, league-hs.json, league-h.json, league-k.json, league-k4.json, league-z5.json,
// league-before-z5.json, league-long-strikers.json, league-s3.json, league-dg.json and
// league-cd.json (docs/league.md), the
// defaults before it and the variants measured, are valid league configs over quick.
TEST(League, TheExampleConfigIsValid) {
  // quick is league CD2S, I5 with three changes (below); I5 is NM with 5 iterations (NM is
  // N2, that is HS with two agents per side, with half of the strikers' environments
  // learned); HS is H with the strikers' training in front
  // of the striker; H is K with 3 opponents drawn from the history, the mixes repeated to keep K's
  // learned shares; K is Z5 with the keepers' mix and the iterations' entropy; the examples are the
  // defaults before it, for the comparisons
  const LeagueConfig q = league_preset("quick");
  EXPECT_EQ(q.striker_training_spawns, "striker");
  EXPECT_EQ(league_preset("fast").striker_training_spawns, "alternate");
  EXPECT_EQ(league_preset("paper").striker_training_spawns, "alternate");
  const LeagueConfig h =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-h.json", q);
  validate(h, "examples/league-h.json");
  EXPECT_EQ(h.striker_training_spawns, "alternate");
  EXPECT_EQ(h.history_opponents, q.history_opponents) << "quick's other keys stay";
  auto share = [](int k, const std::string& mix) {
    const size_t scripted = std::max<size_t>(1, scripted_mix_from_name(mix).size());
    return double(k) / double(size_t(k) + scripted);
  };
  const int q_learned = q.strongest_opponents + q.history_opponents;
  EXPECT_EQ(q.strongest_opponents, 1);
  EXPECT_EQ(q.history_opponents, 3);
  // league NM: half of a striker's environments play its learned opponents, as half of a
  // keeper's; league N2 (examples/league-n2.json), HS and H kept K's third for the strikers
  EXPECT_DOUBLE_EQ(share(q_learned, q.striker_opponent_mix), 0.5);
  EXPECT_DOUBLE_EQ(share(q_learned, q.goalkeeper_opponent_mix), 0.5);
  EXPECT_DOUBLE_EQ(share(q_learned, h.striker_opponent_mix), 1.0 / 3.0);
  for (const char* name : {"n2", "hs"}) {
    const std::string f = std::string(FOOS_SOURCE_DIR) + "/examples/league-" + name + ".json";
    const LeagueConfig e = load_league_config(f, q);
    validate(e, f);
    EXPECT_DOUBLE_EQ(share(q_learned, e.striker_opponent_mix), 1.0 / 3.0) << name;
    EXPECT_EQ(e.striker_training_spawns, "striker") << name;
  }
  EXPECT_EQ(
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-n2.json", q).ensemble, 2);
  // league I5: quick runs 5 iterations; every example keeps the 3 it was measured with, and
  // examples/league-nm.json is NM, quick before I5
  EXPECT_EQ(q.iterations, 5);
  EXPECT_EQ(league_preset("fast").iterations, 3);
  EXPECT_EQ(league_preset("paper").iterations, 3);
  for (const char* name : {"nm", "n2", "hs", "h", "k", "k4", "z5", "before-z5", "long-strikers"}) {
    const std::string f = std::string(FOOS_SOURCE_DIR) + "/examples/league-" + name + ".json";
    const LeagueConfig e = load_league_config(f, q);
    validate(e, f);
    EXPECT_EQ(e.iterations, 3) << name;
  }
  // league CD2S, quick since 2026-12-25: I5 (examples/league-i5.json) with a [64, 64] critic,
  // two closed-loop rounds of 1024 sequences, and a third of the keepers' rollouts moved to the
  // strikers, at I5's total
  const LeagueConfig i5 =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-i5.json", q);
  validate(i5, "examples/league-i5.json");
  EXPECT_EQ(q.train.critic_layers, (std::vector<int>{64, 64}));
  EXPECT_EQ(q.train.actor_layers, (std::vector<int>{128, 128}));
  EXPECT_EQ(i5.train.critic_layers, (std::vector<int>{128, 128}));
  EXPECT_EQ(q.warm_start_dagger_rounds, 2);
  EXPECT_EQ(q.warm_start_dagger_population, 1024);
  EXPECT_EQ(i5.warm_start_dagger_rounds, 0);
  EXPECT_EQ(q.warm_start_rollouts, 400);
  EXPECT_EQ(q.warm_start_rollouts + q.warm_start_striker_extra_rollouts, 656);
  EXPECT_EQ(q.rollouts_per_iteration, 200);
  EXPECT_EQ(q.rollouts_per_iteration + q.striker_extra_rollouts_per_iteration, 400);
  EXPECT_EQ(i5.warm_start_rollouts, 528);
  EXPECT_EQ(i5.rollouts_per_iteration, 300);
  EXPECT_EQ(i5.warm_start_striker_extra_rollouts + i5.striker_extra_rollouts_per_iteration, 0);
  LeagueConfig cd2s = i5;
  cd2s.train.critic_layers = q.train.critic_layers;
  cd2s.warm_start_dagger_rounds = q.warm_start_dagger_rounds;
  cd2s.warm_start_dagger_population = q.warm_start_dagger_population;
  cd2s.warm_start_rollouts = q.warm_start_rollouts;
  cd2s.warm_start_striker_extra_rollouts = q.warm_start_striker_extra_rollouts;
  cd2s.rollouts_per_iteration = q.rollouts_per_iteration;
  cd2s.striker_extra_rollouts_per_iteration = q.striker_extra_rollouts_per_iteration;
  EXPECT_EQ(league_config_to_json(cd2s), league_config_to_json(q)) << "I5 but for these keys";
  // NM is I5 but for its iterations
  LeagueConfig nm =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-nm.json", q);
  nm.iterations = i5.iterations;
  EXPECT_EQ(league_config_to_json(nm), league_config_to_json(i5));
  // league S3 (docs/league.md, "League S3"): I5's rollouts of both sides (and quick's), a
  // striker's warm start three times a keeper's and its iterations five times
  const LeagueConfig s3 =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-s3.json", q);
  validate(s3, "examples/league-s3.json");
  const auto warm_start = [](const LeagueConfig& c) {
    return int64_t(c.ensemble) * (2 * c.warm_start_rollouts + c.warm_start_striker_extra_rollouts);
  };
  const auto per_iteration = [](const LeagueConfig& c) {
    return int64_t(c.ensemble) *
           (2 * c.rollouts_per_iteration + c.striker_extra_rollouts_per_iteration);
  };
  EXPECT_EQ(warm_start(s3), warm_start(i5));
  EXPECT_EQ(per_iteration(s3), per_iteration(i5));
  EXPECT_EQ(warm_start(q), warm_start(i5));
  EXPECT_EQ(per_iteration(q), per_iteration(i5));
  EXPECT_EQ(s3.warm_start_rollouts + s3.warm_start_striker_extra_rollouts,
            3 * s3.warm_start_rollouts);
  EXPECT_EQ(s3.rollouts_per_iteration + s3.striker_extra_rollouts_per_iteration,
            5 * s3.rollouts_per_iteration);
  EXPECT_EQ(s3.iterations, q.iterations);
  // league DG (docs/league.md, "Closed-loop demonstrations"): I5 with two closed-loop
  // rounds of the warm start, every other key I5's
  LeagueConfig dg =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-dg.json", q);
  validate(dg, "examples/league-dg.json");
  EXPECT_EQ(dg.warm_start_dagger_rounds, 2);
  dg.warm_start_dagger_rounds = i5.warm_start_dagger_rounds;
  EXPECT_EQ(league_config_to_json(dg), league_config_to_json(i5));
  // league CD (docs/league.md, "League CD"): I5 with a [64, 64] critic, the actor's width
  // kept, and one closed-loop round of 1024 sequences per state
  LeagueConfig cd =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-cd.json", q);
  validate(cd, "examples/league-cd.json");
  EXPECT_EQ(cd.train.critic_layers, (std::vector<int>{64, 64}));
  EXPECT_EQ(cd.train.actor_layers, i5.train.actor_layers);
  EXPECT_EQ(cd.warm_start_dagger_rounds, 1);
  EXPECT_EQ(cd.warm_start_dagger_population, 1024);
  cd.train.critic_layers = i5.train.critic_layers;
  cd.warm_start_dagger_rounds = i5.warm_start_dagger_rounds;
  cd.warm_start_dagger_population = i5.warm_start_dagger_population;
  EXPECT_EQ(league_config_to_json(cd), league_config_to_json(i5));
  EXPECT_EQ(league_preset("fast").history_opponents, 0) << "fast keeps K's keys";
  EXPECT_EQ(league_preset("fast").goalkeeper_opponent_mix, "tracker");
  EXPECT_EQ(league_preset("paper").history_opponents, 0);
  const LeagueConfig k =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-k.json", q);
  validate(k, "examples/league-k.json");
  EXPECT_EQ(k.history_opponents, 0);
  EXPECT_EQ(k.striker_opponent_mix, "idle+tracker");
  EXPECT_EQ(k.goalkeeper_opponent_mix, "tracker");
  EXPECT_EQ(k.train.ent_coef, 0.001);
  for (const char* name : {"k", "k4", "z5", "before-z5", "long-strikers"})
    EXPECT_EQ(
        load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-" + name + ".json", q)
            .striker_training_spawns,
        "alternate")
        << name << ": the iterations as they were measured";
  // I5 is league N2 with 5 iterations: HS's samples over two agents per side, each trained
  // twice as long; every example keeps the four agents per side and the samples it was
  // measured with
  EXPECT_EQ(q.ensemble, 2);
  EXPECT_EQ(int64_t(i5.ensemble) * (2 * i5.warm_start_rollouts + 2 * 3 * i5.rollouts_per_iteration),
            int64_t(4) * (2 * 264 + 2 * 3 * 150))
      << "the samples of league HS";
  for (const char* name : {"hs", "h", "k", "k4", "z5", "before-z5", "long-strikers"}) {
    const std::string file = std::string(FOOS_SOURCE_DIR) + "/examples/league-" + name + ".json";
    const LeagueConfig e = load_league_config(file, q);
    validate(e, file);
    EXPECT_EQ(e.ensemble, 4) << name;
    EXPECT_EQ(e.rollouts_per_iteration, 150) << name;
    if (std::string(name) != "before-z5") EXPECT_EQ(e.warm_start_rollouts, 264) << name;
  }
  const LeagueConfig hs =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-hs.json", q);
  EXPECT_EQ(hs.striker_training_spawns, "striker");
  EXPECT_EQ(hs.history_opponents, 3);
  EXPECT_EQ(q.train.ent_coef, 0.001);
  EXPECT_EQ(q.opponent_pool, "history");
  EXPECT_EQ(q.warm_start_game_spawns, "striker");
  EXPECT_EQ(q.warm_start_demos_opponent, "idle");
  EXPECT_EQ(warm_start_train_config(q).n_epochs, 10);
  EXPECT_EQ(q.train.n_epochs, 5);  // the iterations keep the throughput preset's
  const LeagueConfig c =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-before-z5.json", q);
  validate(c, "examples/league-before-z5.json");
  EXPECT_EQ(c.opponent_pool, "ensemble");
  EXPECT_EQ(c.history_opponents, 0);
  EXPECT_EQ(c.warm_start_rollouts, 100);
  EXPECT_EQ(c.warm_start_demos_per_spawn, 64);
  EXPECT_EQ(c.warm_start_demos_opponent, "tracker");
  EXPECT_EQ(warm_start_train_config(c).n_epochs, c.train.n_epochs);
  EXPECT_TRUE(c.warm_start);  // quick's
  EXPECT_EQ(c.goalkeeper_opponent_mix, "");
  EXPECT_EQ(c.train.ent_coef, 0.01);
  const LeagueConfig z =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-z5.json", q);
  validate(z, "examples/league-z5.json");
  EXPECT_EQ(z.goalkeeper_opponent_mix, "");
  EXPECT_EQ(z.history_opponents, 0);
  EXPECT_EQ(z.striker_opponent_mix, "idle+tracker");
  EXPECT_EQ(z.train.ent_coef, 0.01);
  EXPECT_EQ(z.train.sil_updates, q.train.sil_updates) << "train's other keys stay quick's";
  EXPECT_EQ(z.warm_start_rollouts, 264);
  // the strikers' longer warm start, with every game in front of the striker
  EXPECT_EQ(i5.warm_start_striker_extra_rollouts, 0);
  const LeagueConfig l =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-long-strikers.json", q);
  validate(l, "examples/league-long-strikers.json");
  EXPECT_EQ(l.warm_start_striker_extra_rollouts, 957);
  EXPECT_EQ(l.history_opponents, 0) << "K's iterations";
  EXPECT_EQ(l.striker_opponent_mix, k.striker_opponent_mix);
  EXPECT_EQ(l.goalkeeper_opponent_mix, k.goalkeeper_opponent_mix);
  EXPECT_EQ(l.warm_start_rollouts + l.warm_start_striker_extra_rollouts, 1221)
      << "10 M samples per striker, as the strikers trained alone";
  const EnvConfig game = league_env_config(l), quick_game = league_env_config(q);
  EXPECT_EQ(game.table.game_spawns, GameSpawns::striker);
  EXPECT_EQ(quick_game.table.game_spawns, GameSpawns::alternate);
  EXPECT_EQ(game.table.possession_limit, quick_game.table.possession_limit)
      << "quick's other rules stay";
  EXPECT_EQ(game.reward.striker_foul, quick_game.reward.striker_foul);
  // each agent's 4 strongest opponents, the learned share of its environments kept at
  // quick's: a third of a striker's, half of a keeper's
  const LeagueConfig k4 =
      load_league_config(std::string(FOOS_SOURCE_DIR) + "/examples/league-k4.json", q);
  validate(k4, "examples/league-k4.json");
  EXPECT_EQ(k4.strongest_opponents, k4.ensemble);
  EXPECT_EQ(k4.history_opponents, 0);
  EXPECT_DOUBLE_EQ(share(k4.strongest_opponents, k4.striker_opponent_mix),
                   share(q_learned, h.striker_opponent_mix));
  EXPECT_DOUBLE_EQ(share(k4.strongest_opponents, k4.goalkeeper_opponent_mix),
                   share(q_learned, q.goalkeeper_opponent_mix));
  EXPECT_EQ(k4.train.ent_coef, q.train.ent_coef) << "quick's other keys stay";
}

TEST(League, BadConfigsNameTheKey) {
  auto message = [](const std::string& text) {
    try {
      parse_league_config(text, "my.json", league_preset("quick"));
    } catch (const LeagueConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(message(R"({"ensemble": 0})"), HasSubstr("my.json: key 'ensemble'"));
  EXPECT_THAT(message(R"({"game": {"reward": {"terminal_shapin": "invariant"}}})"),
              HasSubstr("unknown key 'reward.terminal_shapin'"));
  EXPECT_THAT(message(R"({"game": {"reward": {"terminal_shaping": "ng"}}})"),
              HasSubstr("my.json (game)"));
  EXPECT_THAT(message(R"({"game": 3})"), HasSubstr("key 'game' must be an object"));
  EXPECT_THAT(message(R"({"warm_start_rollouts": -1})"), HasSubstr("key 'warm_start_rollouts'"));
  EXPECT_THAT(message(R"({"warm_start_demos_opponent": "random"})"),
              HasSubstr("key 'warm_start_demos_opponent'"));
  EXPECT_THAT(message(R"({"warm_start_train": {"num_envs": 16}})"),
              HasSubstr("key 'warm_start_train.num_envs': not an optimisation key"));
  EXPECT_THAT(message(R"({"warm_start_train": {"n_epochs": 0}})"),
              AllOf(HasSubstr("my.json (warm_start_train)"), HasSubstr("n_epochs")));
  EXPECT_THAT(message(R"({"warm_start_train": 3})"),
              HasSubstr("key 'warm_start_train' must be an object"));
  LeagueConfig built = league_preset("quick");  // a config made in code is checked alike
  built.warm_start_train = R"({"actor_layers": [8]})";
  EXPECT_THROW(validate(built, "code"), LeagueConfigError);
  EXPECT_THAT(message(R"({"episodes_per_pair": 0})"), HasSubstr("key 'episodes_per_pair'"));
  EXPECT_THAT(message(R"({"ensembel": 4})"), HasSubstr("unknown key 'ensembel'"));
  EXPECT_THAT(message(R"({"iterations": "3"})"), HasSubstr("key 'iterations' must be an integer"));
  EXPECT_THAT(message(R"({"train": {"learning_rate": -1}})"), HasSubstr("learning_rate"));
  EXPECT_THAT(message(R"({"preset": "huge"})"), HasSubstr("unknown league preset 'huge'"));
  EXPECT_THAT(message(R"({"selection": "elo"})"), HasSubstr("key 'selection'"));
  EXPECT_THAT(message(R"({"selection": 1})"), HasSubstr("key 'selection' must be a string"));
  EXPECT_EQ(parse_league_config(R"({"selection": "goal_rate"})", "my.json", league_preset("quick"))
                .selection,
            "goal_rate");
  EXPECT_EQ(league_preset("paper").selection, "return");  // the paper's rule is the default
  // the presets are what the issue asks for
  const LeagueConfig p = league_preset("paper");
  EXPECT_EQ(p.ensemble, 4);
  EXPECT_EQ(p.iterations, 3);
  EXPECT_EQ(p.rollouts_per_iteration, 1200);
  EXPECT_EQ(p.train.rollout_transitions(), 2048);
  EXPECT_EQ(p.episodes_per_pair, 100);
  const LeagueConfig f = league_preset("fast");
  EXPECT_EQ(int64_t(f.rollouts_per_iteration) * f.train.rollout_transitions(),
            int64_t(p.rollouts_per_iteration) * p.train.rollout_transitions());
  // the command line: a bad preset, a missing --out, a resume of a folder that is no league
  Cmd c = run("league --preset huge --out /tmp/x");
  EXPECT_NE(c.rc, 0);
  c = run("league --config " + tiny_config().string());
  EXPECT_THAT(c.out, HasSubstr("--out DIR is required"));
  const fs::path empty = test_file("_not_a_league");
  fs::create_directories(empty);
  c = run("league --resume " + empty.string());
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr("no config.json there"));
}

TEST(Tournament, CommandPlaysCheckpointsAndRefusesBadOnes) {
  const fs::path base = fs::temp_directory_path() / "foos_tournament_cli";
  fs::remove_all(base);
  const fs::path league = base / "league";
  ASSERT_EQ(
      run("league --config " + tiny_config().string() + " --no-report --out " + league.string()).rc,
      0);
  const std::string s0 = (league / "iter-2/strikers/striker-0.ckpt").string();
  const std::string g1 = (league / "iter-2/goalkeepers/goalkeeper-1.ckpt").string();
  Cmd c = run("tournament --strikers " + s0 + " tracker --goalkeepers " + g1 +
              " idle --episodes 6 --json");
  ASSERT_EQ(c.rc, 0) << c.out;
  const auto j = nlohmann::json::parse(c.out);
  ASSERT_EQ(j["pairs"].size(), 4u);
  for (const auto& p : j["pairs"]) EXPECT_EQ(p["episodes"], 6);
  // a goalkeeper checkpoint given as a striker
  c = run("tournament --strikers " + g1 + " --goalkeepers idle --episodes 2");
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr(g1));
  // a damaged checkpoint
  const fs::path bad = base / "half.ckpt";
  const std::string bytes = read(s0);
  std::ofstream(bad, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  c = run("tournament --strikers " + bad.string() + " --goalkeepers idle --episodes 2");
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr(bad.string()));
  c = run("tournament --strikers tracker --goalkeepers idle --episodes 0");
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr("--episodes"));
}

}  // namespace
}  // namespace foos
