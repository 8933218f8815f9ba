// A child process saves over the same path again and again and is killed with SIGKILL at a
// random moment, many times: the file at the path is always complete and is exactly one of
// the versions that were written.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>
#include <thread>

#include "checkpoint_fixtures.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/checkpoint_rotation.h"

namespace foos {
namespace {

namespace fs = std::filesystem;

// Runs `body(i)` for i = 1, 2, ... in a child until it is killed after a random delay.
// Returns whether the child was still running (so was killed, not finished or crashed).
bool run_and_kill(const std::function<void(uint64_t)>& body, std::mt19937_64& rng,
                  int max_delay_us) {
  pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the test
    try {
      for (uint64_t i = 1;; ++i) body(i);
    } catch (...) {
      ::_exit(3);
    }
  }
  std::this_thread::sleep_for(
      std::chrono::microseconds(rng() % static_cast<uint64_t>(max_delay_us)));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

size_t count_temporaries(const std::string& dir) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    n += e.path().filename().string().find(".tmp.") != std::string::npos;
  return n;
}

// Version i of a raw file: 8 bytes of i, then a pattern of a size that depends on i.
std::vector<uint8_t> blob(uint64_t i) {
  std::vector<uint8_t> b(8 + (i * 7919) % 400000);
  std::memcpy(b.data(), &i, 8);
  for (size_t k = 8; k < b.size(); ++k) b[k] = static_cast<uint8_t>(k * 31 + i);
  return b;
}

TEST(KillDuringSave, WriteFileAtomicLeavesOldOrNewFile) {
  const test::ScratchDir scratch("kill_raw");
  const std::string dir = scratch.path();
  const std::string path = dir + "/data.bin";
  std::vector<std::vector<uint8_t>> versions;
  for (uint64_t i = 0; i < 64; ++i) versions.push_back(blob(i));
  write_file_atomic(path, versions[0].data(), versions[0].size());
  std::mt19937_64 rng(1);
  int killed = 0;
  for (int trial = 0; trial < 150; ++trial) {
    killed += run_and_kill(
        [&](uint64_t i) {
          const auto& v = versions[i % versions.size()];
          write_file_atomic(path, v.data(), v.size());
        },
        rng, 20000);
    auto got = read_file_bytes(path);
    ASSERT_GE(got.size(), 8u) << "trial " << trial;
    uint64_t i = 0;
    std::memcpy(&i, got.data(), 8);
    ASSERT_LT(i, versions.size()) << "trial " << trial;
    ASSERT_EQ(got, versions[i]) << "trial " << trial << ": a mix of versions";
  }
  EXPECT_EQ(killed, 150);
  // The kills did land inside writes: killed writers left temporary files behind.
  EXPECT_GT(count_temporaries(dir), 0u);
}

TEST(KillDuringSave, SaveAgentCheckpointAlwaysLoads) {
  const test::ScratchDir scratch("kill_agent");
  const std::string dir = scratch.path();
  const std::string path = dir + "/agent.ckpt";
  std::vector<AgentCheckpoint> versions;
  for (uint64_t i = 0; i < 8; ++i)
    versions.push_back(test::make_agent(i, 64 + 32 * static_cast<int32_t>(i)));
  save_agent_checkpoint(versions[0], path);
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 100; ++trial) {
    run_and_kill([&](uint64_t i) { save_agent_checkpoint(versions[i % versions.size()], path); },
                 rng, 20000);
    AgentCheckpoint got = load_agent_checkpoint(path);  // throws if damaged
    ASSERT_GE(got.rollouts, 0);
    ASSERT_LT(got.rollouts, static_cast<int64_t>(versions.size()));
    test::expect_same(versions[static_cast<size_t>(got.rollouts)], got);
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GT(count_temporaries(dir), 0u);
}

TEST(KillDuringSave, RotationFolderStaysUsable) {
  const test::ScratchDir scratch("kill_rotation");
  const std::string dir = scratch.path() + "/run";
  CheckpointRotation(dir, 3).save(test::make_agent(0, 48), 0.0);  // what the children replace
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 40; ++trial) {
    run_and_kill(
        [&](uint64_t i) {
          static CheckpointRotation rot(dir, 3);  // one per child
          AgentCheckpoint c = test::make_agent(i % 5, 48);
          c.rollouts = static_cast<int64_t>(trial * 100000 + i);
          rot.save(c, static_cast<double>(i % 7));
        },
        // every fourth child lives long enough (up to 0.2 s) for saves to land even on a
        // slow machine (sanitizers, loaded cores); the others die within a first save
        rng, trial % 4 == 0 ? 200000 : 20000);
    CheckpointRotation rot(dir, 3);  // cleans up after the killed writer
    EXPECT_EQ(count_temporaries(dir), 0u);
    EXPECT_LE(rot.list().size(), 3u);
    auto latest = rot.latest();
    ASSERT_TRUE(latest.has_value()) << "trial " << trial;
    EXPECT_NO_THROW(load_agent_checkpoint(*latest));
    EXPECT_NO_THROW(load_agent_checkpoint(rot.best_path()));
  }
  // The children did save: the newest checkpoint is a child's (rollouts >= 100000 * trial).
  EXPECT_GT(load_agent_checkpoint(*CheckpointRotation(dir, 3).latest()).rollouts, 0);
}

}  // namespace
}  // namespace foos
