// Checkpoint files: agent checkpoints (schemas/checkpoint.fbs, identifier "FOSA") and league
// checkpoints (schemas/league.fbs, identifier "FOSL"), the atomic file writer every binary
// output of the project uses, and checkpoint rotation. The layout is documented in
// docs/checkpoints.md.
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

#include "rl/checkpoint.h"

namespace foos {

// A checkpoint file that cannot be read, written or used (missing, corrupted, foreign,
// from a newer foos, or not matching the environment it is loaded into).
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Schema versions this build writes and reads (a file with a larger version is refused).
inline constexpr uint32_t kAgentCheckpointVersion = 1;
inline constexpr uint32_t kLeagueCheckpointVersion = 1;

// ---------------------------------------------------------------------------------------
// Files

// Writes `size` bytes to `path` so that a crash or kill at any moment leaves either the old
// file or the new one, never a mix: write a temporary file in the same folder, fsync it,
// rename it over `path` (atomic on POSIX), fsync the folder so the rename itself is durable.
// Throws CheckpointError (naming the path and the system error) on failure; the temporary
// file is removed then. The folder must exist.
void write_file_atomic(const std::string& path, const void* data, size_t size);

// Reads a whole file. Throws CheckpointError naming the path when it cannot be read.
std::vector<uint8_t> read_file_bytes(const std::string& path);

// SHA-256 (FIPS 180-4, via OpenSSL libcrypto) as 32 raw bytes / 64 lowercase hex digits.
std::vector<uint8_t> sha256(const void* data, size_t size);
std::string sha256_hex(const void* data, size_t size);
std::string sha256_file_hex(const std::string& path);

// ---------------------------------------------------------------------------------------
// Agent checkpoints (the AgentCheckpoint struct is in rl/checkpoint.h)

// The file bytes of a checkpoint (a finished FlatBuffer with its checksum set). Throws
// CheckpointError when the struct is inconsistent (a tensor whose data does not match its
// shape, Adam moments that do not match the parameters, normaliser sizes that do not match
// obs_dim, non-finite values), so that nothing written can fail to load.
std::vector<uint8_t> serialize_agent_checkpoint(const AgentCheckpoint& ckpt);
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
// Kinds and rotation

enum class CheckpointKind { agent, league, unknown };
// Which file this is, from its FlatBuffers file identifier (bytes 4..7) alone.
CheckpointKind detect_checkpoint_kind(const uint8_t* data, size_t size);

// Periodic checkpoints of one training run in one folder: DIR/ckpt-<rollouts>.ckpt (rollouts
// zero-padded to 9 digits so names sort by age), keeping the newest `keep_last`, plus
// DIR/best.ckpt, a copy of the checkpoint with the highest score so far; the best score is
// kept in DIR/best.json so it survives a resume.
class CheckpointRotation {
 public:
  // Creates `dir` when missing, removes temporary files left by a killed writer (one
  // training run per folder) and the oldest periodic checkpoints beyond keep_last (a kill
  // between a save and its pruning leaves one extra).
  CheckpointRotation(std::string dir, int keep_last);

  // Saves the checkpoint, deletes the oldest ones beyond keep_last, and replaces best.ckpt
  // when `score` is given and is higher than every earlier score. Returns the path written.
  std::string save(const AgentCheckpoint& ckpt, std::optional<double> score = std::nullopt);

  // The periodic checkpoints in the folder, oldest first.
  std::vector<std::string> list() const;
  // The newest periodic checkpoint (what --resume DIR continues from), if any.
  std::optional<std::string> latest() const;
  std::string best_path() const;
  std::optional<double> best_score() const { return best_score_; }

  static std::string file_name(int64_t rollouts);  // "ckpt-000000123.ckpt"

 private:
  std::string dir_;
  int keep_last_;
  std::optional<double> best_score_;

  void prune(const std::string& keep);  // delete the oldest beyond keep_last_, never `keep`
};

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
