// foos experiment: the definitions, the bootstrap statistics, and the command end to end
// (a tiny budget), its resume and its errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "rl/experiments/experiment.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/file_io.h"
#include "tests/rl/foos_cli.h"

namespace foos {
namespace {

namespace fs = std::filesystem;

TEST(ExperimentStats, BootstrapIntervalBracketsTheMeanAndIsReproducible) {
  const std::vector<double> v = {0.1, 0.4, 0.35, 0.2, 0.9};
  const Interval a = bootstrap_mean(v, 1000, 7), b = bootstrap_mean(v, 1000, 7);
  EXPECT_NEAR(a.value, 0.39, 1e-12);
  EXPECT_LT(a.lo, a.value);
  EXPECT_GT(a.hi, a.value);
  EXPECT_GE(a.lo, 0.1);  // a mean of resampled values stays within their range
  EXPECT_LE(a.hi, 0.9);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  const Interval c = bootstrap_mean(v, 1000, 8);  // another seed: another (close) interval
  EXPECT_TRUE(c.lo != a.lo || c.hi != a.hi);
  EXPECT_NEAR(c.lo, a.lo, 0.1);
  // identical seeds: no spread
  const Interval same = bootstrap_mean({0.5, 0.5, 0.5});
  EXPECT_EQ(same.lo, 0.5);
  EXPECT_EQ(same.hi, 0.5);
}

TEST(ExperimentStats, CurveStatisticsUseTheMeanCurve) {
  const std::vector<std::vector<double>> curves = {
      {NAN, 1.0, 3.0, 2.0}, {0.0, 2.0, 5.0, 4.0, 9.0}, {0.0, 0.0, 1.0, 3.0}};
  const auto m = mean_curve(curves);
  ASSERT_EQ(m.size(), 4u);  // the shortest curve
  EXPECT_TRUE(std::isnan(m[0]));
  EXPECT_DOUBLE_EQ(m[1], 1.0);
  EXPECT_DOUBLE_EQ(m[2], 3.0);
  EXPECT_DOUBLE_EQ(m[3], 3.0);
  int64_t at = -2;
  EXPECT_DOUBLE_EQ(max_finite(m, &at), 3.0);
  EXPECT_EQ(at, 2);
  EXPECT_DOUBLE_EQ(last_finite({1.0, 2.0, NAN}), 2.0);
  const Interval mx = bootstrap_curve_statistic(
      curves, [](const auto& c) { return max_finite(c); }, 500, 3);
  EXPECT_DOUBLE_EQ(mx.value, 3.0);
  EXPECT_LE(mx.lo, mx.value);
  EXPECT_GE(mx.hi, mx.value);
  EXPECT_LE(mx.hi, 5.0);  // no resample's mean exceeds the largest curve value
  const Interval again = bootstrap_curve_statistic(
      curves, [](const auto& c) { return max_finite(c); }, 500, 3);
  EXPECT_EQ(mx.lo, again.lo);
  EXPECT_EQ(mx.hi, again.hi);
}

TEST(ExperimentDefs, VariantsBudgetsAndNames) {
  const ExperimentDef& p = find_experiment("obs-players");
  ASSERT_EQ(p.variants.size(), 2u);
  EXPECT_EQ(p.variants[0].channels, (std::vector<std::string>{"own_rod", "ball"}));
  EXPECT_EQ(p.variants[1].channels,
            (std::vector<std::string>{"own_rod", "player_positions", "ball"}));
  EXPECT_EQ(find_experiment("obs-binary").variants[1].channels.size(), 5u);
  const ExperimentDef& a = find_experiment("action-space");
  ASSERT_EQ(a.variants.size(), 4u);
  EXPECT_EQ(budget_samples(p, "paper", 0), 1050 * 2048);
  EXPECT_EQ(budget_samples(a, "paper", 0), 2100 * 2048);
  EXPECT_EQ(budget_samples(a, "quick", 0), kQuickRollouts * 2048);
  EXPECT_EQ(budget_samples(a, "quick", 5000), 5000);
  EXPECT_THROW(budget_samples(a, "long", 0), ExperimentError);
  int slow = 0;
  for (const auto& v : a.variants) {
    const TrainConfig c = variant_config(v, 4096, "");
    EXPECT_EQ(c.action_space, v.train.at("action_space"));
    EXPECT_EQ(c.num_envs, 1);
    EXPECT_EQ(c.rollout_transitions(), 2048);
    if (c.learning_rate == 3e-5) {
      ++slow;
      EXPECT_EQ(c.actor_layers, (std::vector<int>{64, 64}));
      EXPECT_EQ(c.critic_layers, (std::vector<int>{64, 64}));
    } else {
      EXPECT_EQ(c.learning_rate, 3e-4);
      EXPECT_EQ(c.actor_layers, (std::vector<int>{128, 128}));
    }
  }
  EXPECT_EQ(slow, 2);
  auto message = [](const std::string& name) {
    try {
      find_experiment(name);
    } catch (const ExperimentError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const ExperimentDef& imp = find_experiment("obs-importance");
  EXPECT_TRUE(imp.importance_test);
  ASSERT_EQ(imp.variants.size(), 1u);
  EXPECT_TRUE(variant_config(imp.variants[0], 4096, "").record_obs_histograms);
  EXPECT_FALSE(variant_config(p.variants[1], 4096, "").record_obs_histograms);
  EXPECT_EQ(imp.variants[0].channels, p.variants[1].channels);
  EXPECT_EQ(variant_config(imp.variants[0], 4096, "").learning_rate, 3e-5);
  EXPECT_EQ(variant_config(imp.variants[0], 4096, "").action_space, "continuous");
  // obs-drop-worst: its variants come from the plan's dropped channel
  const ExperimentDef& dw = find_experiment("obs-drop-worst");
  ExperimentPlan plan;
  plan.experiment = dw.name;
  EXPECT_THROW(plan_variants(dw, plan), ExperimentError);
  plan.drop_channel = "player_positions";
  const auto vs = plan_variants(dw, plan);
  ASSERT_EQ(vs.size(), 2u);
  EXPECT_EQ(vs[0].name, "full");
  EXPECT_EQ(vs[1].name, "without-player_positions");
  EXPECT_EQ(vs[1].channels, (std::vector<std::string>{"own_rod", "ball"}));
  plan.drop_channel = "contact";
  EXPECT_THROW(plan_variants(dw, plan), ExperimentError);
  const std::string unknown = message("obs-everything");
  EXPECT_NE(unknown.find("unknown experiment 'obs-everything'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("obs-players, obs-importance, obs-drop-worst, obs-binary, action-space"),
            std::string::npos)
      << unknown;
}

// ---- foos experiment, end to end ------------------------------------------------------------

int run(const std::string& args, std::string* output = nullptr) {
  return test::run_foos(args, output,
                        std::string("foos_rl_experiment_") +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

using test::read_file_text;

// SHA-256 and mtime of every file of the runs, keyed by path.
std::map<std::string, std::pair<std::string, fs::file_time_type>> snapshot(const fs::path& dir) {
  std::map<std::string, std::pair<std::string, fs::file_time_type>> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().string().find("/seed-") != std::string::npos)
      m[e.path().string()] = {sha256_file_hex(e.path().string()), fs::last_write_time(e.path())};
  return m;
}

TEST(FoosExperiment, RunsEndToEndResumesAndRefusesAnotherExperiment) {
  const fs::path dir = fs::temp_directory_path() / "foos_rl_experiment_e2e";
  fs::remove_all(dir);
  const std::string cmd =
      "experiment obs-players --seeds 2 --samples 4096 --threads 1 --jobs 2 "
      "--eval-episodes 4 --out " +
      dir.string();
  std::string out;
  ASSERT_EQ(run(cmd, &out), 0) << out;
  EXPECT_NE(out.find("runs 4/4 done"), std::string::npos) << out;
  EXPECT_NE(out.find("0 done, 0 to resume, 0 to evaluate, 4 fresh"), std::string::npos) << out;
  for (const char* v : {"initial", "players"})
    for (int s : {1, 2}) {
      const fs::path r = dir / v / ("seed-" + std::to_string(s));
      for (const char* f : {"config.json", "progress.csv", "agent.ckpt", "eval.json", "train.log"})
        EXPECT_TRUE(fs::exists(r / f)) << (r / f);
      const AgentCheckpoint k = load_agent_checkpoint((r / "agent.ckpt").string());
      EXPECT_EQ(k.samples, 4096);
      EXPECT_EQ(k.channels,
                std::string(v) == "initial"
                    ? (std::vector<std::string>{"own_rod", "ball"})
                    : (std::vector<std::string>{"own_rod", "player_positions", "ball"}));
      const auto cfg = nlohmann::json::parse(read_file_text(r / "config.json"));
      EXPECT_EQ(cfg.at("seed").get<int>(), s);
      EXPECT_EQ(cfg.at("threads").get<int>(), 1);
    }
  const auto summary = nlohmann::json::parse(read_file_text(dir / "summary.json"));
  EXPECT_EQ(summary.at("experiment"), "obs-players");
  ASSERT_EQ(summary.at("variants").size(), 2u);
  for (const auto& v : summary.at("variants")) {
    EXPECT_EQ(v.at("seeds").size(), 2u);
    const auto& m = v.at("metrics").at("rollout/ep_rew_mean");
    EXPECT_EQ(m.at("rollouts").get<int>(), 2);
    const double mean = m.at("max").at("mean"), lo = m.at("max").at("lo"),
                 hi = m.at("max").at("hi");
    EXPECT_LE(lo, hi);
    EXPECT_TRUE(std::isfinite(mean));
    const auto& g = v.at("goal_rate_deterministic").at("empty_goal");
    EXPECT_EQ(g.at("per_seed").size(), 2u);
    EXPECT_GE(g.at("mean").get<double>(), g.at("min").get<double>());
    EXPECT_LE(g.at("mean").get<double>(), g.at("max").get<double>());
  }
  const std::string csv = read_file_text(dir / "summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);  // header + 2 variants x 2 metrics
  EXPECT_EQ(csv.rfind("experiment,budget,samples,variant,label,group,metric,seeds,", 0), 0u);
  const std::string html = read_file_text(dir / "report.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("class=\"band\""), std::string::npos);
  EXPECT_NE(html.find("initial (own_rod, ball)"), std::string::npos);

  // Resume: one run lost its agent.ckpt, its eval.json and its last checkpoint (as if it
  // was killed after rollout 1), another run is gone. The re-run skips the others.
  const auto before = snapshot(dir);
  const std::string summary_before = read_file_text(dir / "summary.json");
  const fs::path cut = dir / "initial" / "seed-2", gone = dir / "players" / "seed-1";
  const std::string cut_csv = read_file_text(cut / "progress.csv");
  const auto cut_params = load_agent_checkpoint((cut / "agent.ckpt").string()).params;
  const auto gone_params = load_agent_checkpoint((gone / "agent.ckpt").string()).params;
  fs::remove(cut / "agent.ckpt");
  fs::remove(cut / "eval.json");
  ASSERT_TRUE(fs::remove(cut / "checkpoints" / "ckpt-000000002.ckpt"));
  fs::remove_all(gone);
  ASSERT_EQ(run(cmd, &out), 0) << out;
  EXPECT_NE(out.find("2 done, 1 to resume, 0 to evaluate, 1 fresh"), std::string::npos) << out;
  const auto after = snapshot(dir);
  for (const auto& [path, hm] : before) {
    if (path.rfind(cut.string(), 0) == 0 || path.rfind(gone.string(), 0) == 0) continue;
    ASSERT_TRUE(after.count(path)) << path;
    EXPECT_EQ(after.at(path).first, hm.first) << path << " changed";
    EXPECT_EQ(after.at(path).second, hm.second) << path << " was rewritten";
  }
  const AgentCheckpoint resumed = load_agent_checkpoint((cut / "agent.ckpt").string()),
                        retrained = load_agent_checkpoint((gone / "agent.ckpt").string());
  EXPECT_EQ(resumed.samples, 4096);
  EXPECT_EQ(retrained.samples, 4096);
  // training is deterministic, so the resumed and the retrained runs (and the summary) are
  // what they were (the checkpoints' wall_s and progress.csv's timing columns aside)
  auto same = [](const std::vector<Tensor>& a, const std::vector<Tensor>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
      if (a[i].name != b[i].name || a[i].data != b[i].data) return false;
    return true;
  };
  EXPECT_TRUE(same(resumed.params, cut_params));
  EXPECT_TRUE(same(retrained.params, gone_params));
  const std::string cut_csv_after = read_file_text(cut / "progress.csv");
  EXPECT_EQ(std::count(cut_csv.begin(), cut_csv.end(), '\n'),
            std::count(cut_csv_after.begin(), cut_csv_after.end(), '\n'));
  EXPECT_EQ(read_file_text(dir / "summary.json"), summary_before);

  // A third run with everything done trains nothing.
  ASSERT_EQ(run(cmd, &out), 0) << out;
  EXPECT_NE(out.find("4 done, 0 to resume, 0 to evaluate, 0 fresh"), std::string::npos) << out;
  // A finished run without its eval.json is only evaluated (deterministically: the same file).
  const fs::path ev = dir / "players" / "seed-2" / "eval.json";
  const std::string eval_before = read_file_text(ev);
  fs::remove(ev);
  ASSERT_EQ(run(cmd, &out), 0) << out;
  EXPECT_NE(out.find("3 done, 0 to resume, 1 to evaluate, 0 fresh"), std::string::npos) << out;
  EXPECT_EQ(read_file_text(ev), eval_before);
  // One killed after its final checkpoint and evaluation, before its report.html, gets the
  // report (and the same eval.json) on the next run.
  const fs::path rep = dir / "initial" / "seed-1" / "report.html";
  ASSERT_TRUE(fs::remove(rep));
  ASSERT_EQ(run(cmd, &out), 0) << out;
  EXPECT_NE(out.find("3 done, 0 to resume, 1 to evaluate, 0 fresh"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(rep));
  EXPECT_EQ(read_file_text(ev), eval_before);

  // Another experiment, seed set or budget in the same folder: refused, naming DIR and key.
  EXPECT_EQ(run("experiment obs-binary --seeds 2 --samples 4096 --out " + dir.string(), &out), 2);
  EXPECT_NE(out.find(dir.string()), std::string::npos) << out;
  EXPECT_NE(out.find("key 'experiment'"), std::string::npos) << out;
  EXPECT_EQ(
      run("experiment obs-players --seeds 3 --samples 4096 --eval-episodes 4 --out " + dir.string(),
          &out),
      2);
  EXPECT_NE(out.find("key 'seeds'"), std::string::npos) << out;
  EXPECT_EQ(run("experiment obs-players --seeds 2 --eval-episodes 4 --out " + dir.string(), &out),
            2);
  EXPECT_NE(out.find("key 'samples'"), std::string::npos) << out;
  fs::remove_all(dir);
}

TEST(FoosExperiment, UnknownNamesAndBadOptionsFailClearly) {
  const fs::path dir = fs::temp_directory_path() / "foos_rl_experiment_never";
  fs::remove_all(dir);
  std::string out;
  EXPECT_EQ(run("experiment obs-importance --eval-episodes 0 --out " + dir.string(), &out), 2);
  EXPECT_NE(out.find("obs-importance: --eval-episodes must be >= 1"), std::string::npos) << out;
  EXPECT_EQ(run("experiment obs-nothing --out " + dir.string(), &out), 2);
  EXPECT_NE(out.find("unknown experiment 'obs-nothing'"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir));
  // a folder with something else in it is not taken over
  fs::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "mine\n";
  EXPECT_EQ(run("experiment obs-players --samples 2048 --out " + dir.string(), &out), 2);
  EXPECT_NE(out.find("holds no experiment.json"), std::string::npos) << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace foos
