// Checkpoints with every field set to a distinct, awkward value (negative zero, subnormals,
// extreme counters), and a bitwise comparison of two checkpoints.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "rl/files/checkpoint.h"
#include "rl/files/checkpoint_io.h"

namespace foos::test {

// A finite float/double drawn from raw bit patterns, so that every exponent (subnormals
// included) and both zeros occur.
template <typename F, typename U>
F finite_from_bits(std::mt19937_64& rng) {
  for (;;) {
    U bits = static_cast<U>(rng());
    F f;
    std::memcpy(&f, &bits, sizeof f);
    if (std::isfinite(f)) return f;
  }
}

inline Tensor random_tensor(const std::string& name, std::vector<int32_t> shape,
                            std::mt19937_64& rng, bool non_negative = false) {
  Tensor t{name, std::move(shape), {}};
  size_t n = 1;
  for (int32_t d : t.shape) n *= static_cast<size_t>(d);
  t.data.resize(n);
  for (auto& x : t.data) {
    x = finite_from_bits<float, uint32_t>(rng);
    if (non_negative) x = std::fabs(x);
  }
  if (n > 2) {
    t.data[0] = -0.0f;
    t.data[1] = std::numeric_limits<float>::denorm_min();
  }
  return t;
}

// An agent checkpoint whose contents depend on `seed`; `hidden` sets the network width.
inline AgentCheckpoint make_agent(uint64_t seed, int32_t hidden = 8, int32_t obs_dim = 6) {
  std::mt19937_64 rng(seed);
  AgentCheckpoint c;
  c.role = seed % 2 ? "goalkeeper" : "striker";
  c.channels = {"ball", "own_rods", "opponent_rods"};
  c.obs_dim = obs_dim;
  c.action_space = "multi_discrete";
  c.action_nvec = {11, 11};
  const std::vector<std::pair<std::string, std::vector<int32_t>>> layout = {
      {"actor.0.weight", {hidden, obs_dim}},  {"actor.0.bias", {hidden}},
      {"actor.1.weight", {hidden, hidden}},   {"actor.1.bias", {hidden}},
      {"actor.2.weight", {22, hidden}},       {"actor.2.bias", {22}},
      {"critic.0.weight", {hidden, obs_dim}}, {"critic.0.bias", {hidden}},
      {"critic.2.weight", {1, hidden}},       {"critic.2.bias", {1}}};
  for (const auto& [name, shape] : layout) {
    c.params.push_back(random_tensor(name, shape, rng));
    c.adam_m.push_back(random_tensor(name, shape, rng));
    c.adam_v.push_back(random_tensor(name, shape, rng, true));
  }
  c.adam_step = static_cast<int64_t>(seed * 1000 + 7);
  c.obs_norm.enabled = true;
  c.obs_norm.count = 1e-4 + static_cast<double>(seed) * 2048.0;
  for (int i = 0; i < obs_dim; ++i) {
    c.obs_norm.mean.push_back(finite_from_bits<double, uint64_t>(rng));
    c.obs_norm.var.push_back(std::fabs(finite_from_bits<double, uint64_t>(rng)));
  }
  c.ret_norm.enabled = true;
  c.ret_norm.count = 12345.678;
  c.ret_norm.mean = {-0.0};
  c.ret_norm.var = {std::numeric_limits<double>::denorm_min()};
  for (int i = 0; i < 16; ++i) c.ret_running.push_back(finite_from_bits<double, uint64_t>(rng));
  c.rng_state = {seed, ~uint64_t{0}, 0, 0x8000000000000000ull, rng()};
  c.samples = std::numeric_limits<int64_t>::max() - static_cast<int64_t>(seed);
  c.rollouts = static_cast<int64_t>(seed);
  c.updates = static_cast<int64_t>(seed) * 320 + 1;
  c.wall_s = 3600.25 + static_cast<double>(seed);
  c.train_config_json =
      R"({"ppo":{"learning_rate":0.0003,"n_steps":2048},"seed":)" + std::to_string(seed) + "}";
  c.table_config_json = R"({"table":{"length":1.2,"rods":["goalkeeper","striker"]}})";
  c.trainer_state_json = R"({"env":{"episode":[3,4]},"rollout":7})";
  return c;
}

template <typename T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

inline bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

inline void expect_same_tensors(const std::vector<Tensor>& a, const std::vector<Tensor>& b,
                                const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name) << what << " " << i;
    EXPECT_EQ(a[i].shape, b[i].shape) << what << " " << i;
    EXPECT_TRUE(same_bits(a[i].data, b[i].data)) << what << " " << a[i].name;
  }
}

inline void expect_same_normalizer(const NormalizerStats& a, const NormalizerStats& b,
                                   const char* what) {
  EXPECT_EQ(a.enabled, b.enabled) << what;
  EXPECT_TRUE(same_bits(a.count, b.count)) << what;
  EXPECT_TRUE(same_bits(a.mean, b.mean)) << what;
  EXPECT_TRUE(same_bits(a.var, b.var)) << what;
}

// Every field of AgentCheckpoint, floats and doubles compared bit for bit.
inline void expect_same(const AgentCheckpoint& a, const AgentCheckpoint& b) {
  EXPECT_EQ(a.role, b.role);
  EXPECT_EQ(a.channels, b.channels);
  EXPECT_EQ(a.obs_dim, b.obs_dim);
  EXPECT_EQ(a.action_space, b.action_space);
  EXPECT_EQ(a.action_nvec, b.action_nvec);
  expect_same_tensors(a.params, b.params, "params");
  expect_same_tensors(a.adam_m, b.adam_m, "adam_m");
  expect_same_tensors(a.adam_v, b.adam_v, "adam_v");
  EXPECT_EQ(a.adam_step, b.adam_step);
  expect_same_normalizer(a.obs_norm, b.obs_norm, "obs_norm");
  expect_same_normalizer(a.ret_norm, b.ret_norm, "ret_norm");
  EXPECT_TRUE(same_bits(a.ret_running, b.ret_running));
  EXPECT_EQ(a.rng_state, b.rng_state);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.rollouts, b.rollouts);
  EXPECT_EQ(a.updates, b.updates);
  EXPECT_TRUE(same_bits(a.wall_s, b.wall_s));
  EXPECT_EQ(a.train_config_json, b.train_config_json);
  EXPECT_EQ(a.table_config_json, b.table_config_json);
  EXPECT_EQ(a.trainer_state_json, b.trainer_state_json);
}

inline LeagueCheckpoint make_league(uint64_t seed, size_t ns = 4, size_t ng = 3) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  LeagueCheckpoint l;
  l.iteration = static_cast<int32_t>(seed % 100);
  for (size_t i = 0; i < ns; ++i)
    l.strikers.push_back(
        {"agents/striker-" + std::to_string(i) + ".ckpt", sha256_hex(&i, sizeof i)});
  for (size_t j = 0; j < ng; ++j)
    l.goalkeepers.push_back(
        {"agents/goalkeeper-" + std::to_string(j) + ".ckpt", sha256_hex(&j, 1)});
  for (size_t k = 0; k < ns * ng; ++k) {
    l.striker_return.push_back(finite_from_bits<double, uint64_t>(rng));
    l.goal_rate.push_back(unit(rng));
    l.behind_striker_rate.push_back(unit(rng));
  }
  l.episodes_per_pair = 100;
  for (size_t i = 0; i < ns; ++i) l.striker_opponents.push_back(static_cast<int32_t>(rng() % ng));
  for (size_t j = 0; j < ng; ++j)
    l.goalkeeper_opponents.push_back(static_cast<int32_t>(rng() % ns));
  l.rng_state = {rng(), rng(), seed};
  l.config_json = R"({"league":{"n":4,"iterations":3,"rollouts_per_iteration":1200}})";
  return l;
}

inline void expect_same(const LeagueCheckpoint& a, const LeagueCheckpoint& b) {
  EXPECT_EQ(a.iteration, b.iteration);
  ASSERT_EQ(a.strikers.size(), b.strikers.size());
  for (size_t i = 0; i < a.strikers.size(); ++i) {
    EXPECT_EQ(a.strikers[i].path, b.strikers[i].path);
    EXPECT_EQ(a.strikers[i].sha256, b.strikers[i].sha256);
  }
  ASSERT_EQ(a.goalkeepers.size(), b.goalkeepers.size());
  for (size_t i = 0; i < a.goalkeepers.size(); ++i) {
    EXPECT_EQ(a.goalkeepers[i].path, b.goalkeepers[i].path);
    EXPECT_EQ(a.goalkeepers[i].sha256, b.goalkeepers[i].sha256);
  }
  EXPECT_TRUE(same_bits(a.striker_return, b.striker_return));
  EXPECT_TRUE(same_bits(a.goal_rate, b.goal_rate));
  EXPECT_TRUE(same_bits(a.behind_striker_rate, b.behind_striker_rate));
  EXPECT_EQ(a.episodes_per_pair, b.episodes_per_pair);
  EXPECT_EQ(a.striker_opponents, b.striker_opponents);
  EXPECT_EQ(a.goalkeeper_opponents, b.goalkeeper_opponents);
  EXPECT_EQ(a.rng_state, b.rng_state);
  EXPECT_EQ(a.config_json, b.config_json);
}

// A fresh, empty folder for one test, removed when the test ends. A failed test's folder
// is kept, and its path printed, so that its files can be looked at.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : path_(::testing::TempDir() + "foos_io_" + name + "_" + std::to_string(::getpid())) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    if (::testing::Test::HasFailure()) {
      std::fprintf(stderr, "kept the failed test's folder %s\n", path_.c_str());
      return;
    }
    std::error_code ec;  // a destructor must not throw; a folder left behind is harmless
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace foos::test
