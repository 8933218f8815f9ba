// The open-loop search (rl/search/planner.h), demonstrations (rl/search/demonstrations.h),
// behaviour cloning (rl/train/pretrain.h), and foos plan / foos train --pretrain end to end.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rl/agents/episode_runner.h"
#include "rl/search/demonstrations.h"
#include "rl/search/planner.h"
#include "rl/train/pretrain.h"
#include "rl/train/trainer.h"
#include "tests/rl/foos_cli.h"

namespace foos {
namespace {

namespace fs = std::filesystem;

EnvConfig striker_task() {
  EnvConfig cfg;
  cfg.task = Task::striker;
  cfg.goalkeeper_present = false;
  return cfg;
}

// A search small enough for a test: 512 sequences, 4 iterations, one thread.
PlanConfig small_plan() {
  return {.population = 512, .iterations = 4, .seed = 3, .threads = 1};
}

// Plays `seq` from `start` in a batch of one environment; the first episode's events and
// length.
EndedEpisode replay(const EnvConfig& cfg, const BallStart& start, const ActionSequence& seq) {
  BatchEnv env(cfg, 1, 99, 1);
  env.set_ball_start(start);
  SequencePolicy me(cfg.action_space, cfg.action_bins);
  std::vector<ActionSequence> v = {seq};
  me.set_sequences(&v);
  RunnerOptions opt;
  opt.episodes_per_env = 1;
  EpisodeRunner runner(env, {Match(0, 1).set(Role::striker, &me)}, opt);
  runner.reset();
  for (int t = 0; t < 600 && !runner.quota_met(); ++t) {
    runner.play_step();
    if (!runner.ended().empty()) return runner.ended().front();
  }
  return {};
}

TEST(Plan, SolvesTrainingSpawnsWithSequencesThatReplayToTheirGoal) {
  const EnvConfig cfg = striker_task();
  const std::vector<BallStart> starts = sample_spawns(cfg, 4, 11);
  PlanConfig pc = small_plan();
  pc.goals_kept = 4;
  const std::vector<SpawnPlan> plans = plan_spawns(cfg, starts, nullptr, pc);
  ASSERT_EQ(plans.size(), 4u);
  for (const SpawnPlan& p : plans) {
    ASSERT_TRUE(p.solved) << "spawn z " << p.start.pos[2];
    EXPECT_EQ(p.best.steps(), p.steps_to_goal);
    ASSERT_FALSE(p.goals.empty());
    // every kept sequence, played alone from the spawn, scores at its last step
    for (const ActionSequence& q : p.goals) {
      const EndedEpisode e = replay(cfg, p.start, q);
      EXPECT_TRUE(e.events & kEventGoal);
      EXPECT_EQ(e.steps, q.steps());
      EXPECT_GE(q.steps(), p.steps_to_goal);  // the best is the fastest
    }
  }
}

// The entries of a sequence that do not hold the rod still (bins other than the centre).
int active_entries(const ActionSequence& q, int bins) {
  int n = 0;
  for (int32_t b : q.bins) n += b != (bins - 1) / 2;
  return n;
}

TEST(Plan, SimplifiedGoalsScoreAndNeedEveryEntryTheyKeep) {
  const EnvConfig cfg = striker_task();
  const int centre = (cfg.action_bins - 1) / 2;
  const std::vector<BallStart> starts = sample_spawns(cfg, 4, 11);
  PlanConfig pc = small_plan();
  pc.goals_kept = 4;
  const std::vector<SpawnPlan> raw = plan_spawns(cfg, starts, nullptr, pc);
  pc.simplify = true;
  const std::vector<SpawnPlan> simple = plan_spawns(cfg, starts, nullptr, pc);
  ASSERT_EQ(simple.size(), raw.size());
  int raw_active = 0, simple_active = 0;
  for (size_t i = 0; i < simple.size(); ++i) {
    const SpawnPlan& p = simple[i];
    ASSERT_TRUE(p.solved);
    EXPECT_EQ(p.best.bins, raw[i].best.bins);  // the search's own best is kept as found
    ASSERT_FALSE(p.goals.empty());
    EXPECT_LE(p.goals.size(), raw[i].goals.size());  // equal ones are kept once
    for (const ActionSequence& q : raw[i].goals) raw_active += active_entries(q, cfg.action_bins);
    for (size_t g = 0; g < p.goals.size(); ++g) {
      const ActionSequence& q = p.goals[g];
      for (size_t h = 0; h < g; ++h) EXPECT_NE(p.goals[h].bins, q.bins);
      simple_active += active_entries(q, cfg.action_bins);
      // it scores at its last step, as the search's goals do
      const EndedEpisode e = replay(cfg, p.start, q);
      EXPECT_TRUE(e.events & kEventGoal);
      EXPECT_EQ(e.steps, q.steps());
      // and none of its active entries can be held still without losing the goal within
      // the search's horizon
      for (size_t k = 0; k < q.bins.size(); ++k) {
        if (q.bins[k] == centre) continue;
        ActionSequence c = q;
        c.bins[k] = centre;
        const EndedEpisode r = replay(cfg, p.start, c);
        EXPECT_FALSE((r.events & kEventGoal) && r.steps <= pc.horizon)
            << "spawn " << i << " goal " << g << " entry " << k;
      }
    }
  }
  // the search's noise is most of what the raw goals hold
  EXPECT_LT(simple_active, raw_active / 2) << simple_active << " of " << raw_active;
}

// Entries of a's first `steps` steps that differ from b's (b held still past its end).
int differing(const ActionSequence& a, const ActionSequence& b, int steps, int centre) {
  int n = 0;
  for (size_t k = 0; k < size_t(steps) * 2; ++k)
    n += a.bins[k] != (k < b.bins.size() ? b.bins[k] : centre);
  return n;
}

TEST(Plan, APriorThatScoresIsKeptAndOneThatDoesNotIsChangedLittle) {
  const EnvConfig cfg = striker_task();
  const int centre = (cfg.action_bins - 1) / 2;
  const std::vector<BallStart> starts = sample_spawns(cfg, 4, 11);
  const PlanConfig pc = small_plan();
  const std::vector<SpawnPlan> raw = plan_spawns(cfg, starts, nullptr, pc);
  // priors: the search's own goals for spawns 0 and 1 (they score), the rod held still for
  // 2 and 3 (a ball at rest in front of the striker never scores by itself)
  std::vector<ActionSequence> priors(starts.size());
  for (size_t i = 0; i < starts.size(); ++i) {
    ASSERT_TRUE(raw[i].solved);
    priors[i].space = cfg.action_space;
    if (i < 2) priors[i] = raw[i].best;
  }
  PlanConfig guided = pc;
  guided.seed = 4;  // another stream: a kept prior is not the same draw found again
  const std::vector<SpawnPlan> p = plan_spawns(cfg, starts, nullptr, guided, {}, &priors);
  ASSERT_EQ(p.size(), starts.size());
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(p[i].prior_scored);
    ASSERT_TRUE(p[i].solved);
    EXPECT_EQ(p[i].changes, 0);
    EXPECT_EQ(p[i].best.bins, raw[i].best.bins);  // a scoring prior is kept
  }
  for (size_t i = 2; i < 4; ++i) {
    EXPECT_FALSE(p[i].prior_scored);
    ASSERT_TRUE(p[i].solved) << "spawn " << i;
    const EndedEpisode e = replay(cfg, starts[i], p[i].best);
    EXPECT_TRUE(e.events & kEventGoal);
    EXPECT_EQ(e.steps, p[i].steps_to_goal);
    EXPECT_EQ(p[i].changes, differing(p[i].best, priors[i], p[i].steps_to_goal, centre));
    // the unguided search moves the rod in most entries; from the still rod, the correction
    // moves it in far fewer
    const int unguided = differing(raw[i].best, priors[i], raw[i].steps_to_goal, centre);
    EXPECT_LT(p[i].changes, unguided / 2) << p[i].changes << " against " << unguided;
  }
  std::vector<ActionSequence> too_few(1);
  EXPECT_THROW(plan_spawns(cfg, starts, nullptr, guided, {}, &too_few), std::invalid_argument);
  std::vector<ActionSequence> bad_bin = priors;
  bad_bin[1].bins[0] = cfg.action_bins;  // outside [0, bins)
  EXPECT_THROW(plan_spawns(cfg, starts, nullptr, guided, {}, &bad_bin), std::invalid_argument);
  PlanConfig simplify = guided;  // one goal per spawn from a prior: no simplify
  simplify.simplify = true;
  EXPECT_THROW(plan_spawns(cfg, starts, nullptr, simplify, {}, &priors), std::invalid_argument);
  EnvConfig continuous = cfg;  // a change is a changed bin
  continuous.action_space = ActionSpace::continuous;
  EXPECT_THROW(plan_spawns(continuous, starts, nullptr, guided, {}, &priors),
               std::invalid_argument);
}

TEST(Plan, PolicySequencesReplayWhatThePolicyPlayedFromEachSpawn) {
  const EnvConfig cfg = striker_task();
  const std::vector<BallStart> starts = sample_spawns(cfg, 3, 11);
  const std::vector<SpawnPlan> raw = plan_spawns(cfg, starts, nullptr, small_plan());
  // the "policy": the plans, played in the batch that draws those spawns
  std::vector<ActionSequence> played;
  for (const SpawnPlan& p : raw) played.push_back(p.best);
  SequencePolicy policy(cfg.action_space, cfg.action_bins);
  policy.set_sequences(&played);
  std::vector<uint8_t> scored;
  const std::vector<ActionSequence> got =
      policy_sequences(cfg, 3, 11, policy, nullptr, 30, 1, &scored);
  ASSERT_EQ(got.size(), 3u);
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_TRUE(scored[i]);
    EXPECT_EQ(got[i].bins, raw[i].best.bins);  // up to the goal, where the episode ended
  }
  // a policy that never scores (the rod held still) is recorded for the whole horizon, and
  // the search, replaying it from the spawn, finds what it found in its own batch
  std::vector<ActionSequence> still(3);
  for (ActionSequence& q : still) q.space = cfg.action_space;
  policy.set_sequences(&still);
  const std::vector<ActionSequence> idle =
      policy_sequences(cfg, 3, 11, policy, nullptr, 30, 1, &scored);
  for (size_t i = 0; i < idle.size(); ++i) {
    EXPECT_FALSE(scored[i]);
    EXPECT_EQ(idle[i].steps(), 30);
  }
  std::vector<ActionSequence> mixed = {got[0], idle[1], got[2]};
  const std::vector<SpawnPlan> p = plan_spawns(cfg, starts, nullptr, small_plan(), {}, &mixed);
  EXPECT_TRUE(p[0].prior_scored);
  EXPECT_FALSE(p[1].prior_scored);
  EXPECT_TRUE(p[2].prior_scored);
  // a policy acting in another action space is refused
  SequencePolicy continuous(ActionSpace::continuous, cfg.action_bins);
  EXPECT_THROW(policy_sequences(cfg, 3, 11, continuous, nullptr, 30, 1), std::invalid_argument);
}

// Closed-loop search (planner.h, prefixes): the prefix is played as given, the search plans
// from the state it reached, simplify leaves it alone, and the demonstrations keep only the
// steps after it, starting from that state.
TEST(Plan, APrefixIsPlayedAsGivenAndTheSearchPlansFromWhereItLeftTheBall) {
  const EnvConfig cfg = striker_task();
  const int centre = (cfg.action_bins - 1) / 2;
  const std::vector<BallStart> starts = sample_spawns(cfg, 3, 11);
  // a drift no plan starts from: three steps of a lateral command (not neutral, so that
  // simplify would hold it still if it could), a fourth with the rod at rest
  ActionSequence drift;
  drift.space = cfg.action_space;
  drift.bins = {centre + 2, centre, centre + 2, centre, centre - 1, centre, centre, centre};
  const int m = drift.steps();
  const std::vector<ActionSequence> prefixes(starts.size(), drift);
  PlanConfig pc = small_plan();
  pc.goals_kept = 3;
  pc.simplify = true;
  const std::vector<SpawnPlan> p = plan_spawns(cfg, starts, nullptr, pc, {}, nullptr, &prefixes);
  ASSERT_EQ(p.size(), starts.size());
  for (size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p[i].prefix_steps, m);
    ASSERT_TRUE(p[i].solved) << "spawn " << i;
    EXPECT_GT(p[i].steps_to_goal, m);
    EXPECT_LE(p[i].steps_to_goal, m + pc.horizon);  // the horizon counts after the prefix
    for (const ActionSequence* q : {&p[i].best, &p[i].goals.front(), &p[i].goals.back()}) {
      ASSERT_GT(q->steps(), m);
      EXPECT_EQ(std::vector<int32_t>(q->bins.begin(), q->bins.begin() + 2 * m), drift.bins);
      const EndedEpisode e = replay(cfg, starts[i], *q);  // from the spawn, prefix first
      EXPECT_TRUE(e.events & kEventGoal);
      EXPECT_EQ(e.steps, q->steps());
    }
  }
  // the demonstrations start where the prefix left the rod and the ball
  const Demonstrations d = record_demonstrations(cfg, p, nullptr, "none");
  ASSERT_FALSE(d.episodes.empty());
  BatchEnv env(cfg, 1, 5, 1);
  env.set_ball_start(starts[0]);
  SequencePolicy me(cfg.action_space, cfg.action_bins);
  const std::vector<ActionSequence> just = {drift};
  me.set_sequences(&just);
  RunnerOptions opt;
  opt.episodes_per_env = 1;
  EpisodeRunner runner(env, {Match(0, 1).set(Role::striker, &me)}, opt);
  runner.reset();
  for (int t = 0; t < m; ++t) runner.play_step();
  std::vector<float> after(size_t(d.obs_dim));
  env.write_observation_row(Role::striker, 0, after.data());
  const DemoEpisode& first = d.episodes.front();
  EXPECT_EQ(first.steps(), p[0].goals.front().steps() - m);
  EXPECT_EQ(std::vector<float>(first.obs.begin(), first.obs.begin() + d.obs_dim), after);
  EXPECT_EQ(first.bins[0], p[0].goals.front().bins[size_t(2 * m)]);
  // the same prefix held still from the spawn is a plan from the spawn: not the same state
  std::vector<float> at_spawn(size_t(d.obs_dim));
  BatchEnv fresh(cfg, 1, 5, 1);
  fresh.set_ball_start(starts[0]);
  fresh.reset(nullptr, nullptr);
  fresh.write_observation_row(Role::striker, 0, at_spawn.data());
  EXPECT_NE(at_spawn, after);
  // refused: priors with prefixes, a list of another size, another action space, bad bins
  EXPECT_THROW(plan_spawns(cfg, starts, nullptr, small_plan(), {}, &prefixes, &prefixes),
               std::invalid_argument);
  const std::vector<ActionSequence> one(1, drift);
  EXPECT_THROW(plan_spawns(cfg, starts, nullptr, pc, {}, nullptr, &one), std::invalid_argument);
  std::vector<ActionSequence> other = prefixes;
  other[2].space = ActionSpace::continuous;
  EXPECT_THROW(plan_spawns(cfg, starts, nullptr, pc, {}, nullptr, &other), std::invalid_argument);
  other = prefixes;
  other[1].bins[3] = cfg.action_bins;
  EXPECT_THROW(plan_spawns(cfg, starts, nullptr, pc, {}, nullptr, &other), std::invalid_argument);
  // continuous: the prefix's commands are played as given
  EnvConfig cont = cfg;
  cont.action_space = ActionSpace::continuous;
  ActionSequence c;
  c.space = ActionSpace::continuous;
  c.values = {0.4f, 0.0f, 0.4f, 0.0f};
  const std::vector<ActionSequence> cp(1, c);
  const std::vector<SpawnPlan> q =
      plan_spawns(cont, {starts[0]}, nullptr, small_plan(), {}, nullptr, &cp);
  ASSERT_TRUE(q[0].solved);
  EXPECT_EQ(std::vector<float>(q[0].best.values.begin(), q[0].best.values.begin() + 4), c.values);
}

TEST(Plan, ABallBehindTheStrikerRodIsNeverSolved) {
  const EnvConfig cfg = striker_task();
  // at rest just behind the striker rod: the episode ends at once (behind the striker)
  BallStart b{{cfg.table.striker.x + 0.06f, cfg.table.ball_radius, 0.0f}, {0, 0, 0}};
  const std::vector<SpawnPlan> plans = plan_spawns(cfg, {b}, nullptr, small_plan());
  ASSERT_EQ(plans.size(), 1u);
  EXPECT_FALSE(plans[0].solved);
  EXPECT_EQ(plans[0].random_goal_fraction, 0.0);
  EXPECT_TRUE(plans[0].best_events & kEventBehindStriker);
}

TEST(Plan, TheSameSeedFindsTheSameSequences) {
  const EnvConfig cfg = striker_task();
  const std::vector<BallStart> starts = sample_spawns(cfg, 2, 5);
  const auto a = plan_spawns(cfg, starts, nullptr, small_plan());
  const auto b = plan_spawns(cfg, starts, nullptr, small_plan());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].best.bins, b[i].best.bins);
}

TEST(Plan, BadConfigsNameTheField) {
  PlanConfig pc = small_plan();
  pc.elite_fraction = 0;
  try {
    plan_spawns(striker_task(), sample_spawns(striker_task(), 1, 1), nullptr, pc);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("elite_fraction"), std::string::npos) << e.what();
  }
  for (const char* field : {"prior_probability", "change_cost"}) {
    PlanConfig q = small_plan();
    if (std::string(field) == "prior_probability")
      q.prior_probability = 1;
    else
      q.change_cost = -1;
    try {
      plan_spawns(striker_task(), sample_spawns(striker_task(), 1, 1), nullptr, q);
      FAIL() << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

// ---- demonstrations -------------------------------------------------------------------

Demonstrations small_demos() {
  const EnvConfig cfg = striker_task();
  PlanConfig pc = small_plan();
  pc.goals_kept = 3;
  const auto plans = plan_spawns(cfg, sample_spawns(cfg, 3, 2), nullptr, pc);
  int lost = -1;
  Demonstrations d = record_demonstrations(cfg, plans, nullptr, "none", &lost);
  EXPECT_EQ(lost, 0);
  return d;
}

TEST(Demonstrations, RecordedStepsAreThePlansAndRoundTrip) {
  const Demonstrations d = small_demos();
  ASSERT_GE(d.episodes.size(), 3u);
  EXPECT_EQ(d.obs_dim, 11);  // own rod 4, player positions 3, ball 4
  for (const DemoEpisode& e : d.episodes) {
    EXPECT_EQ(e.obs.size(), size_t(e.steps()) * size_t(d.obs_dim));
    EXPECT_EQ(e.bins.size(), size_t(e.steps()) * 2);
    EXPECT_TRUE(e.events & kEventGoal);
    EXPECT_GT(e.rewards.back(), 0.5f);  // the goal's +1 (plus shaping)
  }
  const std::vector<uint8_t> bytes = serialize_demonstrations(d);
  const Demonstrations r = parse_demonstrations(bytes.data(), bytes.size(), "x.demos");
  ASSERT_EQ(r.episodes.size(), d.episodes.size());
  EXPECT_EQ(r.channels, d.channels);
  for (size_t i = 0; i < d.episodes.size(); ++i) {
    EXPECT_EQ(r.episodes[i].obs, d.episodes[i].obs);
    EXPECT_EQ(r.episodes[i].bins, d.episodes[i].bins);
    EXPECT_EQ(r.episodes[i].rewards, d.episodes[i].rewards);
  }
}

void expect_error(const std::vector<uint8_t>& bytes, const std::string& want) {
  try {
    parse_demonstrations(bytes.data(), bytes.size(), "bad.demos");
    FAIL() << "accepted, expected: " << want;
  } catch (const FileError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.demos"), std::string::npos) << m;
    EXPECT_NE(m.find(want), std::string::npos) << m;
  }
}

TEST(Demonstrations, TruncatedForeignAndInconsistentFilesFailNamingTheProblem) {
  Demonstrations d = small_demos();
  std::vector<uint8_t> bytes = serialize_demonstrations(d);
  expect_error(std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(bytes.size() / 2)),
               "truncated");
  std::vector<uint8_t> foreign = bytes;
  foreign[4] = 'X';
  expect_error(foreign, "not a foos demonstrations file");
  Demonstrations wrong = d;
  wrong.episodes[0].obs.pop_back();
  expect_error(serialize_demonstrations(wrong), "episode 0 field obs");
  wrong = d;
  wrong.episodes[1].bins[0] = 11;
  expect_error(serialize_demonstrations(wrong), "episode 1 field bins");
  wrong = d;
  wrong.episodes[0].rewards[0] = std::nanf("");
  expect_error(serialize_demonstrations(wrong), "non-finite");
}

// ---- behaviour cloning ----------------------------------------------------------------

TrainConfig tiny_striker() {
  TrainConfig c = train_preset("throughput");
  c.num_envs = 8;
  c.n_steps_per_env = 16;
  c.minibatch_size = 64;
  c.samples = 256;
  c.threads = 1;
  c.opponent = "none";
  return c;
}

TEST(Pretrain, TheCloneLearnsATeacherThatDependsOnTheObservation) {
  // A consistent teacher: the lateral bin follows the ball's z (observation channel 9 of
  // 11: ball x, z, vx, vz come last), the angular bin is fixed.
  Trainer tr(tiny_striker(), std::nullopt);
  Demonstrations d;
  d.channels = tr.agent().spec().channels;
  d.obs_dim = tr.agent().spec().net.obs_dim;
  Rng rng(4);
  for (int k = 0; k < 400; ++k) {
    DemoEpisode e;
    e.obs.resize(size_t(d.obs_dim));
    for (float& x : e.obs) x = float(2 * rng.uniform() - 1);
    const float z = e.obs[8];
    e.bins = {z < -0.33f ? 1 : z < 0.33f ? 5 : 9, 3};
    e.rewards = {1.0f};
    e.events = kEventGoal;
    d.episodes.push_back(e);
  }
  Agent agent = tr.agent();
  check_demonstrations(d, agent, "teacher");
  TrainConfig pc;
  pc.pretrain_epochs = 60;
  pc.pretrain_minibatch_size = 64;
  const PretrainReport r = pretrain_agent(agent, d, pc);
  EXPECT_EQ(r.steps, 400);
  EXPECT_LT(r.final_nll, 0.5 * r.first_nll);
  EXPECT_GT(r.accuracy, 0.9);
  // the agent's own samples are untouched: demonstrations are not learner samples
  EXPECT_EQ(agent.samples, 0);
}

TEST(Pretrain, DemonstrationsOfAnotherObservationSpaceFailNamingTheFile) {
  Trainer tr(tiny_striker(), std::nullopt);
  Demonstrations d = small_demos();
  d.obs_dim = 13;
  try {
    check_demonstrations(d, tr.agent(), "other.demos");
    FAIL();
  } catch (const FileError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("other.demos"), std::string::npos) << m;
    EXPECT_NE(m.find("obs_dim"), std::string::npos) << m;
  }
  d = small_demos();
  d.action_space = ActionSpace::continuous;
  EXPECT_THROW(check_demonstrations(d, tr.agent(), "other.demos"), FileError);
}

// ---- foos plan and foos train --pretrain, end to end ----------------------------------

int run(const std::string& args, std::string* output = nullptr) {
  return test::run_foos(args, output, "foos_plan_cli");
}

TEST(FoosPlan, PlansWritesDemonstrationsAndTrainPretrainsOnThem) {
  const fs::path dir = fs::temp_directory_path() / "foos_plan_e2e";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string demos = (dir / "d.demos").string(), json = (dir / "plan.json").string();
  std::string out;
  ASSERT_EQ(
      run("plan --spawns 4 --population 256 --threads 1 --demos-per-spawn 4 --demos " + demos +
              " --json " + json + " --record " + (dir / "replays").string() + " --record-spawns 1",
          &out),
      0)
      << out;
  EXPECT_NE(out.find("all"), std::string::npos) << out;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(json));
  EXPECT_EQ(j["all"]["spawns"], 4);
  EXPECT_EQ(j["spawns"].size(), 4u);
  EXPECT_GE(j["all"]["solved"].get<int>(), 1);
  EXPECT_TRUE(fs::exists(demos));
  const Demonstrations d = load_demonstrations(demos);
  EXPECT_GE(d.episodes.size(), 1u);

  const std::string run_dir = (dir / "run").string();
  ASSERT_EQ(run("train --role striker --preset throughput --samples 8192 --threads 1 --quiet "
                "--pretrain " +
                    demos + " --out " + run_dir,
                &out),
            0)
      << out;
  EXPECT_NE(out.find("behaviour cloning"), std::string::npos) << out;
  const nlohmann::json p =
      nlohmann::json::parse(std::ifstream(fs::path(run_dir) / "pretrain.json"));
  EXPECT_EQ(p["steps"].get<int64_t>(), d.total_steps());
  const nlohmann::json c = nlohmann::json::parse(std::ifstream(fs::path(run_dir) / "config.json"));
  EXPECT_EQ(c["pretrain"], demos);
  if (fs::exists(fs::path(run_dir) / "report.html")) {  // builds with view/ write the report
    EXPECT_NE(test::read_file_text(fs::path(run_dir) / "report.html").find("Imitation warm start"),
              std::string::npos);
  }

  // a random goalkeeper is refused (its sequences would not replay), a bad file is named
  EXPECT_EQ(run("plan --spawns 1 --opponent random", &out), 2) << out;
  EXPECT_NE(out.find("random"), std::string::npos) << out;
  std::ofstream(dir / "junk.demos") << "not flatbuffers at all";
  EXPECT_NE(run("train --role striker --samples 8192 --pretrain " + (dir / "junk.demos").string() +
                    " --out " + (dir / "run2").string(),
                &out),
            0);
  EXPECT_NE(out.find("junk.demos"), std::string::npos) << out;
  fs::remove_all(dir);
}

TEST(FoosPlan, APriorAgentIsSearchedFromAndTrainInitFineTunesIt) {
  const fs::path dir = fs::temp_directory_path() / "foos_plan_prior_e2e";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string out;
  const std::string agent_dir = (dir / "agent").string();
  ASSERT_EQ(run("train --role striker --preset throughput --samples 8192 --threads 1 --quiet "
                "--out " +
                    agent_dir,
                &out),
            0)
      << out;
  const std::string agent = agent_dir + "/agent.ckpt", demos = (dir / "c.demos").string();
  ASSERT_EQ(
      run("plan --spawns 4 --population 256 --threads 1 --prior " + agent + " --demos " + demos,
          &out),
      0)
      << out;
  // what the agent scores by itself, and what the search changed
  EXPECT_NE(out.find("prior: " + agent + " scores by itself from"), std::string::npos) << out;
  EXPECT_NE(out.find("its play kept in"), std::string::npos) << out;
  EXPECT_EQ(out.find("did not replay"), std::string::npos) << out;  // idle keeper: replays
  const Demonstrations d = load_demonstrations(demos);
  EXPECT_GE(d.episodes.size(), 1u);

  // a fine-tune of the agent on them: cloned, then PPO from its networks
  const std::string tuned = (dir / "tuned").string();
  ASSERT_EQ(run("train --role striker --preset throughput --samples 8192 --threads 1 --quiet "
                "--init " +
                    agent + " --pretrain " + demos + " --out " + tuned,
                &out),
            0)
      << out;
  EXPECT_NE(out.find("starting from the networks of " + agent), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(fs::path(tuned) / "pretrain.json"));
  const nlohmann::json init = nlohmann::json::parse(std::ifstream(fs::path(tuned) / "init.json"));
  EXPECT_EQ(init["file"], agent);

  // a goalkeeper is no striker's start, --init does not change on resume, --prior needs spawns
  const std::string keeper_dir = (dir / "keeper").string();
  ASSERT_EQ(run("train --role goalkeeper --preset throughput --samples 8192 --threads 1 --quiet "
                "--out " +
                    keeper_dir,
                &out),
            0)
      << out;
  EXPECT_NE(run("train --role striker --preset throughput --samples 8192 --threads 1 --init " +
                    keeper_dir + "/agent.ckpt --out " + (dir / "bad").string(),
                &out),
            0);
  EXPECT_NE(out.find("--init " + keeper_dir + "/agent.ckpt"), std::string::npos) << out;
  EXPECT_NE(run("train --resume " + tuned + " --init " + agent, &out), 0);
  EXPECT_NE(out.find("--init cannot change on resume"), std::string::npos) << out;
  EXPECT_NE(run("plan --ball 0.3395,0.0175,0.05,0,0,0 --prior " + agent, &out), 0);
  EXPECT_NE(out.find("--prior"), std::string::npos) << out;
  EXPECT_NE(run("plan --spawns 2 --change-cost 0.1", &out), 0);  // nothing to change
  EXPECT_NE(out.find("need --prior"), std::string::npos) << out;
  EXPECT_NE(run("plan --spawns 2 --simplify --prior " + agent, &out), 0);
  EXPECT_NE(out.find("--simplify"), std::string::npos) << out;
  EXPECT_NE(run("plan --spawns 2 --prior-probability 1 --prior " + agent, &out), 0);
  EXPECT_NE(out.find("(0, 1)"), std::string::npos) << out;
  EXPECT_NE(run("plan --spawns 2 --prior-probability abc --prior " + agent, &out), 0);
  EXPECT_NE(out.find("'abc' is not a number"), std::string::npos) << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace foos
