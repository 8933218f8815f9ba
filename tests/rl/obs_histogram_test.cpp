// Histograms of the observations seen in training (rl/train/obs_histogram.h): counting, the
// JSON form, the seeded sampler, and their recording by the trainer (record_obs_histograms:
// training unchanged, the histograms continued across a resume).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "rl/agents/episode_runner.h"
#include "rl/agents/policy.h"
#include "rl/train/obs_histogram.h"
#include "rl/train/trainer.h"
#include "tests/rl/striker_play.h"

namespace foos {
namespace {

using test::random_play_histograms;
using test::striker_env;

TEST(ObsHistograms, CountEveryValueAndRoundTripThroughJson) {
  ObsHistograms h(2, 4);  // bins of width 0.5 over [-1, 1]
  const float rows[] = {-1.0f, 0.9f, -0.6f, 1.0f, 0.1f, 0.2f, 3.0f, -2.0f};
  h.add(rows, 4);
  EXPECT_EQ(h.rows, 4);
  EXPECT_EQ(h.count(0, 0), 2);  // -1, -0.6
  EXPECT_EQ(h.count(0, 2), 1);  // 0.1
  EXPECT_EQ(h.count(0, 3), 1);  // 3 (outside: the edge bin)
  EXPECT_EQ(h.count(1, 0), 1);  // -2
  EXPECT_EQ(h.count(1, 2), 1);  // 0.2
  EXPECT_EQ(h.count(1, 3), 2);  // 0.9, 1
  EXPECT_EQ(h.min[0], -1.0f);
  EXPECT_EQ(h.max[0], 3.0f);
  const ObsHistograms r = ObsHistograms::from_json(h.to_json(), "test");
  EXPECT_EQ(r.counts, h.counts);
  EXPECT_EQ(r.min, h.min);
  EXPECT_EQ(r.max, h.max);
  nlohmann::json bad = h.to_json();
  bad["counts"][1][0] = 7;
  try {
    ObsHistograms::from_json(bad, "bad.json");
    FAIL() << "a damaged file was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: counts[1] sums to"), std::string::npos)
        << e.what();
  }
}

TEST(HistogramSampler, DrawsWithinTheRecordedSupportAndIsReproducible) {
  const EnvConfig cfg = striker_env();
  const ObsHistograms h = random_play_histograms(cfg, 300);
  HistogramSampler a(h, 42), b(h, 42), c(h, 43);
  std::vector<float> da, dc;
  for (int k = 0; k < 2000; ++k)
    for (int d = 0; d < h.dims; ++d) {
      const float v = a.draw(d);
      EXPECT_EQ(v, b.draw(d));
      dc.push_back(c.draw(d));
      da.push_back(v);
      ASSERT_GE(v, h.min[size_t(d)]) << "dim " << d;
      ASSERT_LE(v, h.max[size_t(d)]) << "dim " << d;
      ASSERT_GT(h.count(d, h.bin_of(v)), 0) << "dim " << d << " drew " << v << " from an empty bin";
    }
  EXPECT_NE(da, dc);  // another seed, other draws
  // frequencies follow the counts: a histogram with 1/4 of its rows at -0.5, 3/4 at 0.5
  ObsHistograms two(1, 8);
  std::vector<float> v(400, 0.55f);
  std::fill(v.begin(), v.begin() + 100, -0.45f);
  two.add(v.data(), 400);
  HistogramSampler s(two, 7);
  int low = 0;
  for (int k = 0; k < 4000; ++k) {
    const float x = s.draw(0);
    // the occupied bins ([-0.5, -0.25) and [0.5, 0.75)) within the support [-0.45, 0.55]
    ASSERT_TRUE((x >= -0.45f && x < -0.25f) || (x >= 0.5f && x <= 0.55f)) << x;
    low += x < 0;
  }
  EXPECT_NEAR(low / 4000.0, 0.25, 0.03);
}

TEST(ObsHistograms, RecordingInTrainingLeavesItUnchangedAndSurvivesResume) {
  TrainConfig c = train_preset("paper");
  c.num_envs = 2;
  c.n_steps_per_env = 128;
  c.minibatch_size = 128;
  c.n_epochs = 2;
  c.actor_layers = c.critic_layers = {16};
  c.seed = 3;
  c.threads = 1;
  c.samples = 3 * 256;
  TrainConfig rec = c;
  rec.record_obs_histograms = true;
  Trainer plain(c, std::nullopt), recorded(rec, std::nullopt);
  EXPECT_EQ(plain.obs_histograms(), nullptr);
  ASSERT_NE(recorded.obs_histograms(), nullptr);
  EXPECT_EQ(recorded.obs_histograms()->rows, 2);  // the first observations
  plain.train_rollout();
  recorded.train_rollout();
  EXPECT_EQ(recorded.obs_histograms()->rows, 2 + 256);
  EXPECT_EQ(plain.agent().net.params, recorded.agent().net.params);
  EXPECT_EQ(plain.save_state().find("obs_histograms"), std::string::npos);
  // resume from a checkpoint after rollout 1: the histograms continue where they were
  Trainer resumed(rec, std::nullopt, recorded.checkpoint());
  recorded.train_rollout();
  resumed.train_rollout();
  EXPECT_EQ(resumed.obs_histograms()->counts, recorded.obs_histograms()->counts);
  EXPECT_EQ(resumed.obs_histograms()->rows, 2 + 512);
  EXPECT_EQ(resumed.agent().net.params, recorded.agent().net.params);
  // a checkpoint of a run without histograms cannot be resumed with them
  try {
    Trainer bad(rec, std::nullopt, plain.checkpoint());
    FAIL() << "resumed without histograms";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("record_obs_histograms"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace foos
