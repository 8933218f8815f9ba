// Agent checkpoint files (validation, FlatBuffers conversion, loading and saving), and the
// container checks and checksum that league checkpoint files share with them
// (rl/files/checkpoint_format.h; the league's own part is rl/files/league_checkpoint_io.cpp).
// Format and integrity rules: docs/checkpoints.md.
#include "rl/files/checkpoint_io.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>

#include "rl/files/checkpoint_format.h"
#include "schemas/checkpoint_generated.h"
#include "schemas/league_generated.h"

namespace foos {

// ---- Shared by both kinds (rl/files/checkpoint_format.h) --------------------------------

namespace checkpoint_format {

namespace {

std::string fix_for(Side side) {
  return side == Side::load
             ? "the file was altered or written by a broken writer; use another checkpoint "
               "(the rotation keeps the last few) or re-save it"
             : "this is a bug in the code that filled the checkpoint struct";
}

// The checksum of a file: SHA-256 of all its bytes with the 32 checksum bytes (at `offset`)
// read as zero.
std::array<uint8_t, 32> file_checksum(const uint8_t* data, size_t size, size_t offset) {
  static constexpr uint8_t kZero[32] = {};
  Sha256 d;
  d.update(data, offset);
  d.update(kZero, 32);
  d.update(data + offset + 32, size - offset - 32);
  return d.final();
}

const char* kind_name(CheckpointKind k) {
  switch (k) {
    case CheckpointKind::agent:
      return "an agent checkpoint (\"FOSA\")";
    case CheckpointKind::league:
      return "a league checkpoint (\"FOSL\")";
    default:
      return "unknown";
  }
}

// The identifier bytes as a readable, escaped string.
std::string shown_identifier(const uint8_t* data) {
  std::string s;
  for (int i = 4; i < 8; ++i) {
    uint8_t c = data[i];
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\')
      s += static_cast<char>(c);
    else
      s += fmt::format("\\x{:02x}", c);
  }
  return s;
}

}  // namespace

void fail(const std::string& source, const std::string& what, Side side) {
  throw CheckpointError(fmt::format("{}: {}; {}", source, what, fix_for(side)));
}

bool from_hex(const std::string& s, uint8_t out[32]) {
  if (s.size() != 64) return false;
  auto nibble = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
  };
  for (size_t i = 0; i < 32; ++i) {
    int hi = nibble(s[2 * i]), lo = nibble(s[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    out[i] = static_cast<uint8_t>(hi << 4 | lo);
  }
  return true;
}

void check_container(const uint8_t* data, size_t size, const std::string& source,
                     CheckpointKind want, bool (*verify)(flatbuffers::Verifier&)) {
  if (size < 8)
    throw CheckpointError(
        fmt::format("{}: the file is {} bytes long, too short to be a foos checkpoint (an empty or "
                    "truncated file); use another checkpoint (the rotation keeps the last few)",
                    source, size));
  if (size > kMaxFileSize)
    throw CheckpointError(fmt::format(
        "{}: the file is {} bytes long, larger than any FlatBuffers checkpoint can be (2 GiB); "
        "pass a foos checkpoint file",
        source, size));
  CheckpointKind got = detect_checkpoint_kind(data, size);
  if (got != want) {
    if (got != CheckpointKind::unknown)
      throw CheckpointError(fmt::format("{}: this is {}, but {} was expected; pass {}", source,
                                        kind_name(got), kind_name(want), kind_name(want)));
    throw CheckpointError(fmt::format(
        "{}: not a foos checkpoint: file identifier \"{}\" where {} has \"{}\" (a foreign "
        "file, or its first bytes are damaged); pass a file written by foos",
        source, shown_identifier(data), kind_name(want),
        want == CheckpointKind::agent ? "FOSA" : "FOSL"));
  }
  flatbuffers::Verifier::Options opts;  // depth 64, 1e6 tables, alignment checked
  flatbuffers::Verifier verifier(data, size, opts);
  if (!verify(verifier))
    throw CheckpointError(fmt::format(
        "{}: the file is corrupted or truncated: the FlatBuffers verifier rejected its {} "
        "bytes; use another checkpoint (the rotation keeps the last few)",
        source, size));
}

void check_checksum(const uint8_t* data, size_t size, const fb::Sha256* stored_sum,
                    const std::string& source) {
  const auto* stored = stored_sum->bytes();
  size_t offset = static_cast<size_t>(stored->Data() - data);
  auto computed = file_checksum(data, size, offset);
  if (std::memcmp(computed.data(), stored->Data(), 32) != 0)
    throw CheckpointError(fmt::format(
        "{}: the file is corrupted: its SHA-256 checksum {} does not match its contents {} "
        "(flipped bits or a partial copy); use another checkpoint (the rotation keeps the "
        "last few)",
        source, hex_string(stored->Data(), 32), hex_string(computed.data(), 32)));
}

void check_version(uint32_t v, const std::string& source, uint32_t max_version) {
  if (v == 0)
    throw CheckpointError(fmt::format(
        "{}: the file has no schema version (0), so it was not written by foos; pass a file "
        "written by foos",
        source));
  if (v > max_version)
    throw CheckpointError(fmt::format(
        "{}: schema version {} is newer than this build of foos reads (up to {}); the file "
        "was written by a newer foos: upgrade foos to read it",
        source, v, max_version));
}

void check_json(const std::string& text, const std::string& what, const std::string& source,
                Side side) {
  if (!text.empty() && !nlohmann::json::accept(text))
    fail(source, fmt::format("{} is not valid JSON", what), side);
}

std::vector<uint8_t> finish(flatbuffers::FlatBufferBuilder& b) {
  std::vector<uint8_t> bytes(b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize());
  detail::seal_checksum(bytes.data(), bytes.size());
  return bytes;
}

}  // namespace checkpoint_format

namespace {

using namespace checkpoint_format;

// ---- Agent: struct validation ---------------------------------------------------------

std::string shape_str(const std::vector<int32_t>& shape) {
  return fmt::format("{{{}}}", fmt::join(shape, ", "));
}

void check_tensor(const Tensor& t, const std::string& list, const std::string& source, Side side) {
  if (t.name.empty()) fail(source, fmt::format("a tensor in {} has an empty name", list), side);
  std::string what = fmt::format("{} tensor '{}'", list, t.name);
  if (t.shape.empty()) fail(source, fmt::format("{} has an empty shape", what), side);
  // Product in 64 bits, stopping once it exceeds what any file could hold.
  int64_t n = 1;
  for (int32_t d : t.shape) {
    if (d < 1)
      fail(source, fmt::format("{} has shape {} with a dimension < 1", what, shape_str(t.shape)),
           side);
    n *= d;
    if (n > static_cast<int64_t>(kMaxFileSize))
      fail(source, fmt::format("{} has shape {}, too large", what, shape_str(t.shape)), side);
  }
  if (static_cast<int64_t>(t.data.size()) != n)
    fail(source,
         fmt::format("{} has {} values but its shape {} needs {}", what, t.data.size(),
                     shape_str(t.shape), n),
         side);
  check_finite(t.data, what, source, side);
}

void check_moments(const std::vector<Tensor>& params, const std::vector<Tensor>& m,
                   const std::string& list, const std::string& source, Side side) {
  if (m.empty()) return;  // a deploy-only checkpoint carries no optimiser state
  if (m.size() != params.size())
    fail(source, fmt::format("{} has {} tensors but params has {}", list, m.size(), params.size()),
         side);
  for (size_t i = 0; i < m.size(); ++i) {
    check_tensor(m[i], list, source, side);
    if (m[i].name != params[i].name || m[i].shape != params[i].shape)
      fail(
          source,
          fmt::format("{} tensor {} is '{}' {} but params tensor {} is '{}' {}", list, i, m[i].name,
                      shape_str(m[i].shape), i, params[i].name, shape_str(params[i].shape)),
          side);
  }
}

void check_normalizer(const NormalizerStats& n, size_t dim, const std::string& what,
                      const std::string& source, Side side) {
  if (n.mean.size() != n.var.size())
    fail(source, fmt::format("{} has {} means but {} variances", what, n.mean.size(), n.var.size()),
         side);
  if ((n.enabled || !n.mean.empty()) && n.mean.size() != dim)
    fail(source, fmt::format("{} has {} dimensions, expected {}", what, n.mean.size(), dim), side);
  if (!std::isfinite(n.count) || n.count < 0)
    fail(source, fmt::format("{} has count {}, expected a finite value >= 0", what, n.count), side);
  check_finite(n.mean, what + " mean", source, side);
  check_finite(n.var, what + " var", source, side);
  for (size_t i = 0; i < n.var.size(); ++i)
    if (n.var[i] < 0)
      fail(source, fmt::format("{} var[{}] = {} is negative", what, i, n.var[i]), side);
}

void check_counter(int64_t v, const char* what, const std::string& source, Side side) {
  if (v < 0) fail(source, fmt::format("{} = {} is negative", what, v), side);
}

void validate(const AgentCheckpoint& c, const std::string& source, Side side) {
  if (c.role != "striker" && c.role != "goalkeeper")
    fail(source, fmt::format("role is '{}', expected 'striker' or 'goalkeeper'", c.role), side);
  if (c.channels.empty()) fail(source, "the observation spec has no channels", side);
  for (const auto& ch : c.channels)
    if (ch.empty()) fail(source, "the observation spec has an empty channel name", side);
  if (c.obs_dim < 1) fail(source, fmt::format("obs_dim is {}, expected >= 1", c.obs_dim), side);
  if (c.action_space == "multi_discrete") {
    if (c.action_nvec.empty()) fail(source, "multi_discrete action_nvec is empty", side);
    for (int32_t k : c.action_nvec)
      if (k < 1)
        fail(
            source,
            fmt::format("multi_discrete action_nvec {} has an entry < 1", shape_str(c.action_nvec)),
            side);
  } else if (c.action_space == "continuous") {
    if (c.action_nvec.size() != 1 || c.action_nvec[0] < 1)
      fail(source,
           fmt::format("continuous action_nvec is {}, expected {{dims}} with dims >= 1",
                       shape_str(c.action_nvec)),
           side);
  } else {
    fail(source,
         fmt::format("action_space is '{}', expected 'multi_discrete' or 'continuous'",
                     c.action_space),
         side);
  }
  if (c.params.empty()) fail(source, "params is empty", side);
  std::set<std::string> names;
  for (const auto& t : c.params) {
    check_tensor(t, "params", source, side);
    if (!names.insert(t.name).second)
      fail(source, fmt::format("params has two tensors named '{}'", t.name), side);
  }
  check_moments(c.params, c.adam_m, "adam_m", source, side);
  check_moments(c.params, c.adam_v, "adam_v", source, side);
  if (c.adam_m.empty() != c.adam_v.empty())
    fail(source,
         fmt::format("adam_m has {} tensors but adam_v has {}", c.adam_m.size(), c.adam_v.size()),
         side);
  for (const auto& t : c.adam_v)
    for (size_t i = 0; i < t.data.size(); ++i)
      if (t.data[i] < 0)
        fail(source, fmt::format("adam_v tensor '{}' is negative at index {}", t.name, i), side);
  check_counter(c.adam_step, "adam_step", source, side);
  check_normalizer(c.obs_norm, static_cast<size_t>(c.obs_dim), "obs_norm", source, side);
  check_normalizer(c.ret_norm, 1, "ret_norm", source, side);
  check_finite(c.ret_running, "ret_running", source, side);
  check_counter(c.samples, "samples", source, side);
  check_counter(c.rollouts, "rollouts", source, side);
  check_counter(c.updates, "updates", source, side);
  if (!std::isfinite(c.wall_s) || c.wall_s < 0)
    fail(source, fmt::format("wall_s = {} is not a finite value >= 0", c.wall_s), side);
  check_json(c.train_config_json, "train_config_json", source, side);
  check_json(c.table_config_json, "table_config_json", source, side);
}

// ---- Agent: struct <-> FlatBuffer -----------------------------------------------------

flatbuffers::Offset<flatbuffers::Vector<flatbuffers::Offset<fb::Tensor>>> build_tensors(
    flatbuffers::FlatBufferBuilder& b, const std::vector<Tensor>& ts) {
  std::vector<flatbuffers::Offset<fb::Tensor>> out;
  out.reserve(ts.size());
  for (const auto& t : ts)
    out.push_back(fb::CreateTensorDirect(b, t.name.c_str(), &t.shape, &t.data));
  return b.CreateVector(out);
}

flatbuffers::Offset<fb::Normalizer> build_normalizer(flatbuffers::FlatBufferBuilder& b,
                                                     const NormalizerStats& n) {
  return fb::CreateNormalizerDirect(b, n.enabled, n.count, &n.mean, &n.var);
}

size_t tensor_bytes(const std::vector<Tensor>& ts) {
  size_t n = 0;
  for (const auto& t : ts) n += t.data.size() * sizeof(float) + t.name.size() + 64;
  return n;
}

std::vector<uint8_t> serialize_agent(const AgentCheckpoint& c, const std::string& source) {
  validate(c, source, Side::save);
  size_t estimate = tensor_bytes(c.params) + tensor_bytes(c.adam_m) + tensor_bytes(c.adam_v) +
                    8 * (c.obs_norm.mean.size() * 2 + c.ret_running.size() + c.rng_state.size()) +
                    c.train_config_json.size() + c.table_config_json.size() +
                    c.trainer_state_json.size() + 4096;
  if (estimate > kMaxFileSize)
    throw CheckpointError(fmt::format(
        "{}: the checkpoint needs about {} bytes, more than a FlatBuffers file can hold (2 GiB)",
        source, estimate));
  flatbuffers::FlatBufferBuilder b(estimate);
  b.ForceDefaults(true);  // every scalar is stored, so `foos inspect` and readers see them all
  std::vector<flatbuffers::Offset<flatbuffers::String>> channels;
  for (const auto& ch : c.channels) channels.push_back(b.CreateString(ch));
  auto obs = fb::CreateObservationSpec(b, b.CreateVector(channels), c.obs_dim);
  auto act = fb::CreateActionSpecDirect(b, c.action_space.c_str(), &c.action_nvec);
  auto params = build_tensors(b, c.params);
  auto adam_m = build_tensors(b, c.adam_m);
  auto adam_v = build_tensors(b, c.adam_v);
  auto obs_norm = build_normalizer(b, c.obs_norm);
  auto ret_norm = build_normalizer(b, c.ret_norm);
  auto ret_running = b.CreateVector(c.ret_running);
  auto rng = b.CreateVector(c.rng_state);
  auto train = b.CreateString(c.train_config_json);
  auto table = b.CreateString(c.table_config_json);
  auto trainer_state = b.CreateString(c.trainer_state_json);
  auto role = b.CreateString(c.role);
  fb::Sha256 zero;  // sealed after Finish
  auto root = fb::CreateAgentCheckpoint(b, kAgentCheckpointVersion, &zero, role, obs, act, params,
                                        adam_m, adam_v, c.adam_step, obs_norm, ret_norm,
                                        ret_running, rng, c.samples, c.rollouts, c.updates,
                                        c.wall_s, train, table, trainer_state);
  fb::FinishAgentCheckpointBuffer(b, root);
  return finish(b);
}

std::vector<Tensor> read_tensors(const flatbuffers::Vector<flatbuffers::Offset<fb::Tensor>>* v) {
  std::vector<Tensor> out;
  if (!v) return out;
  out.reserve(v->size());
  for (const auto* t : *v)
    out.push_back({t->name()->str(), copy_vec(t->shape()), copy_vec(t->data())});
  return out;
}

NormalizerStats read_normalizer(const fb::Normalizer* n) {
  NormalizerStats s;
  if (!n) return s;
  s.enabled = n->enabled();
  s.count = n->count();
  s.mean = copy_vec(n->mean());
  s.var = copy_vec(n->var());
  return s;
}

AgentCheckpoint parse_agent(const uint8_t* raw, size_t size, const std::string& source,
                            bool check_sum) {
  if (!raw) size = 0;
  static constexpr uint8_t kEmpty[8] = {};
  Aligned a(raw ? raw : kEmpty, size);
  check_container(a.data, size, source, CheckpointKind::agent,
                  [](flatbuffers::Verifier& v) { return fb::VerifyAgentCheckpointBuffer(v); });
  const auto* r = fb::GetAgentCheckpoint(a.data);
  if (check_sum) check_checksum(a.data, size, r->checksum(), source);
  check_version(r->schema_version(), source, kAgentCheckpointVersion);
  AgentCheckpoint c;
  c.role = r->role()->str();
  for (const auto* ch : *r->observation()->channels()) c.channels.push_back(ch->str());
  c.obs_dim = r->observation()->dim();
  c.action_space = r->action()->space()->str();
  c.action_nvec = copy_vec(r->action()->nvec());
  c.params = read_tensors(r->params());
  c.adam_m = read_tensors(r->adam_m());
  c.adam_v = read_tensors(r->adam_v());
  c.adam_step = r->adam_step();
  c.obs_norm = read_normalizer(r->obs_norm());
  c.ret_norm = read_normalizer(r->ret_norm());
  c.ret_running = copy_vec(r->ret_running());
  c.rng_state = copy_vec(r->rng_state());
  c.samples = r->samples();
  c.rollouts = r->rollouts();
  c.updates = r->updates();
  c.wall_s = r->wall_s();
  c.train_config_json = copy_str(r->train_config_json());
  c.table_config_json = copy_str(r->table_config_json());
  c.trainer_state_json = copy_str(r->trainer_state_json());
  validate(c, source, Side::load);
  return c;
}

}  // namespace

// ---- Agent ----------------------------------------------------------------------------

std::vector<uint8_t> serialize_agent_checkpoint(const AgentCheckpoint& ckpt,
                                                const std::string& source) {
  return serialize_agent(ckpt, source);
}

AgentCheckpoint parse_agent_checkpoint(const uint8_t* data, size_t size,
                                       const std::string& source) {
  return parse_agent(data, size, source, true);
}

void save_agent_checkpoint(const AgentCheckpoint& ckpt, const std::string& path) {
  auto bytes = serialize_agent(ckpt, path);
  write_file_atomic(path, bytes.data(), bytes.size());
}

AgentCheckpoint load_agent_checkpoint(const std::string& path) {
  auto bytes = read_file_bytes(path);
  return parse_agent(bytes.data(), bytes.size(), path, true);
}

void expect_observation_spec(const AgentCheckpoint& ckpt, const std::string& role,
                             const std::vector<std::string>& channels, int32_t obs_dim,
                             const std::string& source) {
  if (!role.empty() && ckpt.role != role)
    throw CheckpointError(fmt::format(
        "{}: role mismatch: the checkpoint is a {}, but it is loaded as the {}; pass a {} "
        "checkpoint",
        source, ckpt.role, role, role));
  if (ckpt.channels == channels && ckpt.obs_dim == obs_dim) return;
  std::string diff;
  size_t n = std::min(ckpt.channels.size(), channels.size());
  size_t i = 0;
  while (i < n && ckpt.channels[i] == channels[i]) ++i;
  if (i < n)
    diff = fmt::format("first difference at channel {}: '{}' in the checkpoint, '{}' here", i,
                       ckpt.channels[i], channels[i]);
  else if (ckpt.channels.size() != channels.size())
    diff = fmt::format("the checkpoint has {} channels, the environment {}", ckpt.channels.size(),
                       channels.size());
  else
    diff = "same channels, different dimension (the channel layout changed)";
  throw CheckpointError(fmt::format(
      "{}: observation spec mismatch: the checkpoint was trained on [{}] (obs_dim {}), the "
      "environment gives [{}] (obs_dim {}); {}. Configure the environment with the "
      "checkpoint's observation channels, or use a checkpoint trained on these",
      source, fmt::join(ckpt.channels, ", "), ckpt.obs_dim, fmt::join(channels, ", "), obs_dim,
      diff));
}

void expect_action_spec(const AgentCheckpoint& ckpt, const std::string& action_space,
                        const std::vector<int32_t>& action_nvec, const std::string& source) {
  if (ckpt.action_space == action_space && ckpt.action_nvec == action_nvec) return;
  throw CheckpointError(fmt::format(
      "{}: action spec mismatch: the checkpoint acts in {} {}, the environment expects {} {}; "
      "configure the environment's action space as the checkpoint's, or use a checkpoint "
      "trained for this one",
      source, ckpt.action_space, shape_str(ckpt.action_nvec), action_space,
      shape_str(action_nvec)));
}

// ---- Kinds ----------------------------------------------------------------------------

CheckpointKind detect_checkpoint_kind(const uint8_t* data, size_t size) {
  if (!data || size < 8) return CheckpointKind::unknown;
  if (fb::AgentCheckpointBufferHasIdentifier(data)) return CheckpointKind::agent;
  if (fb::LeagueCheckpointBufferHasIdentifier(data)) return CheckpointKind::league;
  return CheckpointKind::unknown;
}

// ---- detail ---------------------------------------------------------------------------

namespace detail {

void seal_checksum(uint8_t* data, size_t size) {
  CheckpointKind kind = detect_checkpoint_kind(data, size);
  flatbuffers::Verifier verifier(data, std::min(size, kMaxFileSize));
  const fb::Sha256* field = nullptr;
  if (kind == CheckpointKind::agent && fb::VerifyAgentCheckpointBuffer(verifier))
    field = fb::GetAgentCheckpoint(data)->checksum();
  else if (kind == CheckpointKind::league && fb::VerifyLeagueCheckpointBuffer(verifier))
    field = fb::GetLeagueCheckpoint(data)->checksum();
  if (!field) throw CheckpointError("seal_checksum: not a valid agent or league buffer");
  size_t offset = static_cast<size_t>(field->bytes()->Data() - data);
  std::memset(data + offset, 0, 32);
  auto md = file_checksum(data, size, offset);
  std::memcpy(data + offset, md.data(), 32);
}

AgentCheckpoint parse_agent_checkpoint_unchecked(const uint8_t* data, size_t size,
                                                 const std::string& source) {
  return parse_agent(data, size, source, false);
}

}  // namespace detail

}  // namespace foos
