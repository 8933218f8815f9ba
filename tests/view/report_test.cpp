// The run report: charts, band, PPO metrics and the embedded GIFs are in the HTML.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "engine/scripted_policy.h"
#include "view/replay.h"
#include "view/report.h"

namespace foos {
namespace {

namespace fs = std::filesystem;

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

// A run folder with two seeds of progress.csv and one recorded replay.
fs::path make_run(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  for (int seed = 1; seed <= 2; ++seed) {
    fs::create_directories(dir / fmt::format("seed{}", seed));
    std::ofstream f(dir / fmt::format("seed{}", seed) / "progress.csv");
    f << "samples,wall_s,mean_return,goal_rate,behind_striker_rate,mean_episode_steps,"
         "train/value_loss,train/approx_kl,train/clip_fraction\n";
    for (int i = 1; i <= 20; ++i)
      f << i * 2048 << "," << 0.1 * i << "," << std::tanh(i / 8.0) + 0.01 * seed << "," << 0.02 * i
        << "," << 0.3 << "," << 50 - i << "," << 1.0 / i << "," << 0.01 << "," << 0.1 << "\n";
  }
  EnvConfig cfg;
  BatchEnv env(cfg, 2, 3, 1);
  env.reset(nullptr, nullptr);
  ReplayRecorder rec(env, {0}, 1, "tracker", "none");
  rec.record(env);
  for (int t = 0; t < 60 && !rec.done(); ++t) {
    apply_scripted(ScriptedKind::tracker, Role::striker, env, 3);
    env.step(StepOutputs{});
    rec.record(env);
  }
  fs::create_directories(dir / "replays");
  save_replay((dir / "replays" / "rollout_1.foosreplay").string(), rec.replay());
  return dir;
}

TEST(Report, HoldsItsChartsAndGifs) {
  const fs::path dir = make_run("foos_report_run");
  ReportOptions opt;
  opt.gif_width = 96, opt.gif_height = 64, opt.max_gif_frames = 20;
  const std::string path = write_run_report(dir.string(), opt);
  EXPECT_EQ(path, (dir / "report.html").string());
  std::ifstream in(path);
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("Average cumulative reward per rollout"), std::string::npos);
  EXPECT_NE(html.find("Goal rate"), std::string::npos);
  EXPECT_NE(html.find("Episode length"), std::string::npos);
  EXPECT_NE(html.find("train/value_loss"), std::string::npos);
  EXPECT_NE(html.find("Throughput"), std::string::npos);
  // 4 learning curves + 3 PPO metrics + throughput, the first seven with a band (2 seeds).
  EXPECT_EQ(count(html, "<svg"), 8u);
  EXPECT_EQ(count(html, "class=\"band\""), 7u);
  // The replay was rendered next to itself and embedded.
  EXPECT_TRUE(fs::exists(dir / "replays" / "rollout_1.gif"));
  EXPECT_EQ(count(html, "src=\"data:image/gif;base64,R0lGOD"), 1u);  // "GIF8" in base64
  // Self-contained: no external resources.
  EXPECT_EQ(html.find("http://www.w3.org/2000/svg\"") != std::string::npos, true);
  EXPECT_EQ(count(html, "src=\"http"), 0u);
  fs::remove_all(dir);
}

TEST(Report, MissingRunFailsClearly) {
  const fs::path dir = fs::path(::testing::TempDir()) / "foos_report_empty";
  fs::create_directories(dir);
  try {
    build_run_report(dir.string());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("progress.csv"), std::string::npos);
  }
  fs::remove_all(dir);
}

TEST(Report, BootstrapBandBracketsTheMean) {
  std::vector<Series> runs;
  for (int k = 0; k < 5; ++k) {
    Series s;
    for (int i = 0; i < 10; ++i) s.x.push_back(i), s.y.push_back(i + 0.5 * (k - 2));
    runs.push_back(s);
  }
  const Band b = bootstrap_band(runs, 2000, 1);
  ASSERT_EQ(b.mean.size(), 10u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_DOUBLE_EQ(b.mean[i], double(i));
    EXPECT_LT(b.lo[i], b.mean[i]);
    EXPECT_GT(b.hi[i], b.mean[i]);
    // The offsets {-1, -.5, 0, .5, 1} have sd 0.79; the 95% band of the mean of 5 is about
    // +-1.96 * 0.71 / sqrt(5) = +-0.62 (bootstrap uses the biased sd).
    EXPECT_NEAR(b.hi[i] - b.lo[i], 1.24, 0.25);
  }
  // Same runs, same seed: the same band.
  const Band again = bootstrap_band(runs, 2000, 1);
  EXPECT_EQ(again.lo, b.lo);
  // Identical runs have a zero-width band.
  const Band flat = bootstrap_band({runs[0], runs[0]}, 100, 1);
  EXPECT_EQ(flat.lo, flat.hi);
}

TEST(Report, Base64AndEscaping) {
  EXPECT_EQ(base64_encode({'f', 'o', 'o', 'b', 'a'}), "Zm9vYmE=");
  EXPECT_EQ(base64_encode({'f', 'o', 'o', 'b', 'a', 'r'}), "Zm9vYmFy");
  EXPECT_EQ(html_escape("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
  const std::string m =
      html_matrix("goal rate", {"s0", "s1"}, {"g0", "g1"}, {{0.1, 0.2}, {0.3, 0.4}}, 0, 1);
  EXPECT_EQ(count(m, "<td"), 4u);
  EXPECT_NE(m.find("0.400"), std::string::npos);
}

}  // namespace
}  // namespace foos
