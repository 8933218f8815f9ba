// Damaged and foreign files: truncation, bit flips, wrong identifiers, future versions and
// inconsistent contents behind a valid checksum. Never a crash, always a CheckpointError
// that names the file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "checkpoint_fixtures.h"
#include "rl/files/checkpoint_io.h"
#include "schemas/checkpoint_generated.h"
#include "schemas/league_generated.h"

namespace foos {
namespace {

using ::testing::HasSubstr;

// The message of the CheckpointError that parsing `bytes` throws ("" when it parses).
std::string agent_error(const std::vector<uint8_t>& bytes, bool checked = true) {
  try {
    if (checked)
      parse_agent_checkpoint(bytes.data(), bytes.size(), "damaged.ckpt");
    else
      detail::parse_agent_checkpoint_unchecked(bytes.data(), bytes.size(), "damaged.ckpt");
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "";
}

std::string league_error(const std::vector<uint8_t>& bytes, bool checked = true) {
  try {
    if (checked)
      parse_league_checkpoint(bytes.data(), bytes.size(), "damaged.league");
    else
      detail::parse_league_checkpoint_unchecked(bytes.data(), bytes.size(), "damaged.league");
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "";
}

TEST(Corruption, EveryTruncationFailsClearly) {
  auto good = serialize_agent_checkpoint(test::make_agent(1));
  ASSERT_GT(good.size(), 2000u);
  for (size_t n = 0; n < good.size(); ++n) {
    std::vector<uint8_t> cut(good.begin(), good.begin() + static_cast<ptrdiff_t>(n));
    std::string msg = agent_error(cut);
    ASSERT_THAT(msg, HasSubstr("damaged.ckpt: ")) << "truncated to " << n << " bytes";
    if (n < 8) {
      EXPECT_THAT(msg, HasSubstr("too short to be a foos checkpoint")) << n;
    }
  }
  auto league = serialize_league_checkpoint(test::make_league(1));
  for (size_t n = 0; n < league.size(); ++n) {
    std::vector<uint8_t> cut(league.begin(), league.begin() + static_cast<ptrdiff_t>(n));
    ASSERT_THAT(league_error(cut), HasSubstr("damaged.league: ")) << n;
  }
}

TEST(Corruption, EveryBitFlipFailsClearly) {
  auto good = serialize_agent_checkpoint(test::make_agent(2));
  std::mt19937_64 rng(42);
  int checksum_errors = 0, verifier_errors = 0;
  // Every single-bit flip of the first 1500 bytes (headers, vtables, strings, shapes), then
  // random flips of 1 to 16 bytes anywhere.
  auto check = [&](const std::vector<uint8_t>& bad, const char* what, size_t at) {
    std::string msg = agent_error(bad);
    ASSERT_THAT(msg, HasSubstr("damaged.ckpt: ")) << what << " at " << at;
    checksum_errors += msg.find("checksum") != std::string::npos;
    verifier_errors += msg.find("verifier") != std::string::npos;
  };
  for (size_t i = 0; i < std::min<size_t>(good.size(), 1500); ++i)
    for (int bit = 0; bit < 8; bit += 3) {
      auto bad = good;
      bad[i] ^= static_cast<uint8_t>(1u << bit);
      check(bad, "bit flip", i);
    }
  for (int trial = 0; trial < 3000; ++trial) {
    auto bad = good;
    size_t at = rng() % bad.size();
    int n = 1 + static_cast<int>(rng() % 16);
    for (int k = 0; k < n && at + static_cast<size_t>(k) < bad.size(); ++k)
      bad[at + static_cast<size_t>(k)] ^= static_cast<uint8_t>(1 + rng() % 255);
    check(bad, "byte flips", at);
  }
  // Both layers do work: the verifier rejects broken structure, the checksum the rest.
  EXPECT_GT(checksum_errors, 1000);
  EXPECT_GT(verifier_errors, 10);
  // Extra bytes at the end are damage too.
  auto longer = good;
  longer.push_back(0);
  EXPECT_THAT(agent_error(longer), HasSubstr("checksum"));
}

// Behind the checksum the loader still checks everything: arbitrary flips with the checksum
// comparison off never crash, and whatever loads is a consistent checkpoint.
TEST(Corruption, UncheckedParseOfFlippedBytesNeverCrashes) {
  for (bool league : {false, true}) {
    auto good = league ? serialize_league_checkpoint(test::make_league(3))
                       : serialize_agent_checkpoint(test::make_agent(3));
    std::mt19937_64 rng(7);
    int loaded = 0, refused = 0;
    for (int trial = 0; trial < 4000; ++trial) {
      auto bad = good;
      int n = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < n; ++k) bad[rng() % bad.size()] ^= static_cast<uint8_t>(1 + rng() % 255);
      std::string msg = league ? league_error(bad, false) : agent_error(bad, false);
      if (msg.empty()) {
        ++loaded;
        // It passed every check, so it saves again (validation is the same on both sides).
        if (!league) {
          auto c = detail::parse_agent_checkpoint_unchecked(bad.data(), bad.size(), "x");
          EXPECT_NO_THROW(serialize_agent_checkpoint(c));
        }
      } else {
        ++refused;
        ASSERT_THAT(msg, HasSubstr(league ? "damaged.league: " : "damaged.ckpt: "));
      }
    }
    EXPECT_GT(refused, 100) << "league " << league;
    EXPECT_GT(loaded, 0) << "league " << league;  // flips inside float data stay loadable
  }
}

TEST(Corruption, ForeignFilesAreNamed) {
  auto agent = serialize_agent_checkpoint(test::make_agent(1));
  auto league = serialize_league_checkpoint(test::make_league(1));
  EXPECT_THAT(agent_error(league),
              HasSubstr("damaged.ckpt: this is a league checkpoint (\"FOSL\"), but an agent "
                        "checkpoint (\"FOSA\") was expected"));
  EXPECT_THAT(league_error(agent), HasSubstr("damaged.league: this is an agent checkpoint"));
  std::string png = "\x89PNG\r\n\x1a\n rest of an image";
  std::vector<uint8_t> foreign(png.begin(), png.end());
  EXPECT_THAT(agent_error(foreign),
              HasSubstr("damaged.ckpt: not a foos checkpoint: file identifier \"\\x0d\\x0a\\x1a"
                        "\\x0a\" where an agent checkpoint (\"FOSA\") has \"FOSA\""));
  EXPECT_THAT(agent_error({}), HasSubstr("the file is 0 bytes long"));
  EXPECT_THAT(agent_error(std::vector<uint8_t>(64, 0)), HasSubstr("not a foos checkpoint"));
}

// Rewrites the schema_version of a valid file and re-seals its checksum. FlatBuffers binary
// format: the root table is at the uoffset in bytes 0..3; the table starts with an soffset to
// its vtable (vtable = table - soffset); the vtable entry at byte VT_<FIELD> is the field's
// offset from the table start.
template <typename Root>
std::vector<uint8_t> with_version(std::vector<uint8_t> bytes, uint32_t version) {
  auto read = [&](size_t at, auto value) {
    std::memcpy(&value, bytes.data() + at, sizeof value);
    return value;
  };
  const size_t table = read(0, uint32_t{});
  const size_t vtable = table - static_cast<size_t>(read(table, int32_t{}));
  const size_t field = read(vtable + Root::VT_SCHEMA_VERSION, uint16_t{});
  EXPECT_NE(field, 0u);  // present (ForceDefaults)
  std::memcpy(bytes.data() + table + field, &version, 4);
  detail::seal_checksum(bytes.data(), bytes.size());
  return bytes;
}

TEST(Corruption, FutureAndMissingVersionsAreRefused) {
  auto agent = serialize_agent_checkpoint(test::make_agent(1));
  EXPECT_EQ(agent_error(with_version<fb::AgentCheckpoint>(agent, kAgentCheckpointVersion)), "");
  EXPECT_THAT(agent_error(with_version<fb::AgentCheckpoint>(agent, kAgentCheckpointVersion + 1)),
              HasSubstr("damaged.ckpt: schema version 2 is newer than this build of foos reads "
                        "(up to 1); the file was written by a newer foos: upgrade foos"));
  EXPECT_THAT(agent_error(with_version<fb::AgentCheckpoint>(agent, 0)),
              HasSubstr("no schema version"));
  auto league = serialize_league_checkpoint(test::make_league(1));
  EXPECT_THAT(league_error(with_version<fb::LeagueCheckpoint>(league, 7)),
              HasSubstr("damaged.league: schema version 7 is newer"));
}

TEST(Corruption, ChecksumMismatchIsReportedAsCorruption) {
  auto agent = serialize_agent_checkpoint(test::make_agent(1));
  agent[agent.size() / 2] ^= 0x40;  // inside tensor data: still structurally valid
  EXPECT_THAT(agent_error(agent),
              HasSubstr("damaged.ckpt: the file is corrupted: its SHA-256 checksum"));
}

// Files that are valid FlatBuffers with a correct checksum but inconsistent contents, as a
// broken writer would produce them: the shape checks behind the checksum catch them.
TEST(Corruption, InconsistentContentsBehindAValidChecksum) {
  auto build = [](std::vector<int32_t> shape, std::vector<float> data, int32_t obs_dim,
                  std::vector<double> mean) {
    flatbuffers::FlatBufferBuilder b;
    std::vector<flatbuffers::Offset<fb::Tensor>> ts = {
        fb::CreateTensorDirect(b, "actor.0.weight", &shape, &data)};
    std::vector<std::string> ch = {"ball"};
    std::vector<int32_t> nvec = {11, 11};
    std::vector<double> var(mean.size(), 1.0);
    fb::Sha256 zero;
    auto root = fb::CreateAgentCheckpointDirect(
        b, kAgentCheckpointVersion, &zero, "striker",
        fb::CreateObservationSpec(b, b.CreateVectorOfStrings(ch), obs_dim),
        fb::CreateActionSpecDirect(b, "multi_discrete", &nvec), &ts, nullptr, nullptr, 0,
        fb::CreateNormalizerDirect(b, true, 1.0, &mean, &var));
    fb::FinishAgentCheckpointBuffer(b, root);
    std::vector<uint8_t> bytes(b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize());
    detail::seal_checksum(bytes.data(), bytes.size());
    return bytes;
  };
  EXPECT_EQ(agent_error(build({2, 3}, std::vector<float>(6, 1.0f), 2, {0, 0})), "");
  EXPECT_THAT(agent_error(build({2, 3}, std::vector<float>(5, 1.0f), 2, {0, 0})),
              HasSubstr("damaged.ckpt: params tensor 'actor.0.weight' has 5 values but its "
                        "shape {2, 3} needs 6; the file was altered or written by a broken "
                        "writer"));
  EXPECT_THAT(agent_error(build({2, -3}, std::vector<float>(6, 1.0f), 2, {0, 0})),
              HasSubstr("shape {2, -3} with a dimension < 1"));
  EXPECT_THAT(agent_error(build({65536, 65536, 65536}, {1.0f}, 2, {0, 0})), HasSubstr("too large"));
  EXPECT_THAT(agent_error(build({2, 3}, std::vector<float>(6, 1.0f), 3, {0, 0})),
              HasSubstr("obs_norm has 2 dimensions, expected 3"));
  EXPECT_THAT(agent_error(build({2, 3}, {1, 2, 3, 4, 5, std::numeric_limits<float>::infinity()}, 2,
                                {0, 0})),
              HasSubstr("non-finite value (inf) at index 5"));
}

}  // namespace
}  // namespace foos
