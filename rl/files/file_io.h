// File I/O every output of the project shares: the atomic writer (checkpoints, replays,
// reports, run files), whole-file reads and SHA-256.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

struct evp_md_ctx_st;

namespace foos {

// A file that cannot be read or written; the message names the path, the system error and
// the fix. (CheckpointError, rl/files/checkpoint_io.h, is the same type: every checkpoint problem
// is one of its file.)
class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writes `size` bytes to `path` so that a crash or kill at any moment leaves either the old
// file or the new one, never a mix: write a temporary file in the same folder, fsync it,
// rename it over `path` (atomic on POSIX), fsync the folder so the rename itself is durable.
// Throws FileError (naming the path and the system error) on failure; the temporary file is
// removed then. The folder must exist.
void write_file_atomic(const std::string& path, const void* data, size_t size);
// The same for text.
inline void write_text_atomic(const std::string& path, const std::string& text) {
  write_file_atomic(path, text.data(), text.size());
}

// Reads a whole regular file (at most 2 GiB, the FlatBuffers limit). Throws FileError naming
// the path when it cannot be read.
std::vector<uint8_t> read_file_bytes(const std::string& path);

// SHA-256 (FIPS 180-4, via OpenSSL libcrypto), incrementally.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* data, size_t size);
  std::array<uint8_t, 32> final();

 private:
  evp_md_ctx_st* ctx_;
};

// SHA-256 as 32 raw bytes / 64 lowercase hex digits.
std::vector<uint8_t> sha256(const void* data, size_t size);
std::string sha256_hex(const void* data, size_t size);
std::string sha256_file_hex(const std::string& path);
// Lowercase hex digits of n bytes.
std::string hex_string(const uint8_t* data, size_t n);

}  // namespace foos
