// The league's options end to end: the warm start (its files, its opponents, a resume from a
// kill inside it), the game's rules as a key of the league config, and selection by the
// events' return.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "rl/files/checkpoint_io.h"
#include "rl/league/league.h"
#include "rl/search/demonstrations.h"
#include "tests/rl/foos_cli.h"
#include "tests/rl/league_files.h"

namespace foos {
namespace {

namespace fs = std::filesystem;
using ::testing::EndsWith;
using ::testing::HasSubstr;
using ::testing::Not;

fs::path test_dir() {
  const auto* t = ::testing::UnitTest::GetInstance()->current_test_info();
  return fs::temp_directory_path() /
         (std::string("foos_") + t->test_suite_name() + "_" + t->name());
}

test::FoosRun run(const std::string& args, const std::string& env = "") {
  return test::run_foos_killable(args, env, (test_dir() / "foos.log").string());
}

nlohmann::json read_json(const fs::path& p) {
  return nlohmann::json::parse(test::read_file_text(p));
}

// The lines of a text file (a progress.csv).
std::vector<std::string> lines(const fs::path& p) {
  std::vector<std::string> out;
  std::istringstream in(test::read_file_text(p));
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// The smallest agents' training keys, for the leagues below that need nothing else of them.
const char* kTinyTrain = R"("train": {"num_envs": 8, "n_steps_per_env": 32,
  "minibatch_size": 64, "n_epochs": 1, "actor_layers": [8], "critic_layers": [8]})";

// The test's own empty folder with the league config `json` written there as `name`; its path.
fs::path fresh_config(const char* name, const std::string& json) {
  const fs::path base = test_dir();
  fs::remove_all(base);
  fs::create_directories(base);
  std::ofstream(base / name) << json;
  return base / name;
}

// A tiny league with every option of the issue on: the warm start (trained in front of the
// striker only), policy-invariant terminal shaping, the possession rule and selection by the
// events' return. Quick's closed-loop rounds and strikers' extra rollouts are off here; each
// test of them sets its own.
const char* kWarm = R"({"ensemble": 2, "iterations": 1, "rollouts_per_iteration": 2,
  "warm_start_dagger_rounds": 0, "warm_start_striker_extra_rollouts": 0,
  "striker_extra_rollouts_per_iteration": 0, "episodes_per_pair": 8,
  "cross_episodes_per_pair": 4, "selection": "event_return",
  "warm_start": true, "warm_start_rollouts": 3, "warm_start_spawns": 3,
  "warm_start_demos_per_spawn": 4, "warm_start_game_spawns": "striker",
  "game": {"reward": {"terminal_shaping": "invariant"}, "episode": {"possession_limit": 2}},
  "train": {"num_envs": 8, "n_steps_per_env": 32, "minibatch_size": 64, "n_epochs": 2,
            "pretrain_epochs": 2, "actor_layers": [16], "critic_layers": [16]}})";

TEST(LeagueOptions, AWarmStartedLeagueResumesFromAKillInItsWarmStart) {
  const fs::path cfg = fresh_config("warm.json", kWarm);
  const fs::path base = cfg.parent_path();
  const fs::path whole = base / "whole", killed = base / "killed";
  test::FoosRun c = run("league --no-report --config " + cfg.string() + " --out " + whole.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("warm start"));
  for (const char* f : {"warm-start/striker.demos", "warm-start/report.json",
                        "iter-0/strikers/striker-1.ckpt", "cross/ratings.json"})
    EXPECT_TRUE(fs::exists(whole / f)) << f;
  const nlohmann::json w = read_json(whole / "warm-start/report.json");
  EXPECT_GT(w["demonstration_steps"].get<int>(), 0);
  EXPECT_EQ(w["striker_opponent"], "tracker+idle");  // quick's
  EXPECT_EQ(w["goalkeeper_opponent"], "tracker");
  ASSERT_EQ(w["clones"].size(), 2u);
  EXPECT_LT(w["clones"][0]["final_nll"].get<double>(), w["clones"][0]["first_nll"].get<double>())
      << "cloning lowers the demonstrations' negative log-likelihood";
  // iteration 0 is the warm-started ensemble: trained 3 rollouts against its scripted
  // opponent, its progress written like an iteration's
  EXPECT_TRUE(fs::exists(whole / "iter-0/progress/striker-0.csv"));
  EXPECT_TRUE(fs::exists(whole / "iter-0/progress/goalkeeper-1.csv"));
  // the config keeps the game's rules, and a sweep ranks by the events' return
  const nlohmann::json config = read_json(whole / "config.json");
  EXPECT_EQ(config["game"]["reward"]["terminal_shaping"], "invariant");
  const nlohmann::json m = read_json(whole / "iter-1/matrix.json");
  EXPECT_TRUE(m["pairs"][0].contains("event_return"));
  EXPECT_TRUE(m["pairs"][0].contains("striker_foul_rate"));
  // killed in the warm start's training, before its second rollout: the resume starts the
  // warm start again from the fresh agents and ends with the same files
  c = run("league --no-report --config " + cfg.string() + " --out " + killed.string(),
          "FOOS_LEAGUE_KILL_AT=train:0:1");
  EXPECT_TRUE(c.killed) << c.out;
  EXPECT_FALSE(fs::exists(killed / "warm-start/report.json"));
  c = run("league --no-report --resume " + killed.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  test::expect_same_league(whole, killed);
}

// warm_start_dagger_rounds: after the cloning, each round plays the clones from the warm
// start's spawns, searches from the states they reached where they missed, and clones again
// on all the demonstrations. The report counts it; a kill after it resumes to the same files.
TEST(LeagueOptions, TheClosedLoopRoundsSearchFromTheClonesStatesAndResume) {
  nlohmann::json j = nlohmann::json::parse(kWarm);
  j["warm_start_spawns"] = 6;
  j["warm_start_demos_opponent"] = "idle";
  j["warm_start_dagger_rounds"] = 2;
  j["warm_start_dagger_prefixes"] = {1, 3};
  j["warm_start_dagger_demos_per_state"] = 2;
  j["warm_start_dagger_epochs"] = 2;
  const fs::path cfg = fresh_config("dagger.json", j.dump());
  const fs::path base = cfg.parent_path();
  const fs::path whole = base / "whole", killed = base / "killed", open = base / "open";
  test::FoosRun c = run("league --no-report --config " + cfg.string() + " --out " + whole.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("closed loop 1/2"));
  const nlohmann::json w = read_json(whole / "warm-start/report.json");
  ASSERT_EQ(w["closed_loop"].size(), 3u);  // two rounds, then the clones' play after them
  int64_t episodes = w["demonstration_episodes"].get<int64_t>();
  for (int r = 0; r < 3; ++r) {
    const nlohmann::json& x = w["closed_loop"][size_t(r)];
    EXPECT_EQ(x["round"], r + 1);
    ASSERT_EQ(x["clones_scored"].size(), 2u);
    int missed = 0;
    for (const auto& n : x["clones_scored"]) {
      EXPECT_GE(n.get<int>(), 0);
      EXPECT_LE(n.get<int>(), 6);
      missed += 6 - n.get<int>();
    }
    // at most one search per missed spawn and prefix; kept: up to 2 per solved state
    EXPECT_LE(x["states_searched"].get<int>(), 2 * missed);
    EXPECT_LE(x["states_solved"].get<int>(), x["states_searched"].get<int>());
    EXPECT_LE(x["demonstration_episodes_added"].get<int>(), 2 * x["states_solved"].get<int>());
    if (r < 2) {
      episodes += x["demonstration_episodes_added"].get<int64_t>();
      EXPECT_EQ(x["demonstration_episodes"].get<int64_t>(), episodes);
    } else {
      EXPECT_EQ(x["states_searched"], 0);  // the last entry only plays
    }
  }
  // the cached demonstrations stay the search's from the spawns
  EXPECT_EQ(
      int64_t(load_demonstrations((whole / "warm-start/striker.demos").string()).episodes.size()),
      w["demonstration_episodes"].get<int64_t>());
  // the same league without the rounds clones other strikers
  nlohmann::json plain = j;
  plain["warm_start_dagger_rounds"] = 0;
  std::ofstream(base / "plain.json") << plain.dump();
  c = run("league --no-report --config " + (base / "plain.json").string() + " --out " +
          open.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_TRUE(read_json(open / "warm-start/report.json")["closed_loop"].empty());
  EXPECT_NE(test::read_file_text(whole / "iter-0/strikers/striker-0.ckpt"),
            test::read_file_text(open / "iter-0/strikers/striker-0.ckpt"));
  // killed in the warm start's training, after the rounds: the resume does them again and
  // ends with the files of the uninterrupted league
  c = run("league --no-report --config " + cfg.string() + " --out " + killed.string(),
          "FOOS_LEAGUE_KILL_AT=train:0:1");
  EXPECT_TRUE(c.killed) << c.out;
  c = run("league --no-report --resume " + killed.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  test::expect_same_league(whole, killed);
}

// warm_start_striker_extra_rollouts: after the rollouts every agent trains, the strikers
// alone train more, in a batch of their own. The goalkeepers are those of the league without
// them, byte for byte; the strikers' first rows of progress are too, and theirs go on after
// them; a kill during the extra rollouts resumes to the files of an uninterrupted league.
TEST(LeagueOptions, TheStrikersExtraRolloutsLeaveTheKeepersAsTheyWere) {
  const fs::path cfg = fresh_config("warm.json", kWarm);
  const fs::path base = cfg.parent_path();
  nlohmann::json j = nlohmann::json::parse(kWarm);
  j["warm_start_striker_extra_rollouts"] = 2;
  std::ofstream(base / "extra.json") << j.dump();
  const fs::path plain = base / "plain", extra = base / "extra", killed = base / "killed";
  test::FoosRun c = run("league --config " + cfg.string() + " --out " + plain.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  c = run("league --config " + (base / "extra.json").string() + " --out " + extra.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("warm start: strikers"));
  for (int i = 0; i < 2; ++i) {
    const std::string g = fmt::format("iter-0/goalkeepers/goalkeeper-{}.ckpt", i);
    const std::string s = fmt::format("iter-0/strikers/striker-{}.ckpt", i);
    EXPECT_TRUE(test::read_file_text(plain / g) == test::read_file_text(extra / g)) << g;
    EXPECT_FALSE(test::read_file_text(plain / s) == test::read_file_text(extra / s)) << s;
    EXPECT_EQ(load_agent_checkpoint((extra / s).string()).rollouts, 5) << "3 + 2 rollouts";
  }
  const auto first = lines(plain / "iter-0/progress/striker-0.csv");
  const auto both = lines(extra / "iter-0/progress/striker-0.csv");
  ASSERT_EQ(first.size(), 1u + 3u) << "the header and 3 rollouts";
  ASSERT_EQ(both.size(), 1u + 3u + 2u);
  // every column but the timings (wall_s second, and time/fps, sim_s, inference_s, update_s
  // last)
  auto numbers = [](const std::string& row) {
    std::vector<std::string> f;
    std::istringstream in(row);
    for (std::string x; std::getline(in, x, ',');) f.push_back(x);
    f.erase(f.end() - 4, f.end());
    f.erase(f.begin() + 1);
    return f;
  };
  for (size_t r = 0; r < first.size(); ++r)
    EXPECT_EQ(numbers(both[r]), numbers(first[r])) << "row " << r;
  EXPECT_EQ(both.back().substr(0, both.back().find(',')), std::to_string(5 * 8 * 32))
      << "the samples go on";
  EXPECT_EQ(lines(extra / "iter-0/progress/goalkeeper-1.csv").size(), 1u + 3u);
  const nlohmann::json w = read_json(extra / "warm-start/report.json");
  EXPECT_EQ(w["rollouts"], 3);
  EXPECT_EQ(w["striker_extra_rollouts"], 2);
  EXPECT_THAT(test::read_file_text(extra / "report.html"),
              HasSubstr("the strikers' extra training"));
  // the agents' play per striker figure (rl/agents/play_style.h), in the report too
  const nlohmann::json style = read_json(extra / "final/play_style.json");
  EXPECT_EQ(style["final_strikers_vs_tracker"]["striker_spawns_by_figure"].size(), 3u);
  EXPECT_THAT(test::read_file_text(extra / "report.html"),
              HasSubstr("goals, ball in front of striker figure 2 (z = +0.000 m)"));
  c = run(
      "league --no-report --config " + (base / "extra.json").string() + " --out " + killed.string(),
      "FOOS_LEAGUE_KILL_AT=strikers:0:1");
  EXPECT_TRUE(c.killed) << c.out;
  EXPECT_FALSE(fs::exists(killed / "warm-start/report.json"));
  c = run("league --no-report --resume " + killed.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  test::expect_same_league(extra, killed);
}

// striker_extra_rollouts_per_iteration: after an iteration's rollouts every agent trains,
// its strikers alone train more against the same opponents, in a batch of their own. The
// iteration's goalkeepers are those of the league without them, byte for byte; the strikers'
// rows of progress go on after their first ones; a kill during the extra rollouts resumes to
// the files of an uninterrupted league.
TEST(LeagueOptions, TheStrikersExtraRolloutsOfAnIterationLeaveItsKeepersAsTheyWere) {
  const char* plain_keys = R"({"ensemble": 2, "iterations": 1, "rollouts_per_iteration": 2,
    "striker_extra_rollouts_per_iteration": 0, "episodes_per_pair": 4,
    "cross_episodes_per_pair": 2, "warm_start": false,
    "train": {"num_envs": 8, "n_steps_per_env": 32, "minibatch_size": 64, "n_epochs": 2,
              "actor_layers": [16], "critic_layers": [16]}})";
  const fs::path cfg = fresh_config("plain.json", plain_keys);
  const fs::path base = cfg.parent_path();
  nlohmann::json j = nlohmann::json::parse(plain_keys);
  j["striker_extra_rollouts_per_iteration"] = 3;
  std::ofstream(base / "extra.json") << j.dump();
  const fs::path plain = base / "plain", extra = base / "extra", killed = base / "killed";
  test::FoosRun c = run("league --no-report --config " + cfg.string() + " --out " + plain.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  c = run("league --no-report --config " + (base / "extra.json").string() + " --out " +
          extra.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("train: strikers"));
  for (int i = 0; i < 2; ++i) {
    const std::string g = fmt::format("iter-1/goalkeepers/goalkeeper-{}.ckpt", i);
    const std::string s = fmt::format("iter-1/strikers/striker-{}.ckpt", i);
    EXPECT_TRUE(test::read_file_text(plain / g) == test::read_file_text(extra / g)) << g;
    EXPECT_FALSE(test::read_file_text(plain / s) == test::read_file_text(extra / s)) << s;
    EXPECT_EQ(load_agent_checkpoint((extra / s).string()).rollouts, 5) << "2 + 3 rollouts";
    EXPECT_EQ(load_agent_checkpoint((extra / g).string()).rollouts, 2);
  }
  const auto first = lines(plain / "iter-1/progress/striker-1.csv");
  const auto both = lines(extra / "iter-1/progress/striker-1.csv");
  ASSERT_EQ(first.size(), 1u + 2u) << "the header and 2 rollouts";
  ASSERT_EQ(both.size(), 1u + 2u + 3u);
  EXPECT_EQ(both[2].substr(0, both[2].find(',')), first[2].substr(0, first[2].find(',')));
  EXPECT_EQ(both.back().substr(0, both.back().find(',')), std::to_string(5 * 8 * 32))
      << "the samples go on";
  EXPECT_EQ(lines(extra / "iter-1/progress/goalkeeper-0.csv").size(), 1u + 2u);
  c = run(
      "league --no-report --config " + (base / "extra.json").string() + " --out " + killed.string(),
      "FOOS_LEAGUE_KILL_AT=strikers:1:1");
  EXPECT_TRUE(c.killed) << c.out;
  c = run("league --no-report --resume " + killed.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  test::expect_same_league(extra, killed);
}

// A league from another's warm start: --warm-start-from copies its iteration 0 and goes on
// with iteration 1 as the league itself did, to the byte; keys of the iterations may change,
// and so may a train key the warm start overrides; a key the warm start depends on may not,
// and the message names it.
TEST(LeagueOptions, ALeagueFromAnothersWarmStartGoesOnAsItDid) {
  const fs::path cfg = fresh_config("warm.json", kWarm);
  const fs::path base = cfg.parent_path();
  const fs::path whole = base / "whole", same = base / "same", mixed = base / "mixed";
  test::FoosRun c = run("league --no-report --config " + cfg.string() + " --out " + whole.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, HasSubstr("cloning"));
  // a leftover of a start that crashed while copying is removed
  fs::create_directories(base / "same.warm-start-from.tmp/iter-0");
  c = run("league --no-report --config " + cfg.string() + " --warm-start-from " + whole.string() +
          " --out " + same.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_THAT(c.out, Not(HasSubstr("cloning"))) << "the warm start is not run again";
  EXPECT_FALSE(fs::exists(base / "same.warm-start-from.tmp"));
  test::expect_same_league(whole, same);
  auto with = [&](const char* name, const nlohmann::json& keys) {
    nlohmann::json j = nlohmann::json::parse(kWarm);
    j.merge_patch(keys);
    std::ofstream(base / name) << j.dump();
    return (base / name).string();
  };
  // an iteration's key, and a train key that warm_start_train sets for the warm start
  // (quick's ent_coef), change the iterations alone
  c = run("league --no-report --config " +
          with("mix.json", {{"striker_opponent_mix", "idle"}, {"train", {{"ent_coef", 0.05}}}}) +
          " --warm-start-from " + whole.string() + " --out " + mixed.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  const std::string s1 = "iter-1/strikers/striker-0.ckpt";
  EXPECT_FALSE(test::read_file_text(whole / s1) == test::read_file_text(mixed / s1));
  const nlohmann::json t =
      nlohmann::json::parse(load_agent_checkpoint((mixed / s1).string()).train_config_json);
  EXPECT_THAT(t["opponent"].get<std::string>(), EndsWith("+idle"));
  EXPECT_EQ(t["ent_coef"], 0.05);
  // keys the warm start depends on: of the league config, of train, of warm_start_train
  for (const auto& [keys, named] : std::vector<std::pair<nlohmann::json, std::string>>{
           {{{"warm_start_rollouts", 4}}, "key 'warm_start_rollouts' is 3 there and 4"},
           {{{"warm_start_striker_extra_rollouts", 1}},
            "key 'warm_start_striker_extra_rollouts' is 0 there and 1"},
           {{{"seed", 2}}, "key 'seed' is 1 there and 2"},
           {{{"train", {{"learning_rate", 0.002}}}}, "key 'train.learning_rate' (the warm start"},
           {{{"warm_start_train", {{"n_epochs", 3}, {"ent_coef", 0.001}}}},
            "key 'warm_start_train.n_epochs' (the warm start's training config) is 10 there "
            "and 3"}}) {
    const fs::path out = base / "refused";
    c = run("league --no-report --config " + with("bad.json", keys) + " --warm-start-from " +
            whole.string() + " --out " + out.string());
    EXPECT_NE(c.rc, 0) << keys.dump();
    EXPECT_THAT(c.out, HasSubstr("--warm-start-from " + whole.string()));
    EXPECT_THAT(c.out, HasSubstr(named));
    EXPECT_FALSE(fs::exists(out)) << "nothing is written";
  }
  // a folder that is not empty, a league that never warm-started, one whose warm start has
  // not finished, and --resume with the option
  c = run("league --no-report --config " + cfg.string() + " --warm-start-from " + whole.string() +
          " --out " + same.string());
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr("the folder is not empty"));
  const fs::path cold = base / "cold";
  c = run("league --no-report --config " + with("cold.json", {{"warm_start", false}}) + " --out " +
          cold.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  c = run("league --no-report --config " + cfg.string() + " --warm-start-from " + cold.string() +
          " --out " + (base / "from-cold").string());
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr("that league has no warm start"));
  fs::remove(whole / "warm-start/report.json");
  c = run("league --no-report --config " + cfg.string() + " --warm-start-from " + whole.string() +
          " --out " + (base / "early").string());
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr("its warm start has not finished"));
  c = run("league --no-report --resume " + same.string() + " --warm-start-from " + whole.string());
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr("--resume continues one"));
}

// The warm start's own keys. The search plans each spawn against one keeper of
// warm_start_demos_opponent, in turn: the demonstrations against the idle keeper show its rod
// standing still (the observation's last channel, `opponent`, never changes), those against
// the tracker show it moving. warm_start_train sets the warm start's settings alone: equal to
// train's it changes no file, and fewer epochs change the warm-started agents.
TEST(LeagueOptions, TheWarmStartPlansAgainstEachKeeperAndTrainsWithItsOwnSettings) {
  const fs::path base = fresh_config("unused.json", "{}").parent_path();
  auto league = [&](const char* name, const nlohmann::json& keys) {
    nlohmann::json j = nlohmann::json::parse(kWarm);
    j["warm_start_spawns"] = 4;
    j.update(keys);
    std::ofstream(base / (std::string(name) + ".json")) << j.dump();
    const fs::path out = base / name;
    const test::FoosRun c =
        run("league --no-report --config " + (base / (std::string(name) + ".json")).string() +
            " --out " + out.string());
    EXPECT_EQ(c.rc, 0) << c.out;
    return out;
  };
  // per spawn start: how many of its episodes show the keeper's rod still, and moving
  using Counts = std::map<std::vector<float>, std::pair<int, int>>;
  auto keeper_motion = [](const fs::path& dir) {
    const Demonstrations d = load_demonstrations((dir / "warm-start/striker.demos").string());
    EXPECT_EQ(d.channels.back(), "opponent");
    const size_t D = size_t(d.obs_dim), k = 4;  // the opponent channel: the last 4 values
    Counts counts;
    for (const DemoEpisode& e : d.episodes) {
      bool still = true;
      for (size_t t = 1; t < size_t(e.steps()); ++t)
        for (size_t c = D - k; c < D; ++c) still = still && e.obs[t * D + c] == e.obs[c];
      auto& n = counts[{e.start.pos, e.start.pos + 3}];
      (still ? n.first : n.second) += 1;
    }
    return std::make_pair(d.opponent, counts);
  };
  const auto [idle_name, idle] =
      keeper_motion(league("idle", {{"warm_start_demos_opponent", "idle"}}));
  EXPECT_EQ(idle_name, "idle");
  ASSERT_FALSE(idle.empty());
  for (const auto& [start, n] : idle) EXPECT_EQ(n.second, 0) << "the idle keeper never moves";
  // warm_start_demos_simplify: the same spawns' plans, reduced to what their goals need,
  // hold the rod still (the centre bin) far more often
  auto held = [](const fs::path& dir) {
    const Demonstrations d = load_demonstrations((dir / "warm-start/striker.demos").string());
    int64_t centre = 0, all = 0;
    for (const DemoEpisode& e : d.episodes)
      for (int32_t b : e.bins) centre += b == (d.action_bins - 1) / 2, ++all;
    return double(centre) / double(std::max<int64_t>(1, all));
  };
  const fs::path simple = league(
      "simple", {{"warm_start_demos_opponent", "idle"}, {"warm_start_demos_simplify", true}});
  EXPECT_GT(held(simple), held(base / "idle") + 0.2);
  EXPECT_EQ(read_json(simple / "config.json")["warm_start_demos_simplify"], true);
  const fs::path mixed = league("mixed", {{"warm_start_demos_opponent", "idle+tracker"},
                                          {"warm_start_train", nlohmann::json::object()}});
  const auto [mixed_name, both] = keeper_motion(mixed);
  EXPECT_EQ(mixed_name, "idle+tracker");
  int still_spawns = 0, moving_spawns = 0;
  for (const auto& [start, n] : both) {
    EXPECT_TRUE(n.first == 0 || n.second == 0) << "each spawn is planned against one keeper";
    still_spawns += n.second == 0, moving_spawns += n.second > 0;
  }
  EXPECT_GT(still_spawns, 0);
  EXPECT_GT(moving_spawns, 0) << "the tracker keeper follows the ball";
  EXPECT_EQ(read_json(mixed / "warm-start/report.json")["demonstrations_opponent"], "idle+tracker");
  // warm_start_train: train's own n_epochs (2) changes nothing; 1 epoch and 1 cloning pass
  // change the warm-started agents and are reported
  const fs::path same = league("same", {{"warm_start_demos_opponent", "idle+tracker"},
                                        {"warm_start_train", {{"n_epochs", 2}}}});
  const fs::path fewer =
      league("fewer", {{"warm_start_demos_opponent", "idle+tracker"},
                       {"warm_start_train", {{"n_epochs", 1}, {"pretrain_epochs", 1}}}});
  for (const char* f : {"iter-0/strikers/striker-0.ckpt", "iter-0/goalkeepers/goalkeeper-1.ckpt",
                        "iter-1/strikers/striker-1.ckpt", "warm-start/striker.demos"})
    EXPECT_TRUE(test::read_file_text(mixed / f) == test::read_file_text(same / f)) << f;
  EXPECT_FALSE(test::read_file_text(mixed / "iter-0/strikers/striker-0.ckpt") ==
               test::read_file_text(fewer / "iter-0/strikers/striker-0.ckpt"));
  EXPECT_FALSE(test::read_file_text(mixed / "iter-0/goalkeepers/goalkeeper-0.ckpt") ==
               test::read_file_text(fewer / "iter-0/goalkeepers/goalkeeper-0.ckpt"));
  const nlohmann::json w = read_json(fewer / "warm-start/report.json");
  EXPECT_EQ(w["cloning_epochs"], 1);
  EXPECT_EQ(w["train"]["n_epochs"], 1);
  EXPECT_EQ(read_json(fewer / "config.json")["warm_start_train"]["n_epochs"], 1);
  // the league's report shows the warm start: its keepers, its clones and its own settings
  const test::FoosRun r = run("report " + fewer.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  const std::string html = test::read_file_text(fewer / "report.html");
  EXPECT_THAT(html, HasSubstr("Warm start (iteration 0)"));
  EXPECT_THAT(html, HasSubstr("against the idle and tracker goalkeepers"));
  EXPECT_THAT(html, HasSubstr("striker 1 cloned (1 epoch)"));
  EXPECT_THAT(html, HasSubstr("warm_start_train"));
}

// A league folder written before the game's rules, the warm start, the pool and the mix
// were keys: its config.json has none of them, and it resumes as it was run (the table's
// own rules, from scratch, the ensemble as the pool, no mix), whatever the preset does now.
TEST(LeagueOptions, AFolderFromBeforeTheOptionsResumesAsItWasRun) {
  const fs::path cfg =
      fresh_config("old.json", R"({"ensemble": 2, "iterations": 2, "rollouts_per_iteration": 2,
    "episodes_per_pair": 4, "cross_episodes_per_pair": 2, "warm_start": false, "game": {},
    "selection": "return", "opponent_pool": "ensemble", "striker_opponent_mix": "",
    )" + std::string(kTinyTrain) + "}");
  const fs::path base = cfg.parent_path();
  const fs::path whole = base / "whole", old = base / "old";
  test::FoosRun c = run("league --no-report --config " + cfg.string() + " --out " + whole.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  c = run("league --no-report --config " + cfg.string() + " --out " + old.string(),
          "FOOS_LEAGUE_KILL_AT=train:2:1");
  ASSERT_TRUE(c.killed) << c.out;
  nlohmann::json written = read_json(old / "config.json");
  for (const char* key : {"game", "warm_start", "opponent_pool", "striker_opponent_mix"})
    written.erase(key);
  std::ofstream(old / "config.json") << written.dump(2) << "\n";
  c = run("league --no-report --resume " + old.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  EXPECT_FALSE(fs::exists(old / "warm-start"));
  fs::copy_file(whole / "config.json", old / "config.json", fs::copy_options::overwrite_existing);
  test::expect_same_league(whole, old);
}

// The opponent pool: every earlier iteration's agents and the scripted ones are candidates;
// each agent's opponent is its strongest candidate in iter-k/pool.json's matrices, and a
// league killed in the pool's sweep or in training resumes with the same files.
TEST(LeagueOptions, ThePoolOffersEveryEarlierIterationAndResumes) {
  const fs::path cfg =
      fresh_config("pool.json", R"({"ensemble": 2, "iterations": 3, "rollouts_per_iteration": 2,
    "episodes_per_pair": 8, "cross_episodes_per_pair": 2, "warm_start": false,
    "selection": "event_return", "opponent_pool": "history", "history_opponents": 0,
    )" + std::string(kTinyTrain) + "}");
  const fs::path base = cfg.parent_path();
  const fs::path whole = base / "whole";
  test::FoosRun c = run("league --no-report --config " + cfg.string() + " --out " + whole.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  for (int k = 1; k <= 3; ++k) {
    const nlohmann::json pool = read_json(whole / fmt::format("iter-{}/pool.json", k));
    // the ensemble, 2 agents of each iteration before the ensemble's, the scripted ones
    const size_t earlier = size_t(2 * (k - 1));
    ASSERT_EQ(pool["strikers"].size(), 2 + earlier + 1) << k;
    ASSERT_EQ(pool["goalkeepers"].size(), 2 + earlier + 2) << k;
    EXPECT_EQ(pool["strikers"].back(), "tracker");
    EXPECT_EQ(pool["goalkeepers"][2 + earlier], "idle");
    if (k == 3) EXPECT_EQ(pool["goalkeepers"][2], "iter-0/goalkeepers/goalkeeper-0.ckpt");
    const nlohmann::json o = read_json(whole / fmt::format("iter-{}/opponents.json", k));
    const auto& rows = pool["ensemble_strikers_vs_every_goalkeeper"];
    const auto& cols = pool["every_striker_vs_ensemble_goalkeepers"];
    for (size_t i = 0; i < 2; ++i) {
      // a striker trains against the candidate it does worst against (ties: the first)
      size_t best = 0;
      for (size_t j = 1; j < rows[i].size(); ++j)
        if (rows[i][j]["selection"].get<double>() < rows[i][best]["selection"].get<double>())
          best = j;
      EXPECT_EQ(o["striker_opponents"][i].get<size_t>(), best) << k;
      EXPECT_EQ(o["strikers"][i]["opponent"], pool["goalkeepers"][best]) << k;
      size_t strongest = 0;
      for (size_t j = 1; j < cols[i].size(); ++j)
        if (cols[i][j]["selection"].get<double>() > cols[i][strongest]["selection"].get<double>())
          strongest = j;
      EXPECT_EQ(o["goalkeeper_opponents"][i].get<size_t>(), strongest) << k;
      EXPECT_EQ(o["goalkeepers"][i]["opponent"], pool["strikers"][strongest]) << k;
    }
  }
  for (const char* at : {"sweep:3", "train:3:1"}) {
    const fs::path killed = base / (std::string("killed-") + (at[0] == 's' ? "sweep" : "train"));
    c = run("league --no-report --config " + cfg.string() + " --out " + killed.string(),
            std::string("FOOS_LEAGUE_KILL_AT=") + at);
    ASSERT_TRUE(c.killed) << at << ": " << c.out;
    if (at[0] == 't') {
      // the choice the resume reads indexes the pool, and the league file says how far
      const LeagueCheckpoint l = load_league_checkpoint((killed / "league.league").string());
      EXPECT_EQ(l.striker_candidates, 2 + 4 + 2);
      EXPECT_EQ(l.goalkeeper_candidates, 2 + 4 + 1);
    }
    if (at[0] == 't') {
      // resumed without the pool, the recorded indices would name other opponents: refused
      const fs::path changed = base / "changed";
      fs::copy(killed, changed, fs::copy_options::recursive);
      nlohmann::json j = read_json(changed / "config.json");
      j["opponent_pool"] = "ensemble";
      std::ofstream(changed / "config.json") << j.dump(2) << "\n";
      c = run("league --no-report --resume " + changed.string());
      EXPECT_NE(c.rc, 0);
      EXPECT_THAT(
          c.out,
          HasSubstr(
              "its chosen opponents index 7 striker candidates, this league's config gives 2"));
    }
    c = run("league --no-report --resume " + killed.string());
    ASSERT_EQ(c.rc, 0) << at << ": " << c.out;
    test::expect_same_league(whole, killed);
  }
}

// The k strongest opponents: each learner's k worst results in the pool's sweep, the
// strongest first, share its environments with the opponent mix; resumed from a kill in the
// training as if uninterrupted.
TEST(LeagueOptions, EachLearnerTrainsAgainstItsKStrongestOpponents) {
  const fs::path cfg =
      fresh_config("top2.json", R"({"ensemble": 2, "iterations": 2, "rollouts_per_iteration": 2,
    "episodes_per_pair": 8, "cross_episodes_per_pair": 2, "warm_start": false,
    "selection": "event_return", "opponent_pool": "history", "strongest_opponents": 2,
    "history_opponents": 0,
    "striker_opponent_mix": "idle+tracker", "goalkeeper_opponent_mix": "tracker",
    )" + std::string(kTinyTrain) + "}");
  const fs::path base = cfg.parent_path();
  const fs::path whole = base / "whole";
  test::FoosRun c = run("league --no-report --config " + cfg.string() + " --out " + whole.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  // candidates in the order the selection ranks them: lower first for a striker's keepers
  // (ascending), higher first for a keeper's strikers; ties keep the lower index
  auto ranked = [](const nlohmann::json& values, bool ascending) {
    std::vector<size_t> order(values.size());
    for (size_t j = 0; j < order.size(); ++j) order[j] = j;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      const double va = values[a]["selection"], vb = values[b]["selection"];
      return ascending ? va < vb : va > vb;
    });
    return order;
  };
  for (int k = 1; k <= 2; ++k) {
    const nlohmann::json pool = read_json(whole / fmt::format("iter-{}/pool.json", k));
    const nlohmann::json o = read_json(whole / fmt::format("iter-{}/opponents.json", k));
    EXPECT_EQ(o["strongest_opponents"], 2);
    ASSERT_EQ(o["striker_opponents"].size(), 4u);
    ASSERT_EQ(o["goalkeeper_opponents"].size(), 4u);
    for (size_t i = 0; i < 2; ++i) {
      const auto sr = ranked(pool["ensemble_strikers_vs_every_goalkeeper"][i], true);
      const auto gr = ranked(pool["every_striker_vs_ensemble_goalkeepers"][i], false);
      for (size_t r = 0; r < 2; ++r) {
        EXPECT_EQ(o["striker_opponents"][2 * i + r].get<size_t>(), sr[r]) << k << " " << i;
        EXPECT_EQ(o["strikers"][i]["opponents"][r], pool["goalkeepers"][sr[r]]);
        EXPECT_EQ(o["goalkeeper_opponents"][2 * i + r].get<size_t>(), gr[r]) << k << " " << i;
        EXPECT_EQ(o["goalkeepers"][i]["opponents"][r], pool["strikers"][gr[r]]);
      }
      EXPECT_EQ(o["strikers"][i]["opponent"], o["strikers"][i]["opponents"][0]);
      EXPECT_NE(sr[0], sr[1]);
      // the agent trained against both, then the mix's scripted players, one environment each
      for (Role role : {Role::striker, Role::goalkeeper}) {
        const char* side = role == Role::striker ? "strikers" : "goalkeepers";
        const std::string file = (whole / league_agent_path(k, role, int(i))).string();
        const nlohmann::json t =
            nlohmann::json::parse(load_agent_checkpoint(file).train_config_json);
        const std::string first = o[side][i]["opponents"][0], second = o[side][i]["opponents"][1];
        EXPECT_EQ(t["opponent"],
                  first + "+" + second + (role == Role::striker ? "+idle+tracker" : "+tracker"))
            << file;
      }
    }
  }
  const fs::path killed = base / "killed";
  c = run("league --no-report --config " + cfg.string() + " --out " + killed.string(),
          "FOOS_LEAGUE_KILL_AT=train:2:1");
  ASSERT_TRUE(c.killed) << c.out;
  {
    // resumed with another k, the recorded choice does not fit: refused, naming the key
    const fs::path changed = base / "changed";
    fs::copy(killed, changed, fs::copy_options::recursive);
    nlohmann::json j = read_json(changed / "config.json");
    j["strongest_opponents"] = 1;
    std::ofstream(changed / "config.json") << j.dump(2) << "\n";
    c = run("league --no-report --resume " + changed.string());
    EXPECT_NE(c.rc, 0);
    EXPECT_THAT(c.out, HasSubstr("x (strongest_opponents 1 + history_opponents 0) = 2 per side"));
  }
  c = run("league --no-report --resume " + killed.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  test::expect_same_league(whole, killed);
  // more than the ensemble is refused, naming the key
  std::ofstream(base / "bad.json") << R"({"ensemble": 2, "strongest_opponents": 3})";
  c = run("league --no-report --config " + (base / "bad.json").string() + " --out " +
          (base / "bad").string());
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr("key 'strongest_opponents': 3 exceeds the ensemble's 2"));
}

// History opponents: after its strongest, each learner draws h more from its other
// candidates, afresh every iteration, the same after a resume.
TEST(LeagueOptions, HistoryOpponentsAreDrawnFromTheOtherCandidates) {
  const fs::path cfg =
      fresh_config("hist.json", R"({"ensemble": 3, "iterations": 2, "rollouts_per_iteration": 2,
    "episodes_per_pair": 4, "cross_episodes_per_pair": 2, "warm_start": false,
    "selection": "event_return", "opponent_pool": "history", "history_opponents": 2,
    )" + std::string(kTinyTrain) + "}");
  const fs::path base = cfg.parent_path();
  const fs::path whole = base / "whole";
  test::FoosRun c = run("league --no-report --config " + cfg.string() + " --out " + whole.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  std::set<std::vector<int>> draws;
  for (int k = 1; k <= 2; ++k) {
    const nlohmann::json pool = read_json(whole / fmt::format("iter-{}/pool.json", k));
    const nlohmann::json o = read_json(whole / fmt::format("iter-{}/opponents.json", k));
    EXPECT_EQ(o["history_opponents"], 2);
    for (const char* side : {"striker_opponents", "goalkeeper_opponents"}) {
      const bool striker = side[0] == 's';
      const size_t candidates = pool[striker ? "goalkeepers" : "strikers"].size();
      ASSERT_EQ(o[side].size(), 9u) << "3 per agent: the strongest and 2 drawn";
      for (size_t i = 0; i < 3; ++i) {
        const std::vector<int> mine(o[side].begin() + 3 * i, o[side].begin() + 3 * i + 3);
        // the first is the strongest, as with the strongest alone
        const auto& values = striker ? pool["ensemble_strikers_vs_every_goalkeeper"][i]
                                     : pool["every_striker_vs_ensemble_goalkeepers"][i];
        size_t best = 0;
        for (size_t j = 1; j < values.size(); ++j) {
          const double v = values[j]["selection"], b = values[best]["selection"];
          if (striker ? v < b : v > b) best = j;
        }
        EXPECT_EQ(size_t(mine[0]), best) << side << " " << i;
        EXPECT_EQ(std::set<int>(mine.begin(), mine.end()).size(), 3u) << "three different";
        for (int m : mine) EXPECT_LT(size_t(m), candidates);
        draws.insert({mine[1], mine[2]});
        const nlohmann::json& names = o[striker ? "strikers" : "goalkeepers"][i]["opponents"];
        ASSERT_EQ(names.size(), 3u);
        EXPECT_EQ(names[2], pool[striker ? "goalkeepers" : "strikers"][size_t(mine[2])]);
      }
    }
  }
  EXPECT_GT(draws.size(), 1u) << "the draws differ between learners and iterations";
  const fs::path killed = base / "killed";
  c = run("league --no-report --config " + cfg.string() + " --out " + killed.string(),
          "FOOS_LEAGUE_KILL_AT=train:2:1");
  ASSERT_TRUE(c.killed) << c.out;
  c = run("league --no-report --resume " + killed.string());
  ASSERT_EQ(c.rc, 0) << c.out;
  test::expect_same_league(whole, killed);
  // more draws than other candidates: rounds over the rest, each met before any twice; with
  // none left, over the strongest. Ensemble 3 and its own pool: 2 others for h = 4.
  const fs::path small = fresh_config("hist_small.json", R"({"ensemble": 3, "iterations": 1,
    "rollouts_per_iteration": 1, "episodes_per_pair": 4, "cross_episodes_per_pair": 0,
    "warm_start": false, "opponent_pool": "ensemble", "history_opponents": 4,
    )" + std::string(kTinyTrain) + "}");
  c = run("league --no-report --config " + small.string() + " --out " + (base / "small").string());
  ASSERT_EQ(c.rc, 0) << c.out;
  const nlohmann::json o = read_json(base / "small" / "iter-1" / "opponents.json");
  auto set_of = [](const nlohmann::json& v, size_t from, size_t to) {
    return std::set<int>(v.begin() + std::ptrdiff_t(from), v.begin() + std::ptrdiff_t(to));
  };
  for (const char* side : {"striker_opponents", "goalkeeper_opponents"}) {
    ASSERT_EQ(o[side].size(), 15u) << "5 per agent: the strongest and 4 drawn";
    for (size_t i = 0; i < 3; ++i) {
      std::set<int> others = {0, 1, 2};
      others.erase(o[side][5 * i].get<int>());
      EXPECT_EQ(set_of(o[side], 5 * i + 1, 5 * i + 3), others) << side << i << ": round 1";
      EXPECT_EQ(set_of(o[side], 5 * i + 3, 5 * i + 5), others) << side << i << ": round 2";
    }
  }
  nlohmann::json j = read_json(small);
  j["strongest_opponents"] = 3;
  j["history_opponents"] = 3;
  std::ofstream(small) << j.dump();
  c = run("league --no-report --config " + small.string() + " --out " + (base / "none").string());
  ASSERT_EQ(c.rc, 0) << c.out;
  const nlohmann::json none = read_json(base / "none" / "iter-1" / "opponents.json");
  for (const char* side : {"striker_opponents", "goalkeeper_opponents"})
    for (size_t i = 0; i < 3; ++i) {
      ASSERT_EQ(none[side].size(), 18u);
      EXPECT_EQ(set_of(none[side], 6 * i + 3, 6 * i + 6), (std::set<int>{0, 1, 2}))
          << "a round over the three strongest";
    }
}

// striker_training_spawns: the strikers' training in front of the striker changes what
// they learn and leaves the keepers' training of the same iteration as it was (each
// learner's environments spawn by their own rule in the one batch).
TEST(LeagueOptions, TheStrikersTrainOnTheirOwnSpawnsAndTheKeepersAsBefore) {
  const std::string keys = R"({"ensemble": 2, "iterations": 1, "rollouts_per_iteration": 2,
    "episodes_per_pair": 4, "cross_episodes_per_pair": 0, "warm_start": false,
    "striker_training_spawns": "SPAWNS", )" +
                           std::string(kTinyTrain) + "}";
  auto league = [&](const std::string& spawns) {
    std::string text = keys;
    text.replace(text.find("SPAWNS"), 6, spawns);
    const fs::path cfg = test_dir() / ("spawns-" + spawns + ".json");
    std::ofstream(cfg) << text;
    const fs::path out = cfg.parent_path() / ("league-" + spawns);
    const test::FoosRun c =
        run("league --no-report --config " + cfg.string() + " --out " + out.string());
    EXPECT_EQ(c.rc, 0) << c.out;
    return out;
  };
  fresh_config("none.json", "{}");  // empties the test's own folder
  const fs::path alternate = league("alternate"), striker = league("striker");
  for (int i = 0; i < 2; ++i) {
    const auto params = [&](const fs::path& dir, Role role) {
      return load_agent_checkpoint((dir / league_agent_path(1, role, i)).string()).params;
    };
    const auto ka = params(alternate, Role::goalkeeper), ks = params(striker, Role::goalkeeper);
    ASSERT_EQ(ka.size(), ks.size());
    for (size_t t = 0; t < ka.size(); ++t) EXPECT_EQ(ka[t].data, ks[t].data) << "keeper " << i;
    const auto sa = params(alternate, Role::striker), ss = params(striker, Role::striker);
    bool differ = false;
    for (size_t t = 0; t < sa.size(); ++t) differ = differ || sa[t].data != ss[t].data;
    EXPECT_TRUE(differ) << "striker " << i << " trained on other spawns";
  }
  std::ofstream(test_dir() / "bad.json") << R"({"striker_training_spawns": "keeper"})";
  const test::FoosRun bad =
      run("league --no-report --config " + (test_dir() / "bad.json").string() + " --out " +
          (test_dir() / "bad").string());
  EXPECT_NE(bad.rc, 0);
  EXPECT_THAT(bad.out, HasSubstr("striker_training_spawns"));
}

// An opponent mix: every learner's environments shared in turn between its chosen opponent
// and the mix's scripted players, recorded as the opponent the agent trained against.
TEST(LeagueOptions, AnOpponentMixSharesEveryLearnersEnvironments) {
  const fs::path cfg =
      fresh_config("mix.json", R"({"ensemble": 2, "iterations": 1, "rollouts_per_iteration": 2,
    "episodes_per_pair": 4, "cross_episodes_per_pair": 2, "warm_start": false,
    "history_opponents": 0,
    "striker_opponent_mix": "idle+tracker", "goalkeeper_opponent_mix": "tracker",
    )" + std::string(kTinyTrain) + "}");
  const fs::path base = cfg.parent_path();
  test::FoosRun c =
      run("league --no-report --config " + cfg.string() + " --out " + (base / "league").string());
  ASSERT_EQ(c.rc, 0) << c.out;
  const nlohmann::json o = read_json(base / "league/iter-1/opponents.json");
  for (Role role : {Role::striker, Role::goalkeeper})
    for (int i = 0; i < 2; ++i) {
      const std::string file = (base / "league" / league_agent_path(1, role, i)).string();
      const nlohmann::json t = nlohmann::json::parse(load_agent_checkpoint(file).train_config_json);
      const std::string chosen =
          o[role == Role::striker ? "strikers" : "goalkeepers"][size_t(i)]["opponent"];
      EXPECT_EQ(t["opponent"], chosen + (role == Role::striker ? "+idle+tracker" : "+tracker"))
          << file;
    }
  // a mix of anything but scripted players is refused, naming the key
  std::ofstream(base / "bad.json") << R"({"striker_opponent_mix": "idle+champion"})";
  c = run("league --no-report --config " + (base / "bad.json").string() + " --out " +
          (base / "bad").string());
  EXPECT_NE(c.rc, 0);
  EXPECT_THAT(c.out, HasSubstr("striker_opponent_mix"));
  EXPECT_THAT(c.out, HasSubstr("'idle+champion' is not a scripted policy"));
}

TEST(LeagueOptions, TheGamesRulesAreAKeyOfTheLeagueConfig) {
  const LeagueConfig c = parse_league_config(
      R"({"game": {"reward": {"terminal_shaping": "invariant"},
                   "episode": {"possession_limit": 4, "goalkeeper_spawn_reach": false}}})",
      "my.json", league_preset("quick"));
  const EnvConfig e = league_env_config(c);
  EXPECT_EQ(e.reward.terminal_shaping, TerminalShaping::invariant);
  EXPECT_EQ(e.table.possession_limit, 4.0f);
  EXPECT_FALSE(e.table.goalkeeper_spawn_reach);
  EXPECT_EQ(e.task, Task::game);
  EXPECT_FLOAT_EQ(e.reward.shaping_gamma, float(c.train.gamma)) << "the agents' gamma stays";
}

TEST(LeagueOptions, TheEventReturnCountsTheEventsAtTheirRewards) {
  EpisodeTally t;
  const double none[kNumRoles] = {0, 0};
  for (uint8_t e : {uint8_t(kEventGoal), uint8_t(kEventGoal), uint8_t(kEventBehindStriker),
                    uint8_t(kEventStrikerFoul), uint8_t(kEventGoalkeeperFoul),
                    uint8_t(kEventStopped), uint8_t(kEventTimeout), uint8_t(kEventGoal)})
    t.add(e, none, 10);
  RewardDesc w;
  w.goal = 1.0f, w.behind_striker = -0.1f, w.striker_foul = -0.3f, w.goalkeeper_foul = 0.2f;
  EXPECT_NEAR(t.event_return(w), (3 * 1.0 - 0.1 - 0.3 + 0.2) / 8, 1e-7);
  EXPECT_EQ(t.fouls[int(Role::striker)], 1);
  EXPECT_EQ(t.fouls[int(Role::goalkeeper)], 1);
  TournamentResult r;
  r.strikers = 1, r.goalkeepers = 2, r.reward = w;
  r.pairs = {t, EpisodeTally{}};
  r.pairs[1].add(kEventGoal, none, 5);
  const std::vector<double> m = r.event_return();
  ASSERT_EQ(m.size(), 2u);
  EXPECT_NEAR(m[1], 1.0, 1e-7);
  // striker 0 did worse against goalkeeper 0: its strongest opponent
  EXPECT_EQ(strongest_opponents(m, 1, 2).striker_opponents[0], 0);
}

}  // namespace
}  // namespace foos
