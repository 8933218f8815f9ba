// Round trip of every field of agent and league checkpoints, bit for bit; save-side checks;
// observation/action spec checks; rotation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "checkpoint_fixtures.h"
#include "rl/files/checkpoint_io.h"
#include "rl/files/checkpoint_rotation.h"
#include "schemas/checkpoint_generated.h"

namespace foos {
namespace {

using test::expect_same;
using test::make_agent;
using test::make_league;
using test::ScratchDir;
using ::testing::HasSubstr;

// If this fails a field was added to AgentCheckpoint (rl/files/checkpoint.h): add it to
// schemas/checkpoint.fbs, rl/files/checkpoint_io.cpp, make_agent and expect_same, then update the
// size (the value is for libstdc++ on 64-bit targets).
#if defined(__GLIBCXX__) && __SIZEOF_POINTER__ == 8
static_assert(sizeof(AgentCheckpoint) == 504, "AgentCheckpoint changed: update checkpoint_io");
#endif

TEST(AgentCheckpointIo, RoundTripKeepsEveryFieldBitForBit) {
  const ScratchDir scratch("roundtrip");
  const std::string dir = scratch.path();
  for (uint64_t seed : {1u, 2u, 3u, 40u}) {
    AgentCheckpoint c = make_agent(seed, 16);
    const std::string path = dir + "/agent.ckpt";
    save_agent_checkpoint(c, path);
    expect_same(c, load_agent_checkpoint(path));
    auto bytes = serialize_agent_checkpoint(c);
    expect_same(c, parse_agent_checkpoint(bytes.data(), bytes.size(), "memory"));
  }
}

TEST(AgentCheckpointIo, SerialisationIsDeterministicAndStoresEachField) {
  AgentCheckpoint c = make_agent(5);
  auto a = serialize_agent_checkpoint(c);
  EXPECT_EQ(a, serialize_agent_checkpoint(c));
  // Changing any one field changes the bytes (nothing is silently dropped).
  std::vector<std::function<void(AgentCheckpoint&)>> edits = {
      [](AgentCheckpoint& x) { x.role = x.role == "striker" ? "goalkeeper" : "striker"; },
      [](AgentCheckpoint& x) { x.channels[0] = "ball_pos"; },
      [](AgentCheckpoint& x) {
        x.action_nvec = {5, 5};
      },
      [](AgentCheckpoint& x) { x.params[3].data[2] = x.params[3].data[2] == 7.0f ? 8.0f : 7.0f; },
      [](AgentCheckpoint& x) { x.adam_m[0].data[0] = 1.5f; },
      [](AgentCheckpoint& x) { x.adam_v[1].data[0] = 2.5f; },
      [](AgentCheckpoint& x) { x.adam_step += 1; },
      [](AgentCheckpoint& x) { x.obs_norm.count += 1; },
      [](AgentCheckpoint& x) { x.obs_norm.enabled = false; },
      [](AgentCheckpoint& x) { x.ret_norm.var[0] = 4; },
      [](AgentCheckpoint& x) { x.ret_running[15] = 0.5; },
      [](AgentCheckpoint& x) { x.rng_state[2] = 1; },
      [](AgentCheckpoint& x) { x.samples -= 1; },
      [](AgentCheckpoint& x) { x.rollouts += 1; },
      [](AgentCheckpoint& x) { x.updates += 1; },
      [](AgentCheckpoint& x) { x.wall_s += 1; },
      [](AgentCheckpoint& x) { x.train_config_json = "{}"; },
      [](AgentCheckpoint& x) { x.table_config_json = "[]"; },
      [](AgentCheckpoint& x) { x.trainer_state_json = "{}"; },
  };
  for (size_t i = 0; i < edits.size(); ++i) {
    AgentCheckpoint d = c;
    edits[i](d);
    EXPECT_NE(a, serialize_agent_checkpoint(d)) << "edit " << i;
  }
}

TEST(AgentCheckpointIo, MinimalDeployCheckpointRoundTrips) {
  // No optimiser state, normalisers off, no RNG, continuous actions with log_std.
  AgentCheckpoint c;
  c.role = "striker";
  c.channels = {"ball"};
  c.obs_dim = 2;
  c.action_space = "continuous";
  c.action_nvec = {2};
  c.params = {{"actor.0.weight", {2, 2}, {1, 2, 3, 4}}, {"log_std", {2}, {0, -0.5f}}};
  auto bytes = serialize_agent_checkpoint(c);
  expect_same(c, parse_agent_checkpoint(bytes.data(), bytes.size(), "memory"));
}

TEST(AgentCheckpointIo, FileStartsWithIdentifierAndVersion) {
  auto bytes = serialize_agent_checkpoint(make_agent(1));
  ASSERT_GE(bytes.size(), 8u);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(bytes.data()) + 4, 4), "FOSA");
  EXPECT_EQ(detect_checkpoint_kind(bytes.data(), bytes.size()), CheckpointKind::agent);
  EXPECT_EQ(fb::GetAgentCheckpoint(bytes.data())->schema_version(), kAgentCheckpointVersion);
}

TEST(AgentCheckpointIo, SaveRefusesInconsistentStructs) {
  auto expect_refused = [](AgentCheckpoint c, const std::string& fragment) {
    try {
      serialize_agent_checkpoint(c);
      ADD_FAILURE() << "accepted; expected an error containing: " << fragment;
    } catch (const CheckpointError& e) {
      EXPECT_THAT(e.what(), HasSubstr(fragment));
    }
  };
  AgentCheckpoint c = make_agent(1);
  {
    AgentCheckpoint d = c;
    d.params[0].data.pop_back();
    expect_refused(d, "tensor 'actor.0.weight' has 47 values but its shape {8, 6} needs 48");
  }
  {
    AgentCheckpoint d = c;
    d.params[2].data[3] = std::numeric_limits<float>::quiet_NaN();
    expect_refused(d, "params tensor 'actor.1.weight' has a non-finite value (nan) at index 3");
  }
  {
    AgentCheckpoint d = c;
    d.adam_m[1].shape = {9};
    d.adam_m[1].data.resize(9);
    expect_refused(d, "adam_m tensor 1 is 'actor.0.bias' {9} but params tensor 1 is");
  }
  {
    AgentCheckpoint d = c;
    d.obs_norm.mean.pop_back();
    expect_refused(d, "obs_norm has 5 means but 6 variances");
  }
  {
    AgentCheckpoint d = c;
    d.obs_norm.mean.pop_back();
    d.obs_norm.var.pop_back();
    expect_refused(d, "obs_norm has 5 dimensions, expected 6");
  }
  {
    AgentCheckpoint d = c;
    d.role = "midfield";
    expect_refused(d, "role is 'midfield'");
  }
  {
    AgentCheckpoint d = c;
    d.train_config_json = "{not json";
    expect_refused(d, "train_config_json is not valid JSON");
  }
  {
    AgentCheckpoint d = c;
    d.params[1].name = d.params[0].name;
    expect_refused(d, "two tensors named 'actor.0.weight'");
  }
}

TEST(AgentCheckpointIo, ObservationSpecMismatchNamesFileAndDifference) {
  AgentCheckpoint c = make_agent(2);  // striker, [ball, own_rods, opponent_rods], dim 6
  EXPECT_NO_THROW(expect_observation_spec(c, "striker", c.channels, 6, "a.ckpt"));
  EXPECT_NO_THROW(expect_observation_spec(c, "", c.channels, 6, "a.ckpt"));
  try {
    expect_observation_spec(c, "striker", {"ball", "rods", "opponent_rods"}, 6, "runs/a.ckpt");
    ADD_FAILURE();
  } catch (const CheckpointError& e) {
    EXPECT_THAT(e.what(), HasSubstr("runs/a.ckpt: observation spec mismatch"));
    EXPECT_THAT(e.what(), HasSubstr("first difference at channel 1: 'own_rods' in the "
                                    "checkpoint, 'rods' here"));
  }
  try {
    expect_observation_spec(c, "striker", c.channels, 7, "runs/a.ckpt");
    ADD_FAILURE();
  } catch (const CheckpointError& e) {
    EXPECT_THAT(e.what(), HasSubstr("(obs_dim 6), the environment gives"));
    EXPECT_THAT(e.what(), HasSubstr("(obs_dim 7)"));
  }
  try {
    expect_observation_spec(c, "striker", {"ball", "own_rods"}, 6, "runs/a.ckpt");
    ADD_FAILURE();
  } catch (const CheckpointError& e) {
    EXPECT_THAT(e.what(), HasSubstr("the checkpoint has 3 channels, the environment 2"));
  }
  try {
    expect_observation_spec(c, "goalkeeper", c.channels, 6, "runs/a.ckpt");
    ADD_FAILURE();
  } catch (const CheckpointError& e) {
    EXPECT_THAT(e.what(), HasSubstr("runs/a.ckpt: role mismatch: the checkpoint is a striker, "
                                    "but it is loaded as the goalkeeper"));
  }
  EXPECT_NO_THROW(expect_action_spec(c, "multi_discrete", {11, 11}, "a.ckpt"));
  try {
    expect_action_spec(c, "multi_discrete", {5, 5}, "a.ckpt");
    ADD_FAILURE();
  } catch (const CheckpointError& e) {
    EXPECT_THAT(e.what(), HasSubstr("a.ckpt: action spec mismatch: the checkpoint acts in "
                                    "multi_discrete {11, 11}, the environment expects "
                                    "multi_discrete {5, 5}"));
  }
}

TEST(LeagueCheckpointIo, RoundTripKeepsEveryField) {
  const ScratchDir scratch("league_roundtrip");
  const std::string dir = scratch.path();
  for (uint64_t seed : {1u, 9u}) {
    LeagueCheckpoint l = make_league(seed);
    save_league_checkpoint(l, dir + "/league.league");
    expect_same(l, load_league_checkpoint(dir + "/league.league"));
  }
  // Before the first evaluation: no matrices, no opponents.
  LeagueCheckpoint l = make_league(3, 1, 2);
  l.striker_return.clear();
  l.goal_rate.clear();
  l.behind_striker_rate.clear();
  l.striker_opponents.clear();
  l.goalkeeper_opponents.clear();
  auto bytes = serialize_league_checkpoint(l);
  EXPECT_EQ(detect_checkpoint_kind(bytes.data(), bytes.size()), CheckpointKind::league);
  expect_same(l, parse_league_checkpoint(bytes.data(), bytes.size(), "memory"));
}

TEST(LeagueCheckpointIo, SaveRefusesInconsistentLeagues) {
  auto expect_refused = [](const LeagueCheckpoint& l, const std::string& fragment) {
    try {
      serialize_league_checkpoint(l);
      ADD_FAILURE() << "accepted; expected: " << fragment;
    } catch (const CheckpointError& e) {
      EXPECT_THAT(e.what(), HasSubstr(fragment));
    }
  };
  LeagueCheckpoint l = make_league(1);
  {
    auto d = l;
    d.goal_rate.pop_back();
    expect_refused(d, "goal_rate has 11 entries, expected 4 strikers x 3 goalkeepers = 12");
  }
  {
    auto d = l;
    d.striker_opponents[2] = 3;
    expect_refused(d, "striker_opponents[2] = 3 is not an index in [0, 3)");
  }
  {
    auto d = l;  // k opponents per member: a multiple of the 4 strikers
    d.striker_opponents.push_back(0);
    expect_refused(d, "striker_opponents has 5 entries, expected k per member of the 4");
    d.striker_opponents.insert(d.striker_opponents.end(), {1, 2, 0});  // k = 2
    serialize_league_checkpoint(d);
  }
  {
    auto d = l;
    d.behind_striker_rate[0] = 1.5;
    expect_refused(d, "behind_striker_rate[0] = 1.5 is not a rate in [0, 1]");
  }
  {
    auto d = l;
    d.strikers[0].sha256 = "abc";
    expect_refused(d, "expected 64 lowercase hex digits");
  }
}

TEST(LeagueCheckpointIo, MembersAreCheckedByContentHash) {
  const ScratchDir scratch("league_members");
  const std::string dir = scratch.path();
  std::filesystem::create_directories(dir + "/agents");
  const std::string league_path = dir + "/league.league";
  save_agent_checkpoint(make_agent(1), dir + "/agents/s0.ckpt");
  save_agent_checkpoint(make_agent(2), dir + "/agents/g0.ckpt");
  LeagueCheckpoint l = make_league(1, 1, 1);
  l.strikers = {make_league_member(league_path, dir + "/agents/s0.ckpt")};
  l.goalkeepers = {make_league_member(league_path, dir + "/agents/g0.ckpt")};
  EXPECT_EQ(l.strikers[0].path, "agents/s0.ckpt");
  EXPECT_EQ(l.strikers[0].sha256, sha256_file_hex(dir + "/agents/s0.ckpt"));
  save_league_checkpoint(l, league_path);
  LeagueCheckpoint back = load_league_checkpoint(league_path);
  expect_same(make_agent(1), load_league_member(league_path, back.strikers[0]));
  // Replace the goalkeeper's file: the league refuses it and names both files.
  save_agent_checkpoint(make_agent(3), dir + "/agents/g0.ckpt");
  try {
    load_league_member(league_path, back.goalkeepers[0]);
    ADD_FAILURE();
  } catch (const CheckpointError& e) {
    EXPECT_THAT(e.what(), HasSubstr(league_path + ": league member " + dir + "/agents/g0.ckpt"));
    EXPECT_THAT(e.what(), HasSubstr("the agent file was replaced or modified"));
  }
}

TEST(Sha256, MatchesFips180Vectors) {
  // FIPS 180-2 appendix B.1 and the empty message.
  EXPECT_EQ(sha256_hex("abc", 3),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("", 0), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(CheckpointRotation, KeepsNewestAndBest) {
  const ScratchDir scratch("rotation");
  const std::string dir = scratch.path() + "/run";
  {
    CheckpointRotation rot(dir, 2);
    const double scores[] = {1.0, 5.0, 2.0, 4.0, 3.0};
    for (int i = 0; i < 5; ++i) {
      AgentCheckpoint c = make_agent(static_cast<uint64_t>(i));
      c.rollouts = 10 * (i + 1);
      EXPECT_EQ(rot.save(c, scores[i]), dir + "/" + CheckpointRotation::file_name(c.rollouts));
    }
    EXPECT_EQ(rot.list(), (std::vector<std::string>{dir + "/ckpt-000000040.ckpt",
                                                    dir + "/ckpt-000000050.ckpt"}));
    EXPECT_EQ(*rot.latest(), dir + "/ckpt-000000050.ckpt");
    EXPECT_EQ(rot.best_score(), 5.0);
    EXPECT_EQ(load_agent_checkpoint(rot.best_path()).rollouts, 20);
  }
  // A new rotation on the same folder (a resume) knows the best score; leftovers of a killed
  // writer are removed.
  std::ofstream(dir + "/ckpt-000000060.ckpt.tmp.abc123") << "partial";
  CheckpointRotation rot(dir, 2);
  EXPECT_FALSE(std::filesystem::exists(dir + "/ckpt-000000060.ckpt.tmp.abc123"));
  EXPECT_EQ(rot.best_score(), 5.0);
  AgentCheckpoint c = make_agent(7);
  c.rollouts = 60;
  rot.save(c, 4.5);  // not better than 5
  EXPECT_EQ(load_agent_checkpoint(rot.best_path()).rollouts, 20);
  // Resuming from an earlier point writes a smaller number: it is kept, an older one goes.
  c.rollouts = 45;
  rot.save(c);
  EXPECT_EQ(rot.list(),
            (std::vector<std::string>{dir + "/ckpt-000000045.ckpt", dir + "/ckpt-000000060.ckpt"}));
  EXPECT_THROW(CheckpointRotation(dir, 0), CheckpointError);
}

TEST(WriteFileAtomic, ReplacesContentAndReportsMissingFolder) {
  const ScratchDir scratch("atomic");
  const std::string dir = scratch.path();
  const std::string path = dir + "/f.bin";
  write_file_atomic(path, "first", 5);
  write_file_atomic(path, "second!", 7);
  auto bytes = read_file_bytes(path);
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "second!");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir),
                          std::filesystem::directory_iterator()),
            1);  // no temporary file left
  try {
    write_file_atomic(dir + "/missing/f.bin", "x", 1);
    ADD_FAILURE();
  } catch (const CheckpointError& e) {
    EXPECT_THAT(e.what(), HasSubstr(dir + "/missing/f.bin: cannot create a temporary file"));
    EXPECT_THAT(e.what(), HasSubstr("No such file or directory"));
  }
  try {
    read_file_bytes(dir + "/nothing.ckpt");
    ADD_FAILURE();
  } catch (const CheckpointError& e) {
    EXPECT_THAT(e.what(), HasSubstr(dir + "/nothing.ckpt: cannot open: No such file"));
  }
  EXPECT_THROW(load_agent_checkpoint(dir), CheckpointError);  // a folder
}

}  // namespace
}  // namespace foos
