// The agents' play counted per spawn class (rl/agents/play_style.h), against what geometry
// and the tallies say it must be.
#include "rl/agents/play_style.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "rl/agents/policy_spec.h"
#include "rl/league/tournament.h"

namespace foos {
namespace {

EnvConfig game(GameSpawns spawns) {
  EnvConfig cfg;
  cfg.task = Task::game;
  cfg.goalkeeper_present = true;
  cfg.table.game_spawns = spawns;
  cfg.table.time_limit = 1.0f;  // s: idle rods leave the ball where it spawned until then
  return cfg;
}

struct Played {
  std::vector<PlayStyleByClass> styles;
  EpisodeTally tally;
  int64_t middle_spawns = 0;  // episodes spawned in front of the middle striker figure
};

// Two episodes in each of `envs` environments, like a tournament pair.
Played play(const EnvConfig& cfg, ScriptedKind striker, ScriptedKind keeper, int envs) {
  auto s = make_policy(scripted_policy_spec(striker), Role::striker, cfg, 3);
  auto g = make_policy(scripted_policy_spec(keeper), Role::goalkeeper, cfg, 3);
  BatchEnv env(cfg, envs, 17, 1);
  RunnerOptions ro;
  ro.episodes_per_env = 2;
  EpisodeRunner runner(
      env, {Match(0, envs).set(Role::striker, s.get()).set(Role::goalkeeper, g.get())}, ro);
  runner.reset();
  PlayStyleCounter counter(runner, ro.episodes_per_env);
  counter.start(runner);
  Played out;
  std::vector<int> counted(size_t(envs), 0);
  auto note_spawns = [&](const std::vector<int>& lanes) {
    for (int e : lanes)
      if (counted[size_t(e)] < 2 && env.state().px[e] > 0.2f && std::abs(env.state().pz[e]) < 0.1f)
        ++out.middle_spawns;
  };
  std::vector<int> all(static_cast<size_t>(envs));
  for (int e = 0; e < envs; ++e) all[size_t(e)] = e;
  note_spawns(all);
  while (!runner.quota_met()) {
    runner.play_step();
    counter.after_step(runner);
    std::vector<int> fresh;
    for (const EndedEpisode& ep : runner.ended()) {
      ++counted[size_t(ep.env)];
      fresh.push_back(ep.env);
    }
    note_spawns(fresh);
  }
  out.styles = counter.per_match();
  out.tally = runner.tally(0);
  return out;
}

TEST(PlayStyle, IdleRodsNeverShootAndTheIdleKeeperCoversOnlyTheMiddleFiguresLine) {
  // The idle keeper stands centred; a ball at rest at (x, z) on the striker's line is seen
  // on the line to the goal's centre at the keeper rod at z x_keeper / x. In front of the
  // outer figures (|z| >= 0.183 - 0.03) that is 0.0865 / 0.3395 x 0.153 = 0.039 m from the
  // keeper's figure, more than figure_radius + ball_radius = 0.0285 m: never covered. In
  // front of the middle figure (|z| <= 0.03) at most 0.0076 m: always covered. So the share
  // of on-the-line steps is the share of the steps of episodes spawned at the middle figure,
  // and with every episode running to the 1 s limit (60 steps, the last of which the
  // counter sees as the next spawn), the share of those episodes.
  const Played p = play(game(GameSpawns::striker), ScriptedKind::idle, ScriptedKind::idle, 96);
  const PlayStyle& s = p.styles[0].spawn[0];
  EXPECT_EQ(s.episodes, 192);
  EXPECT_EQ(p.styles[0].spawn[1].episodes, 0);
  EXPECT_EQ(s.episodes, p.tally.episodes);
  EXPECT_EQ(p.tally.timeouts, 192);  // nothing moves the ball
  EXPECT_EQ(s.steps, p.tally.steps_sum);
  EXPECT_EQ(s.striker_shots, 0);
  EXPECT_EQ(s.keeper_shots, 0);
  EXPECT_EQ(s.episodes_with_shot, 0);
  // every step but an episode's last, whose state is already the next episode's spawn
  EXPECT_EQ(s.keeper_front_steps, s.steps - s.episodes);
  ASSERT_GT(p.middle_spawns, 0);
  ASSERT_LT(p.middle_spawns, 192);
  EXPECT_EQ(s.keeper_on_line_steps, p.middle_spawns * 59);  // 60 steps per 1 s episode
  const nlohmann::json j = s.to_json(60.0);
  EXPECT_TRUE(j["first_shot_s"].is_null());
  EXPECT_TRUE(j["striker_shots_blocked"].is_null());
  EXPECT_DOUBLE_EQ(j["keeper_on_line"].get<double>(), double(p.middle_spawns) / 192.0);
  EXPECT_EQ(s.steps, 192 * 60);
  // per striker figure (z -0.183, 0, +0.183): the middle figure's episodes are the middle
  // spawns, and all of the covered steps are theirs; no goal anywhere
  const PlayStyleByClass& c = p.styles[0];
  ASSERT_EQ(c.striker_figure.size(), 3u);
  EXPECT_EQ(c.striker_figure[1].episodes, p.middle_spawns);
  EXPECT_EQ(
      c.striker_figure[0].episodes + c.striker_figure[1].episodes + c.striker_figure[2].episodes,
      192);
  EXPECT_GT(c.striker_figure[0].episodes, 0);
  EXPECT_GT(c.striker_figure[2].episodes, 0);
  EXPECT_EQ(c.striker_figure[1].keeper_on_line_steps, s.keeper_on_line_steps);
  EXPECT_EQ(c.striker_figure[0].keeper_on_line_steps + c.striker_figure[2].keeper_on_line_steps, 0);
  for (const PlayStyle& f : c.striker_figure) EXPECT_EQ(f.goals, 0);
  const nlohmann::json by = c.to_json(60.0)["striker_spawns_by_figure"];
  ASSERT_EQ(by.size(), 3u);
  EXPECT_FLOAT_EQ(by[0]["figure_z"].get<float>(), -0.183f);
  EXPECT_DOUBLE_EQ(by[1]["goal_rate"].get<double>(), 0.0);
}

TEST(PlayStyle, AlternateSpawnsSplitTheEpisodesAndTheCountsAgreeWithTheTally) {
  EnvConfig cfg = game(GameSpawns::alternate);
  cfg.table.time_limit = 10.0f;
  const Played p = play(cfg, ScriptedKind::tracker, ScriptedKind::tracker, 200);
  const PlayStyle& st = p.styles[0].spawn[0];
  const PlayStyle& gk = p.styles[0].spawn[1];
  // episode 0 of every environment in front of the striker, episode 1 of the keeper
  EXPECT_EQ(st.episodes, 200);
  EXPECT_EQ(gk.episodes, 200);
  EXPECT_EQ(st.steps + gk.steps, p.tally.steps_sum);
  for (const PlayStyle* s : {&st, &gk}) {
    EXPECT_LE(s->shots_blocked + s->shots_scored, s->striker_shots);
    EXPECT_LE(s->keeper_shots_past_striker, s->keeper_shots);
    EXPECT_LE(s->episodes_with_shot, s->episodes);
    EXPECT_LE(s->first_shot_steps, s->steps);
    EXPECT_LE(s->keeper_on_line_steps, s->keeper_front_steps);
  }
  // a scored shot is a goal, a keeper shot past the striker a ball behind it
  EXPECT_LE(st.shots_scored + gk.shots_scored, p.tally.goals);
  EXPECT_LE(st.keeper_shots_past_striker + gk.keeper_shots_past_striker, p.tally.behind_striker);
  // the tracker striker kicks a ball that lies at its feet: it shoots in every episode of
  // its own spawns, and the tracker keeper, which follows the ball, blocks some of it
  EXPECT_EQ(st.episodes_with_shot, st.episodes);
  EXPECT_GT(st.shots_blocked, 0);
  // the keeper's own spawns: it clears the ball towards the striker
  EXPECT_GT(gk.keeper_shots, 0);
  // every goal is counted in its class, and each striker spawn in front of one figure
  EXPECT_EQ(st.goals + gk.goals, p.tally.goals);
  EXPECT_GT(st.goals, 0);
  int64_t episodes = 0, goals = 0;
  for (const PlayStyle& f : p.styles[0].striker_figure) episodes += f.episodes, goals += f.goals;
  EXPECT_EQ(episodes, st.episodes);
  EXPECT_EQ(goals, st.goals);
}

TEST(PlayStyle, TournamentGivesEveryPairItsStyleAndTheSameTallies) {
  const EnvConfig cfg = game(GameSpawns::alternate);
  auto s0 = make_policy(scripted_policy_spec(ScriptedKind::tracker), Role::striker, cfg, 1);
  auto s1 = make_policy(scripted_policy_spec(ScriptedKind::idle), Role::striker, cfg, 1);
  auto g0 = make_policy(scripted_policy_spec(ScriptedKind::tracker), Role::goalkeeper, cfg, 1);
  TournamentOptions opt;
  opt.episodes_per_pair = 20;
  opt.threads = 1;
  const TournamentResult plain = run_tournament(cfg, {s0.get(), s1.get()}, {g0.get()}, opt);
  opt.play_style = true;
  const TournamentResult styled = run_tournament(cfg, {s0.get(), s1.get()}, {g0.get()}, opt);
  ASSERT_EQ(styled.styles.size(), 2u);
  EXPECT_TRUE(plain.styles.empty());
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(styled.at(i, 0).goals, plain.at(i, 0).goals);
    EXPECT_EQ(styled.at(i, 0).steps_sum, plain.at(i, 0).steps_sum);
    const PlayStyleByClass& c = styled.styles[size_t(i)];
    EXPECT_EQ(c.spawn[0].episodes + c.spawn[1].episodes, 20);
  }
  EXPECT_EQ(styled.styles[1].spawn[0].striker_shots, 0);  // the idle striker
  EXPECT_GT(styled.styles[0].spawn[0].striker_shots, 0);
}

}  // namespace
}  // namespace foos
