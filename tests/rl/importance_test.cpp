// The dropout permutation test (rl/experiments/importance.h): the score on a crafted agent that
// reads one channel only, and foos experiment obs-importance / obs-drop-worst end to end (with the
// histograms recorded in training, tests/rl/obs_histogram_test.cpp).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "rl/agents/agent.h"
#include "rl/agents/agent_policy.h"
#include "rl/agents/episode_runner.h"
#include "rl/experiments/experiment.h"
#include "rl/experiments/importance.h"
#include "rl/files/checkpoint_io.h"
#include "rl/train/obs_histogram.h"
#include "rl/train/trainer.h"
#include "tests/rl/foos_cli.h"
#include "tests/rl/striker_play.h"

namespace foos {
namespace {

using test::random_play_histograms;
using test::striker_env;

namespace fs = std::filesystem;

using test::read_file_text;

int run(const std::string& args, std::string* out) {
  return test::run_foos(args, out,
                        std::string("foos_rl_importance_") +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

// A linear continuous actor (no hidden layer) whose weights are zero except on the inputs
// of `channel`, no observation normaliser.
Agent one_channel_agent(const EnvConfig& cfg, const std::string& channel) {
  const BatchEnv probe(cfg, 1, 0, 1);
  AgentSpec spec;
  spec.role = "striker";
  for (Channel c : cfg.effective_channels()) spec.channels.push_back(channel_name(c));
  spec.net.obs_dim = probe.obs_dim(Role::striker);
  spec.net.head = HeadKind::continuous;
  spec.net.action_dim = 2;
  spec.net.actor_layers = {};
  spec.net.critic_layers = {8};
  spec.obs_norm = false;
  Agent a(spec, 11);
  const auto layout = a.net.layout();
  const ParamInfo& w = layout.at(0);  // actor.0.weight [2][obs_dim]
  EXPECT_EQ(w.name, "actor.0.weight");
  for (std::ptrdiff_t i = w.offset; i < w.offset + w.size; ++i) a.net.params[size_t(i)] = 0;
  for (const ChannelSpan& s : channel_spans(cfg, Role::striker))
    if (s.name == channel)
      for (int out = 0; out < 2; ++out)
        for (int d = s.begin; d < s.begin + s.width; ++d)  // lateral: towards the ball's side
          a.net.params[size_t(w.offset + std::ptrdiff_t(out) * spec.net.obs_dim + d)] =
              out == 0 ? 3.0f : -2.0f + 0.5f * float(d - s.begin);
  return a;
}

TEST(PermutationImportance, OnlyTheChannelTheAgentReadsMatters) {
  const EnvConfig cfg = striker_env();
  const std::vector<ChannelSpan> spans = channel_spans(cfg, Role::striker);
  ASSERT_EQ(spans.size(), 3u);
  EXPECT_EQ(spans[0].name, "own_rod");
  EXPECT_EQ(spans[0].width, 4);
  EXPECT_EQ(spans[1].name, "player_positions");
  EXPECT_EQ(spans[1].width, 3);
  EXPECT_EQ(spans[2].name, "ball");
  EXPECT_EQ(spans[2].begin, 7);
  EXPECT_EQ(spans[2].width, 4);
  const ObsHistograms h = random_play_histograms(cfg, 300);
  ImportanceOptions o;
  o.episodes = 32;
  o.seed = 5;
  for (const std::string reads : {"ball", "own_rod"}) {
    const Agent agent = one_channel_agent(cfg, reads);
    const AgentImportance r = permutation_importance(cfg, Role::striker, agent, h, o);
    ASSERT_EQ(r.channels.size(), 3u);
    ASSERT_EQ(r.dimensions.size(), 11u);
    for (const PerturbationScore& s : r.channels) {
      EXPECT_DOUBLE_EQ(s.score, s.perturbed - r.baseline);
      if (s.name == reads)
        EXPECT_GT(std::abs(s.score), 0.05) << reads << ": " << s.name << " " << s.score;
      else  // the agent ignores it: the same actions, the same episodes, exactly
        EXPECT_EQ(s.score, 0.0) << reads << ": " << s.name;
    }
    for (const PerturbationScore& s : r.dimensions)
      if (s.name.rfind(reads + "[", 0) != 0) EXPECT_EQ(s.score, 0.0) << s.name;
    // the same seed gives the same scores
    const AgentImportance again = permutation_importance(cfg, Role::striker, agent, h, o);
    for (size_t c = 0; c < r.channels.size(); ++c)
      EXPECT_EQ(again.channels[c].perturbed, r.channels[c].perturbed);
  }
}

TEST(FoosExperiment, ObsImportanceRunsEndToEndAndResumesThenDropWorstRetrains) {
  const fs::path dir = fs::temp_directory_path() / "foos_rl_importance_e2e",
                 drop = fs::temp_directory_path() / "foos_rl_importance_drop";
  fs::remove_all(dir);
  fs::remove_all(drop);
  const std::string cmd =
      "experiment obs-importance --seeds 2 --samples 4096 --threads 1 --jobs 2 --eval-episodes 4 "
      "--out " +
      dir.string();
  std::string out;
  ASSERT_EQ(run(cmd, &out), 0) << out;
  for (int s : {1, 2}) {
    const fs::path r = dir / "players" / ("seed-" + std::to_string(s));
    const auto h = nlohmann::json::parse(read_file_text(r / "obs_histograms.json"));
    EXPECT_EQ(h.at("rows").get<int64_t>(), 4096 + 1);  // every observation the learner saw
    EXPECT_EQ(h.at("dims").get<int>(), 11);
    EXPECT_EQ(h.at("channels"), (std::vector<std::string>{"own_rod", "player_positions", "ball"}));
  }
  const auto imp = nlohmann::json::parse(read_file_text(dir / "importance.json"));
  EXPECT_EQ(imp.at("experiment"), "obs-importance");
  EXPECT_EQ(imp.at("episodes_per_perturbation").get<int>(), 4);
  ASSERT_EQ(imp.at("channels").size(), 3u);
  EXPECT_EQ(imp.at("dimensions").size(), 11u);
  double worst = -1e300;
  std::string worst_name;
  for (const auto& c : imp.at("channels")) {
    ASSERT_EQ(c.at("per_agent").size(), 2u);
    const double a = c.at("per_agent")[0], b = c.at("per_agent")[1], m = c.at("mean");
    EXPECT_NEAR(m, (a + b) / 2, 1e-12);
    EXPECT_EQ(c.at("min").get<double>(), std::min(a, b));
    if (m > worst) worst = m, worst_name = c.at("name");
  }
  EXPECT_EQ(imp.at("worst_channel"), worst_name);
  const std::string csv = read_file_text(dir / "importance.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 3 + 11);
  EXPECT_EQ(csv.rfind("experiment,budget,samples,episodes,level,name,agents,score_mean,", 0), 0u);
  const std::string html = read_file_text(dir / "report.html");
  EXPECT_NE(html.find("Importance scores (Fig. 4)"), std::string::npos);
  size_t bars = 0, dots = 0;
  for (size_t p = 0; (p = html.find("class=\"bar\"", p)) != std::string::npos; ++p) ++bars;
  for (size_t p = 0; (p = html.find("class=\"agent\"", p)) != std::string::npos; ++p) ++dots;
  EXPECT_EQ(bars, 3u);
  EXPECT_EQ(dots, 6u);  // 3 channels x 2 agents

  // interrupted: a run lost its agent.ckpt, its last checkpoint, its histograms and eval.json
  const std::string imp_before = read_file_text(dir / "importance.json");
  const fs::path cut = dir / "players" / "seed-2";
  const std::string hist_before = read_file_text(cut / "obs_histograms.json");
  fs::remove(cut / "agent.ckpt");
  fs::remove(cut / "eval.json");
  fs::remove(cut / "obs_histograms.json");
  ASSERT_TRUE(fs::remove(cut / "checkpoints" / "ckpt-000000002.ckpt"));
  ASSERT_EQ(run(cmd, &out), 0) << out;
  EXPECT_NE(out.find("1 done, 1 to resume, 0 to evaluate, 0 fresh"), std::string::npos) << out;
  EXPECT_EQ(read_file_text(cut / "obs_histograms.json"), hist_before);  // from the trainer state
  EXPECT_EQ(read_file_text(dir / "importance.json"), imp_before);
  // the histograms file gone from a finished run: the checkpoint's trainer state has them
  fs::remove(cut / "obs_histograms.json");
  ASSERT_EQ(run(cmd, &out), 0) << out;
  EXPECT_EQ(read_file_text(dir / "importance.json"), imp_before);

  // obs-drop-worst: without --importance, or with a folder holding no result: clear errors
  const std::string dcmd =
      "experiment obs-drop-worst --seeds 1 --samples 2048 --threads 1 --eval-episodes 2 --out " +
      drop.string();
  EXPECT_EQ(run(dcmd, &out), 2);
  EXPECT_NE(out.find("obs-drop-worst needs --importance DIR"), std::string::npos) << out;
  EXPECT_EQ(run(dcmd + " --importance " + (dir / "players").string(), &out), 2);
  EXPECT_NE(out.find("--importance " + (dir / "players").string() + ": no "), std::string::npos)
      << out;
  EXPECT_NE(out.find("importance.json"), std::string::npos) << out;
  const fs::path bogus = fs::temp_directory_path() / "foos_rl_importance_bogus";
  fs::remove_all(bogus);
  fs::create_directories(bogus);
  std::ofstream(bogus / "importance.json")
      << R"({"format": "foos-importance-1", "experiment": "obs-players"})";
  EXPECT_EQ(run(dcmd + " --importance " + bogus.string(), &out), 2);
  EXPECT_NE(out.find("is not an obs-importance result"), std::string::npos) << out;
  std::ofstream(bogus / "importance.json", std::ios::trunc) << "{ not json";
  EXPECT_EQ(run(dcmd + " --importance " + bogus.string(), &out), 2);
  EXPECT_NE(out.find((bogus / "importance.json").string()), std::string::npos) << out;
  EXPECT_NE(out.find("parse error"), std::string::npos) << out;
  fs::remove_all(bogus);
  EXPECT_FALSE(fs::exists(drop));
  EXPECT_EQ(run("experiment obs-players --seeds 1 --samples 2048 --importance " + dir.string() +
                    " --out " + drop.string(),
                &out),
            2);
  EXPECT_NE(out.find("--importance is only for obs-drop-worst"), std::string::npos) << out;
  // with it: the full space against the space without the worst channel
  ASSERT_EQ(run(dcmd + " --importance " + dir.string(), &out), 0) << out;
  EXPECT_NE(out.find("dropping '" + worst_name + "'"), std::string::npos) << out;
  const auto plan = nlohmann::json::parse(read_file_text(drop / "experiment.json"));
  EXPECT_EQ(plan.at("drop_channel"), worst_name);
  const auto table =
      nlohmann::json::parse(read_file_text(drop / ("without-" + worst_name) / "table-config.json"));
  const auto ch = table.at("observation").at("channels").get<std::vector<std::string>>();
  EXPECT_EQ(ch.size(), 2u);
  EXPECT_EQ(std::find(ch.begin(), ch.end(), worst_name), ch.end());
  const auto k =
      load_agent_checkpoint((drop / ("without-" + worst_name) / "seed-1" / "agent.ckpt").string());
  EXPECT_EQ(k.channels, ch);
  const auto summary = nlohmann::json::parse(read_file_text(drop / "summary.json"));
  ASSERT_EQ(summary.at("variants").size(), 2u);
  EXPECT_EQ(summary.at("variants")[0].at("variant"), "full");
  fs::remove_all(dir);
  fs::remove_all(drop);
}

}  // namespace
}  // namespace foos
