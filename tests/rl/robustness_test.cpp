// foos robustness: the axes it sweeps, the settings it plays, and the command end to end.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "engine/randomize.h"
#include "rl/agents/agent_checkpoint.h"
#include "rl/files/checkpoint_io.h"
#include "rl/sim2real/robustness.h"
#include "tests/file_text.h"
#include "tests/rl/foos_cli.h"
#include "tests/rl/small_agents.h"

namespace foos::test {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const RobustnessAxis& axis(const std::vector<RobustnessAxis>& axes, const std::string& name) {
  for (const auto& a : axes)
    if (a.name == name) return a;
  throw std::runtime_error("no axis " + name);
}

TEST(Robustness, AxesSpanTheRangesAndBeyond) {
  EnvConfig cfg = game();
  cfg.randomize.on[int(RandomParam::wall_friction)] = true;
  cfg.randomize.range[int(RandomParam::wall_friction)] = {0.1f, 0.3f};
  const std::vector<RobustnessAxis> axes = robustness_axes(cfg, {});
  EXPECT_EQ(axes.size(), size_t(kNumRandomParams) + 4);  // and 4 sensors
  const RobustnessAxis& w = axis(axes, "wall_friction");
  EXPECT_TRUE(w.randomized);
  const std::vector<double> v = w.values(9);
  ASSERT_EQ(v.size(), 9u);
  // half the span beyond each end, through both ends
  EXPECT_NEAR(v.front(), 0.0, 1e-6);
  EXPECT_NEAR(v.back(), 0.4, 1e-6);
  EXPECT_NEAR(v[2], 0.1, 1e-6);
  EXPECT_NEAR(v[6], 0.3, 1e-6);
  EXPECT_TRUE(w.inside(v[4]) && !w.inside(v[1]) && !w.inside(v[7]));
  // a parameter the config does not randomise: its default range, clipped to its key
  const RobustnessAxis& e = axis(axes, "wall_restitution");
  EXPECT_FALSE(e.randomized);
  EXPECT_EQ(e.range, RandomizeDesc::real_table().range[int(RandomParam::wall_restitution)]);
  for (double x : e.values(9)) EXPECT_TRUE(x >= 0 && x <= 1) << x;
  // a latency: whole steps, each once, from 0
  const std::vector<double> l = axis(axes, "observation_latency").values(9);
  EXPECT_EQ(l, (std::vector<double>{0, 1, 2, 3}));
  EXPECT_THROW(robustness_axes(cfg, {"ball_mass"}), std::invalid_argument);
}

TEST(Robustness, ASettingFixesItsParameterInEveryEpisode) {
  EnvConfig cfg = game();
  const std::vector<RobustnessAxis> axes = robustness_axes(cfg, {"figure_friction", "frame_drop"});
  set_axis(cfg, axes[0], 0.35);
  set_axis(cfg, axes[1], 0.07);
  for (uint32_t ep = 0; ep < 5; ++ep) {
    const PhysicsValues v = draw_physics(cfg, 3, 1, ep);
    EXPECT_FLOAT_EQ(v[int(RandomParam::figure_friction)], 0.35f);
    EXPECT_FLOAT_EQ(v[int(RandomParam::wall_friction)], cfg.table.wall_friction);
  }
  EXPECT_EQ(cfg.sensors.frame_drop, (DrawRange{0.07f, 0.07f}));
}

TEST(Robustness, CommandWritesTheMapAndTheReport) {
  const fs::path dir = fs::temp_directory_path() / "foos_robustness_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string agent = (dir / "striker.ckpt").string();
  save_agent_checkpoint(to_checkpoint(small_agent(Role::striker, 4), "", config_to_json(game())),
                        agent);
  std::string out;
  ASSERT_EQ(run_foos("robustness " + agent +
                         " --opponent tracker --episodes 40 --points 3 --grid 2 --pairs "
                         "lateral_speed:observation_latency --params "
                         "lateral_speed,observation_latency,wall_restitution --out " +
                         (dir / "map").string(),
                     &out, "foos_robustness"),
            0)
      << out;
  EXPECT_THAT(out, HasSubstr("(striker) against tracker: nominal goal rate"));
  const nlohmann::json m = nlohmann::json::parse(read_file_text(dir / "map" / "robustness.json"));
  EXPECT_EQ(m["role"], "striker");
  EXPECT_EQ(m["singles"].size(), 3u);
  // lateral_speed over [3, 4] and beyond: 3 values, 40 episodes each, rates in [0, 1]
  const nlohmann::json& s = m["singles"][0];
  EXPECT_EQ(s["param"], "lateral_speed");
  ASSERT_EQ(s["points"].size(), 3u);
  for (const auto& p : s["points"]) {
    EXPECT_EQ(p["episodes"], 40);
    EXPECT_GE(p["rate"].get<double>(), 0.0);
    EXPECT_LE(p["ci95"][1].get<double>(), 1.0);
  }
  ASSERT_EQ(m["pairs"].size(), 1u);
  EXPECT_EQ(m["pairs"][0]["rate"].size(), 2u);  // observation_latency rows
  EXPECT_EQ(m["settings"].get<long>(), 1 + 3 + 3 + 3 + 4);
  const std::string html = read_file_text(dir / "map" / "report.html");
  EXPECT_THAT(html, HasSubstr("<svg"));
  EXPECT_THAT(html, HasSubstr("lateral_speed by observation_latency"));
  // the same seed gives the same map
  ASSERT_EQ(run_foos("robustness " + agent +
                         " --opponent tracker --episodes 40 --points 3 --pairs none --params "
                         "lateral_speed --json --quiet --out " +
                         (dir / "again").string(),
                     &out, "foos_robustness"),
            0);
  const nlohmann::json again = nlohmann::json::parse(out);
  EXPECT_EQ(again["singles"][0]["points"], s["points"]);
  // bad input names the option and the fix
  EXPECT_EQ(run_foos("robustness " + agent + " --params ball_mass --out " + (dir / "x").string(),
                     &out, "foos_robustness"),
            2);
  EXPECT_THAT(out, HasSubstr("--params: unknown parameter 'ball_mass'"));
  EXPECT_EQ(run_foos("robustness " + (dir / "missing.ckpt").string(), &out, "foos_robustness"), 2);
  EXPECT_THAT(out, HasSubstr("missing.ckpt"));
  EXPECT_EQ(run_foos("robustness " + agent + " --role goalkeeper --out " + (dir / "x").string(),
                     &out, "foos_robustness"),
            2);
  EXPECT_THAT(out, HasSubstr("is a striker; a checkpoint plays its own rod, drop --role"));
  fs::remove_all(dir);
}

// A scripted agent's map, the reference of what the physics alone does: the tracker keeper
// against the tracker striker, its conceded rate per setting; a scripted AGENT needs --role.
TEST(Robustness, AScriptedPlayerIsMappedForItsRod) {
  const fs::path dir = fs::temp_directory_path() / "foos_robustness_scripted";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string out;
  const std::string args =
      "robustness tracker --role goalkeeper --opponent tracker --episodes 200 --points 3 "
      "--pairs none --params angular_accel,lateral_speed --quiet --json --out ";
  ASSERT_EQ(run_foos(args + (dir / "map").string(), &out, "foos_robustness"), 0) << out;
  const nlohmann::json m = nlohmann::json::parse(out);
  EXPECT_EQ(m["role"], "goalkeeper");
  EXPECT_EQ(m["metric"], "conceded_rate");
  EXPECT_EQ(m["task"], "game");
  ASSERT_EQ(m["singles"].size(), 2u);
  long goals = 0;
  for (const auto& s : m["singles"])
    for (const auto& p : s["points"]) {
      EXPECT_EQ(p["episodes"], 200);
      goals += p["goals"].get<long>();
    }
  EXPECT_GT(goals, 0) << "the tracker striker scores against the tracker keeper somewhere";
  ASSERT_EQ(run_foos(args + (dir / "again").string(), &out, "foos_robustness"), 0) << out;
  EXPECT_EQ(nlohmann::json::parse(out)["singles"], m["singles"]);
  EXPECT_EQ(run_foos("robustness tracker --out " + (dir / "x").string(), &out, "foos_robustness"),
            2);
  EXPECT_THAT(out, HasSubstr("AGENT 'tracker' is a scripted policy: give --role striker or "
                             "--role goalkeeper"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace foos::test
