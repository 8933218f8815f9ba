// The episode's last reward and the rules that end it, on episodes built by hand: the
// terminal shaping (paper eq. 5 against policy-invariant shaping), the possession rule and
// the goalkeeper's spawn line.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "engine/env.h"
#include "engine/rewards.h"
#include "tests/engine/physics_util.h"

namespace foos::test {
namespace {

// One episode of one environment from a placed ball with fixed commands (0: hold still).
struct Episode {
  std::vector<float> rewards;  // the striker's, one per step
  uint8_t events = 0;          // of the last step
  float psi_first = 0;         // psi(s_0)
  float psi_before_last = 0;   // psi(s_{T-1})
  float psi_last = 0;          // psi(s_T), the final state
  int steps() const { return int(rewards.size()); }
  // sum_t gamma^t r_{t+1}
  double discounted(double gamma) const {
    double g = 0, d = 1;
    for (float r : rewards) g += d * r, d *= gamma;
    return g;
  }
};

Episode play(const EnvConfig& cfg, const Ball& ball) {
  BatchEnv env(cfg, 1, 5);
  place_ball(env, 0, ball);
  auto psi = [&](const float* pos) {
    return striker_potential(cfg.table, cfg.reward, cfg.task, pos[0], pos[2]);
  };
  Episode ep;
  env.mutable_state().potential[0] = ep.psi_first =
      striker_potential(cfg.table, cfg.reward, cfg.task, ball.x, ball.z);
  float rew[2][1];
  uint8_t ev[1], term[1], trunc[1];
  EnvSnapshot final_state;
  StepOutputs o;
  o.reward[0] = rew[0], o.reward[1] = rew[1];
  o.events = ev, o.terminated = term, o.truncated = trunc;
  o.final_snapshots = &final_state;
  for (int k = 0; k < 10000; ++k) {
    const EnvSnapshot before = env.snapshot(0);
    env.step(o);
    ep.rewards.push_back(rew[int(Role::striker)][0]);
    EXPECT_EQ(rew[int(Role::goalkeeper)][0], -rew[int(Role::striker)][0]);
    if (term[0] || trunc[0]) {
      ep.events = ev[0];
      ep.psi_before_last = psi(before.ball_pos);
      ep.psi_last = psi(final_state.ball_pos);
      return ep;
    }
  }
  ADD_FAILURE() << "the episode did not end";
  return ep;
}

// The five ways an episode ends, each from a ball placed by hand on the game's table
// (both rods centred and still).
struct Ending {
  std::string name;
  uint8_t event;
  Ball ball;
  float event_reward;  // the striker's
};

EnvConfig ending_config(TerminalShaping shaping) {
  EnvConfig cfg;
  cfg.task = Task::game;
  cfg.table.time_limit = 1.0f;
  cfg.table.possession_limit = 0.5f;
  cfg.reward.terminal_shaping = shaping;
  return cfg;
}

std::vector<Ending> endings(const TableDesc& t) {
  const float r = t.ball_radius;
  return {
      // past the keeper's foot on the side it does not cover, into the goal
      {"goal", kEventGoal, {0.25f, r, 0.06f, -2.0f, 0, 0}, 1.0f},
      // between the striker's figures (z = 0 and 0.183), out behind the rod
      {"behind striker", kEventBehindStriker, {0.30f, r, 0.09f, 2.0f, 0, 0}, -0.1f},
      // at rest half way between the rods, out of both reaches
      {"stop", kEventStopped, {0.235f, r, 0.0f}, 0.0f},
      // at rest in front of the striker's middle figure, which holds still
      {"striker's foul", kEventStrikerFoul, {t.striker.x - 0.045f, r, 0.0f}, -0.1f},
      // at rest in front of the keeper
      {"goalkeeper's foul", kEventGoalkeeperFoul, {t.goalkeeper.x + 0.05f, r, 0.0f}, 0.1f},
  };
}

// Under policy-invariant shaping the potential of a terminal state is 0, so the shaping
// terms telescope: sum_{t<T} gamma^t F_t = gamma^T psi(s_T) - psi(s_0) with psi(s_T) = 0,
// and the discounted return is gamma^{T-1} r_event - psi(s_0). A truncation keeps psi(s_T)
// (its bootstrap continues the episode): gamma^T psi(s_T) - psi(s_0).
TEST(TerminalShaping, InvariantReturnIsTheEventsLessTheFirstPotential) {
  const EnvConfig cfg = ending_config(TerminalShaping::invariant);
  const double g = cfg.reward.shaping_gamma;
  for (const Ending& e : endings(cfg.table)) {
    const Episode ep = play(cfg, e.ball);
    ASSERT_EQ(ep.events & kEndEvents, e.event) << e.name;
    const double expected = std::pow(g, ep.steps() - 1) * e.event_reward - ep.psi_first;
    EXPECT_NEAR(ep.discounted(g), expected, 2e-5) << e.name << ", " << ep.steps() << " steps";
  }
  EnvConfig slow = cfg;
  slow.table.possession_limit = 0;  // the ball in front of the striker until the time limit
  const Episode ep = play(slow, endings(cfg.table)[3].ball);
  ASSERT_EQ(ep.events & kEndEvents, kEventTimeout);
  EXPECT_EQ(ep.steps(), slow.table.max_episode_steps());
  EXPECT_NEAR(ep.discounted(g), std::pow(g, ep.steps()) * ep.psi_last - ep.psi_first, 2e-5);
}

// Eq. 5 as the paper writes it pays the event in place of the last F instead of
// event - psi(s_{T-1}): gamma^{T-1} psi(s_{T-1}) more for a goal, a ball behind the striker
// and a foul. A stop keeps its F = gamma psi(s_T) - psi(s_{T-1}) instead of -psi(s_{T-1}):
// gamma^T psi(s_T) more. A truncation is the same under both.
TEST(TerminalShaping, PaperDiffersByTheLastPotential) {
  const EnvConfig paper = ending_config(TerminalShaping::paper);
  const EnvConfig invariant = ending_config(TerminalShaping::invariant);
  const double g = paper.reward.shaping_gamma;
  int checked = 0;
  for (const Ending& e : endings(paper.table)) {
    const Episode p = play(paper, e.ball), i = play(invariant, e.ball);
    ASSERT_EQ(p.steps(), i.steps()) << e.name << ": the reward must not change the physics";
    ASSERT_EQ(p.events, i.events) << e.name;
    const double extra = e.event == kEventStopped ? std::pow(g, p.steps()) * p.psi_last
                                                  : std::pow(g, p.steps() - 1) * p.psi_before_last;
    EXPECT_NEAR(p.discounted(g) - i.discounted(g), extra, 2e-5) << e.name;
    if (e.event == kEventStopped)
      EXPECT_NEAR(p.rewards.back(), float(g) * p.psi_last - p.psi_before_last, 1e-6f);
    else
      EXPECT_EQ(p.rewards.back(), e.event_reward) << e.name;
    ++checked;
  }
  EXPECT_EQ(checked, 5);
}

// The time the ball has been held, summed as the step sums it (float steps of dt).
int steps_to_hold(const TableDesc& t, float limit) {
  float held = 0;
  int k = 0;
  while (held < limit) held += t.dt(), ++k;
  return k;
}

TEST(Possession, ARodThatHoldsTheBallFoulsAtTheLimit) {
  for (float limit : {0.5f, 2.0f}) {
    EnvConfig cfg = ending_config(TerminalShaping::paper);
    cfg.table.time_limit = 10.0f;
    cfg.table.possession_limit = limit;
    const std::vector<Ending> e = endings(cfg.table);
    for (const Ending* held : {&e[3], &e[4]}) {
      const Episode ep = play(cfg, held->ball);
      EXPECT_EQ(ep.events & kEndEvents, held->event) << held->name << ", limit " << limit;
      EXPECT_EQ(ep.steps(), steps_to_hold(cfg.table, limit)) << held->name;
      EXPECT_EQ(ep.rewards.back(), held->event_reward) << held->name;
    }
  }
}

TEST(Possession, NoRuleNoFoulAndABallThatLeavesTheReachRestartsTheClock) {
  EnvConfig cfg = ending_config(TerminalShaping::paper);
  cfg.table.possession_limit = 0;
  const std::vector<Ending> e = endings(cfg.table);
  EXPECT_EQ(play(cfg, e[4].ball).events & kEndEvents, kEventTimeout);
  // a ball rolling slowly across the keeper's reach along x and out of it: never a foul,
  // whatever the limit below the time it spends there
  cfg.table.possession_limit = 0.5f;
  const TableDesc& t = cfg.table;
  BatchEnv env(cfg, 1, 5);
  place_ball(env, 0, {t.goalkeeper.x + 0.06f, t.ball_radius, 0.12f, 0.3f, 0, 0});
  uint8_t ev[1];
  StepOutputs o;
  o.events = ev;
  float most = 0;
  for (int k = 0; k < 40; ++k) {
    env.step(o);
    ASSERT_FALSE(ev[0] & (kEventGoalkeeperFoul | kEventStrikerFoul)) << "step " << k;
    most = std::max(most, env.state().rod[int(Role::goalkeeper)].possession[0]);
  }
  EXPECT_GT(most, 0.0f) << "the ball started within the keeper's reach";
  EXPECT_LT(most, 0.5f);
  EXPECT_EQ(env.state().rod[int(Role::goalkeeper)].possession[0], 0.0f) << "it left the reach";
}

// With both rods idle, count the first keeper-side episodes (episode 1 of the game) that end
// with the ball at rest out of every rod's reach.
struct SpawnCount {
  int keeper_side = 0, stopped = 0;
  float widest = 0;  // |z| of the widest keeper-side spawn
};
SpawnCount idle_keeper_spawns(const EnvConfig& cfg) {
  const int E = 512;
  BatchEnv env(cfg, E, 11);
  std::vector<uint8_t> ev(E);
  std::vector<uint32_t> episode(E, 0);
  StepOutputs o;
  o.events = ev.data();
  SpawnCount c;
  env.reset(nullptr, nullptr);
  for (int k = 0; k < 3 * cfg.table.max_episode_steps(); ++k) {
    env.step(o);
    for (int i = 0; i < E; ++i) {
      if (!(ev[i] & kEndEvents)) continue;
      // episode 1 only: the environments whose ball lay dead would play more of them
      if (episode[i] == 1) c.keeper_side += 1, c.stopped += (ev[i] & kEventStopped) != 0;
      episode[i] = env.state().episode[i];
      if (episode[i] % 2 == 1) c.widest = std::max(c.widest, std::fabs(env.state().pz[i]));
    }
  }
  return c;
}

TEST(Spawns, EveryBallOnTheKeepersLineIsOneItCanPlay) {
  EnvConfig cfg;
  cfg.task = Task::game;
  cfg.table.time_limit = 1.0f;
  const TableDesc& t = cfg.table;
  ASSERT_TRUE(t.goalkeeper_spawn_reach);
  EXPECT_FLOAT_EQ(t.goalkeeper_spawn_line(), t.goalkeeper.travel);  // one figure at z = 0
  const SpawnCount reach = idle_keeper_spawns(cfg);
  ASSERT_EQ(reach.keeper_side, 512);
  EXPECT_EQ(reach.stopped, 0);
  EXPECT_LE(reach.widest, t.goalkeeper.travel);
  EXPECT_GT(reach.widest, 0.9f * t.goalkeeper.travel);
  // the paper's line as read before: a ball past the keeper's reach lies dead
  cfg.table.goalkeeper_spawn_reach = false;
  const SpawnCount wide = idle_keeper_spawns(cfg);
  const float dead =
      (t.goalkeeper_spawn_half_width - (t.goalkeeper.travel + t.figure_radius + t.ball_radius)) /
      t.goalkeeper_spawn_half_width;
  ASSERT_EQ(wide.keeper_side, 512);
  EXPECT_NEAR(double(wide.stopped) / wide.keeper_side, dead, 0.07);  // 3.3 sigma of 512 draws
  EXPECT_GT(wide.widest, 0.9f * t.goalkeeper_spawn_half_width);
}

TEST(Spawns, AGameCanStartEveryEpisodeOnOneSide) {
  for (GameSpawns side : {GameSpawns::striker, GameSpawns::goalkeeper, GameSpawns::alternate}) {
    EnvConfig cfg;
    cfg.task = Task::game;
    cfg.table.time_limit = 0.1f;  // 6 steps an episode
    cfg.table.game_spawns = side;
    const TableDesc& t = cfg.table;
    const float striker_x = t.striker.x - t.striker_spawn_distance;
    const float keeper_x = t.goalkeeper.x + t.goalkeeper_spawn_distance;
    BatchEnv env(cfg, 16, 4);
    env.reset(nullptr, nullptr);
    StepOutputs o;
    int sides[2] = {0, 0};  // episodes started in front of the striker, the goalkeeper
    for (int k = 0; k < 60; ++k) {
      env.step(o);
      for (int i = 0; i < 16; ++i)
        if (env.state().episode_step[i] == 0) {
          const float x = env.state().px[i];
          ASSERT_TRUE(x == striker_x || x == keeper_x) << x;
          sides[x == keeper_x] += 1;
        }
    }
    EXPECT_EQ(sides[0] + sides[1], 16 * 10);
    EXPECT_EQ(sides[1], side == GameSpawns::striker      ? 0
                        : side == GameSpawns::goalkeeper ? 160
                                                         : 80);
  }
}

// set_game_spawns: one block of the batch in front of the striker, the rest alternating as
// the table says, each lane's spawns those of the same lane in a batch of its own rule
// (the league's strikers and keepers train in one batch).
TEST(Spawns, ABlockOfTheBatchKeepsItsOwnRule) {
  EnvConfig cfg;
  cfg.task = Task::game;
  cfg.table.time_limit = 0.1f;  // 6 steps an episode
  const TableDesc& t = cfg.table;
  const float keeper_x = t.goalkeeper.x + t.goalkeeper_spawn_distance;
  BatchEnv mixed(cfg, 16, 4);
  mixed.set_game_spawns(4, 8, GameSpawns::striker);
  mixed.reset(nullptr, nullptr);
  EnvConfig striker_cfg = cfg;
  striker_cfg.table.game_spawns = GameSpawns::striker;
  BatchEnv alternate(cfg, 16, 4), striker(striker_cfg, 16, 4);
  alternate.reset(nullptr, nullptr);
  striker.reset(nullptr, nullptr);
  StepOutputs o;
  int keeper_side[16] = {};
  for (int k = 0; k < 60; ++k) {
    for (BatchEnv* e : {&mixed, &alternate, &striker}) e->step(o);
    for (int i = 0; i < 16; ++i) {
      const BatchEnv& same = i >= 4 && i < 12 ? striker : alternate;
      ASSERT_EQ(mixed.state().px[i], same.state().px[i]) << "lane " << i << " step " << k;
      ASSERT_EQ(mixed.state().pz[i], same.state().pz[i]) << "lane " << i << " step " << k;
      if (mixed.state().episode_step[i] == 0) keeper_side[i] += mixed.state().px[i] == keeper_x;
    }
  }
  for (int i = 0; i < 16; ++i) EXPECT_EQ(keeper_side[i], i >= 4 && i < 12 ? 0 : 5) << i;
  EXPECT_THROW(mixed.set_game_spawns(12, 5, GameSpawns::striker), std::invalid_argument);
}

// A batch state exported before the possession rule existed has no possession arrays; it
// imports with no ball held.
TEST(Possession, AnExportFromBeforeTheRuleImports) {
  EnvConfig cfg;
  cfg.task = Task::game;
  cfg.table.possession_limit = 1.0f;
  BatchEnv a(cfg, 8, 3), b(cfg, 8, 3);
  a.reset(nullptr, nullptr);
  b.reset(nullptr, nullptr);
  StepOutputs o;
  for (int k = 0; k < 20; ++k) a.step(o);
  std::vector<StateField> old;
  for (StateField& f : a.export_state())
    if (f.name.find("possession") == std::string::npos) old.push_back(std::move(f));
  ASSERT_EQ(old.size(), a.export_state().size() - 2);
  b.import_state(old, "old.ckpt");
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(b.state().px[i], a.state().px[i]);
    EXPECT_EQ(b.state().rod[int(Role::striker)].possession[i], 0.0f);
  }
}

}  // namespace
}  // namespace foos::test
