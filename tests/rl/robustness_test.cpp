// foos robustness: the axes it sweeps, the settings it plays, and the command end to end.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "engine/randomize.h"
#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/stats.h"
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
  // the ends of a range that no float holds exactly lie inside it
  const std::vector<RobustnessAxis> restitution = robustness_axes(game(), {"wall_restitution"});
  const RobustnessAxis& r = restitution.front();
  ASSERT_EQ(r.range, (DrawRange{0.55f, 0.85f}));
  const std::vector<double> rv = r.values(5);
  EXPECT_TRUE(!r.inside(rv[0]) && r.inside(rv[1]) && r.inside(rv[2]) && r.inside(rv[3]) &&
              !r.inside(rv[4]))
      << rv[1] << " " << rv[3];
  // a latency: whole steps, each once, from 0
  const std::vector<double> l = axis(axes, "observation_latency").values(9);
  EXPECT_EQ(l, (std::vector<double>{0, 1, 2, 3}));
  EXPECT_THROW(robustness_axes(cfg, {"ball_mass"}), std::invalid_argument);
}

// The paired interval of stats.h: outcomes that agree carry no noise of the ratio, and on
// simulated paired episodes with known rates the 95 % interval covers the true ratio 95 % of
// the time, narrower than the interval that treats the settings as independent.
TEST(Robustness, ThePairedRatioIntervalCoversTheTrueRatio) {
  const PairedRatio same = paired_ratio_interval(50, 0, 0);
  EXPECT_EQ(same.ratio, 1.0);
  EXPECT_EQ(same.lo, 1.0);
  EXPECT_EQ(same.hi, 1.0);
  const PairedRatio none = paired_ratio_interval(0, 0, 0);  // no event: all but unknown
  EXPECT_EQ(none.ratio, 1.0);
  EXPECT_LT(none.lo, 0.1);
  EXPECT_GT(none.hi, 10.0);
  EXPECT_NEAR(paired_ratio_interval(100, 34, 110).ratio, 134.0 / 210.0, 1e-12);
  EXPECT_THROW(paired_ratio_interval(-1, 0, 0), std::invalid_argument);

  // 2000 episodes, rates 3 % and 4 % (true ratio 0.75): the second condition replays the
  // first's draw in 70 % of the episodes, a fresh one in the rest
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double p1 = 0.03, p2 = 0.04, truth = p1 / p2;
  const int reps = 2000, n = 2000;
  int covered = 0;
  double paired_width = 0, independent_width = 0;
  for (int rep = 0; rep < reps; ++rep) {
    long both = 0, only1 = 0, only2 = 0;
    for (int i = 0; i < n; ++i) {
      const double u = U(rng), v = U(rng) < 0.7 ? u : U(rng);
      const bool e1 = u < p1, e2 = v < p2;
      both += e1 && e2, only1 += e1 && !e2, only2 += !e1 && e2;
    }
    const PairedRatio k = paired_ratio_interval(both, only1, only2);
    covered += k.lo <= truth && truth <= k.hi;
    paired_width += std::log(k.hi / k.lo);
    // the same counts as two independent samples: Var ln = 1/k1 - 1/n + 1/k2 - 1/n
    const double k1 = double(both + only1), k2 = double(both + only2);
    independent_width += 2 * 1.96 * std::sqrt(1 / k1 - 1.0 / n + 1 / k2 - 1.0 / n);
  }
  // the coverage of 2000 intervals has a standard error of 0.005 at 95 %
  EXPECT_GE(covered, int(0.93 * reps));
  EXPECT_LE(covered, int(0.97 * reps));
  EXPECT_LT(paired_width, 0.8 * independent_width);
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
  EXPECT_THAT(out, HasSubstr("against the target 0.90 of nominal, "));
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
  // lateral_speed 3.5 m/s is the nominal table: the same episodes, so every outcome pairs and
  // the keeper keeps exactly its rate
  const nlohmann::json& at_nominal = m["singles"][1]["points"][1];
  ASSERT_EQ(m["singles"][1]["param"], "lateral_speed");
  ASSERT_DOUBLE_EQ(at_nominal["value"].get<double>(), 3.5);
  EXPECT_EQ(at_nominal["goals"], m["nominal"]["goals"]);
  EXPECT_EQ(at_nominal["paired"]["nominal_only"], 0);
  EXPECT_EQ(at_nominal["paired"]["setting_only"], 0);
  EXPECT_EQ(at_nominal["paired"]["both"], m["nominal"]["goals"]);
  EXPECT_EQ(at_nominal["kept"].get<double>(), 1.0);
  EXPECT_EQ(at_nominal["kept_ci95"], nlohmann::json({1.0, 1.0}));
  EXPECT_EQ(at_nominal["verdict"], "meets");
  // every setting inside the ranges has one verdict against the target
  size_t inside = 0;
  for (const auto& s : m["singles"])
    for (const auto& p : s["points"]) {
      inside += p["inside_range"].get<bool>();
      const double kept = p["kept"], lo = p["kept_ci95"][0], hi = p["kept_ci95"][1];
      EXPECT_TRUE(lo <= kept && kept <= hi) << p.dump();
    }
  const nlohmann::json& t = m["against_target"];
  EXPECT_EQ(m["target"].get<double>(), 0.9);
  EXPECT_EQ(t["meets"].size() + t["misses"].size() + t["undecided"].size(), inside);
  ASSERT_EQ(run_foos(args + (dir / "again").string(), &out, "foos_robustness"), 0) << out;
  EXPECT_EQ(nlohmann::json::parse(out)["singles"], m["singles"]);
  EXPECT_EQ(run_foos("robustness tracker --out " + (dir / "x").string(), &out, "foos_robustness"),
            2);
  EXPECT_THAT(out, HasSubstr("AGENT 'tracker' is a scripted policy: give --role striker or "
                             "--role goalkeeper"));
  EXPECT_EQ(
      run_foos("robustness tracker --role goalkeeper --target 0 --out " + (dir / "x").string(),
               &out, "foos_robustness"),
      2);
  EXPECT_THAT(out, HasSubstr("--target 0: give the share of the nominal rate to keep"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace foos::test
