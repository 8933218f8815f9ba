// Checkpoint files: agent checkpoints (schemas/checkpoint.fbs, identifier "FOSA") and league
// checkpoints (schemas/league.fbs, identifier "FOSL"). They are written through the atomic
// writer of rl/files/file_io.h; rl/files/checkpoint_rotation.h keeps a run's periodic ones. The
// layout is documented in docs/checkpoints.md.
//
// Loading never trusts the file: it checks the size, the file identifier, runs the
// FlatBuffers Verifier, compares the SHA-256 checksum, checks the schema version and then
// every vector's length against the declared shapes. Any failure throws CheckpointError
// whose message names the file, what is wrong and how to fix it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rl/files/checkpoint.h"
#include "rl/files/file_io.h"

namespace foos {

// A checkpoint file that cannot be read, written or used (missing, corrupted, foreign,
// from a newer foos, or not matching the environment it is loaded into): a FileError, whose
// message names the file, what is wrong and how to fix it.
using CheckpointError = FileError;

// Schema versions this build writes and reads (a file with a larger version is refused).
inline constexpr uint32_t kAgentCheckpointVersion = 1;
inline constexpr uint32_t kLeagueCheckpointVersion = 1;

// ---------------------------------------------------------------------------------------
// Agent checkpoints (the AgentCheckpoint struct is in rl/files/checkpoint.h)

// The file bytes of a checkpoint (a finished FlatBuffer with its checksum set). Throws
// CheckpointError when the struct is inconsistent (a tensor whose data does not match its
// shape, Adam moments that do not match the parameters, normaliser sizes that do not match
// obs_dim, non-finite values), so that nothing written can fail to load.
// `source` names the file being written in errors.
std::vector<uint8_t> serialize_agent_checkpoint(const AgentCheckpoint& ckpt,
                                                const std::string& source = "agent checkpoint");
// Parses file bytes; `source` names the file in error messages.
AgentCheckpoint parse_agent_checkpoint(const uint8_t* data, size_t size, const std::string& source);

void save_agent_checkpoint(const AgentCheckpoint& ckpt, const std::string& path);
AgentCheckpoint load_agent_checkpoint(const std::string& path);

// Throws CheckpointError naming `source` and the first mismatch unless the checkpoint was
// trained for `role` (skipped when empty) with exactly these observation channels, in this
// order, and this observation dimension.
void expect_observation_spec(const AgentCheckpoint& ckpt, const std::string& role,
                             const std::vector<std::string>& channels, int32_t obs_dim,
                             const std::string& source);
// Same for the action space ("multi_discrete" / "continuous") and nvec.
void expect_action_spec(const AgentCheckpoint& ckpt, const std::string& action_space,
                        const std::vector<int32_t>& action_nvec, const std::string& source);

// ---------------------------------------------------------------------------------------
// League checkpoints

// A reference to an agent checkpoint file.
struct LeagueMember {
  std::string path;    // relative to the folder of the league file, '/'-separated
  std::string sha256;  // SHA-256 of the agent checkpoint file, 64 lowercase hex digits
};

struct LeagueCheckpoint {
  int32_t iteration = 0;  // league iterations completed
  std::vector<LeagueMember> strikers, goalkeepers;
  // Round-robin evaluation: n_strikers x n_goalkeepers, row-major (row i = striker i,
  // column j = goalkeeper j); all three empty before the first evaluation.
  std::vector<double> striker_return, goal_rate, behind_striker_rate;
  int32_t episodes_per_pair = 0;  // m episodes behind each entry
  // Chosen opponents (empty or one per agent): index of the goalkeeper each striker trains
  // against, and of the striker each goalkeeper trains against.
  std::vector<int32_t> striker_opponents, goalkeeper_opponents;
  // What those indices range over: 0, the other side's members; more with the opponent
  // pool (the ensemble, the earlier iterations' agents, the scripted ones).
  int32_t striker_candidates = 0, goalkeeper_candidates = 0;
  std::vector<uint64_t> rng_state;
  std::string config_json;
};

std::vector<uint8_t> serialize_league_checkpoint(const LeagueCheckpoint& league);
LeagueCheckpoint parse_league_checkpoint(const uint8_t* data, size_t size,
                                         const std::string& source);
void save_league_checkpoint(const LeagueCheckpoint& league, const std::string& path);
LeagueCheckpoint load_league_checkpoint(const std::string& path);

// A member entry for the agent checkpoint at `agent_path` (an existing file), with its path
// made relative to the folder of `league_path` and its SHA-256 computed.
LeagueMember make_league_member(const std::string& league_path, const std::string& agent_path);
// The path of a member's file, resolved against the folder of `league_path`.
std::string league_member_path(const std::string& league_path, const LeagueMember& member);
// Loads a member's agent checkpoint after checking that the file's SHA-256 matches the one
// recorded in the league (CheckpointError naming both files otherwise).
AgentCheckpoint load_league_member(const std::string& league_path, const LeagueMember& member);

// ---------------------------------------------------------------------------------------
// Kinds

enum class CheckpointKind { agent, league, unknown };
// Which file this is, from its FlatBuffers file identifier (bytes 4..7) alone.
CheckpointKind detect_checkpoint_kind(const uint8_t* data, size_t size);

namespace detail {
// Sets the checksum field of a finished agent or league buffer (tests build deliberately
// inconsistent files with the generated API and seal them with this).
void seal_checksum(uint8_t* data, size_t size);
// parse_*_checkpoint without the checksum comparison, so that the fuzzer and tests reach the
// shape checks behind it with arbitrary bytes. Never use it to load files.
AgentCheckpoint parse_agent_checkpoint_unchecked(const uint8_t* data, size_t size,
                                                 const std::string& source);
LeagueCheckpoint parse_league_checkpoint_unchecked(const uint8_t* data, size_t size,
                                                   const std::string& source);
}  // namespace detail

}  // namespace foos
