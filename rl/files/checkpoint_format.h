// What the agent and the league checkpoint files share, internal to their readers and writers
// (rl/files/checkpoint_io.cpp, rl/files/league_checkpoint_io.cpp): the container checks every
// load starts with (size, file identifier, FlatBuffers verifier, checksum, schema version, in
// that order; docs/checkpoints.md), the wording of a failed check, and copies out of a
// verified buffer.
#pragma once

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "rl/files/checkpoint_io.h"
#include "schemas/common_generated.h"

namespace foos::checkpoint_format {

// FlatBuffers stores scalars little-endian; we copy float/double vectors with memcpy.
static_assert(std::endian::native == std::endian::little, "checkpoint_io assumes little-endian");

// The verifier asserts (in debug builds) that the buffer is below this size; we refuse first.
inline constexpr size_t kMaxFileSize = FLATBUFFERS_MAX_BUFFER_SIZE - 1;

// What a failed check says after the problem: where it came from and what to do.
enum class Side { load, save };
// Throws CheckpointError "SOURCE: WHAT; " followed by the fix for that side.
[[noreturn]] void fail(const std::string& source, const std::string& what, Side side);

// 64 lowercase hex digits as 32 bytes; false when `s` is anything else.
bool from_hex(const std::string& s, uint8_t out[32]);

// ---- Container checks -----------------------------------------------------------------

// Size, identifier, verifier: after this the buffer may be read through the generated API.
// `verify` is VerifyAgentCheckpointBuffer or VerifyLeagueCheckpointBuffer.
void check_container(const uint8_t* data, size_t size, const std::string& source,
                     CheckpointKind want, bool (*verify)(flatbuffers::Verifier&));
// The checksum stored in a verified root table against the file's contents.
void check_checksum(const uint8_t* data, size_t size, const fb::Sha256* stored,
                    const std::string& source);
// A verified root table's schema version: written by foos, and not by a newer one.
void check_version(uint32_t version, const std::string& source, uint32_t max_version);

// A buffer aligned for the generated accessors (they read doubles in place); copies only
// when the caller's pointer is not 8-aligned.
struct Aligned {
  std::vector<uint64_t> storage;
  const uint8_t* data;
  Aligned(const uint8_t* p, size_t n) : data(p) {
    if (reinterpret_cast<uintptr_t>(p) % alignof(uint64_t) != 0) {
      storage.resize((n + 7) / 8);
      if (n) std::memcpy(storage.data(), p, n);
      data = reinterpret_cast<const uint8_t*>(storage.data());
    }
  }
};

template <typename T>
std::vector<T> copy_vec(const flatbuffers::Vector<T>* v) {
  std::vector<T> out;
  if (!v) return out;
  out.resize(v->size());
  if (!out.empty()) std::memcpy(out.data(), v->Data(), out.size() * sizeof(T));
  return out;
}

inline std::string copy_str(const flatbuffers::String* s) {
  return s ? s->str() : std::string();
}

// ---- Shared struct checks -------------------------------------------------------------

template <typename T>
void check_finite(const std::vector<T>& v, const std::string& what, const std::string& source,
                  Side side) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      fail(source, fmt::format("{} has a non-finite value ({}) at index {}", what, v[i], i), side);
}

// Empty, or valid JSON.
void check_json(const std::string& text, const std::string& what, const std::string& source,
                Side side);

// The bytes of a finished buffer, sealed with their checksum (detail::seal_checksum).
std::vector<uint8_t> finish(flatbuffers::FlatBufferBuilder& b);

}  // namespace foos::checkpoint_format
