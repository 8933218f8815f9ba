// League checkpoint files: validation, FlatBuffers conversion, loading and saving, and the
// members' references to agent checkpoint files. The container checks are shared with the
// agent checkpoints (rl/files/checkpoint_format.h). Format and integrity rules:
// docs/checkpoints.md.
#include "rl/files/checkpoint_io.h"

#include <fmt/format.h>

#include <cstdint>
#include <filesystem>
#include <system_error>
#include <utility>

#include "rl/files/checkpoint_format.h"
#include "schemas/league_generated.h"

namespace foos {

namespace fs = std::filesystem;

namespace {

using namespace checkpoint_format;

// ---- Struct validation ----------------------------------------------------------------

void validate(const LeagueCheckpoint& l, const std::string& source, Side side) {
  if (l.iteration < 0) fail(source, fmt::format("iteration = {} is negative", l.iteration), side);
  if (l.episodes_per_pair < 0)
    fail(source, fmt::format("episodes_per_pair = {} is negative", l.episodes_per_pair), side);
  if (l.strikers.empty() || l.goalkeepers.empty())
    fail(source,
         fmt::format("the league has {} strikers and {} goalkeepers, expected at least one each",
                     l.strikers.size(), l.goalkeepers.size()),
         side);
  for (const auto* list : {&l.strikers, &l.goalkeepers}) {
    for (const auto& m : *list) {
      uint8_t bytes[32];
      if (m.path.empty()) fail(source, "a league member has an empty path", side);
      if (m.path.front() == '/')
        fail(source, fmt::format("league member path '{}' is absolute, expected relative", m.path),
             side);
      if (!from_hex(m.sha256, bytes))
        fail(source,
             fmt::format("league member '{}' has sha256 '{}', expected 64 lowercase hex digits",
                         m.path, m.sha256),
             side);
    }
  }
  const size_t ns = l.strikers.size(), ng = l.goalkeepers.size();
  for (auto [v, name] :
       {std::pair{&l.striker_return, "striker_return"}, std::pair{&l.goal_rate, "goal_rate"},
        std::pair{&l.behind_striker_rate, "behind_striker_rate"}}) {
    if (!v->empty() && v->size() != ns * ng)
      fail(source,
           fmt::format("{} has {} entries, expected {} strikers x {} goalkeepers = {}", name,
                       v->size(), ns, ng, ns * ng),
           side);
    check_finite(*v, name, source, side);
  }
  for (auto [v, name] : {std::pair{&l.goal_rate, "goal_rate"},
                         std::pair{&l.behind_striker_rate, "behind_striker_rate"}})
    for (size_t i = 0; i < v->size(); ++i)
      if ((*v)[i] < 0 || (*v)[i] > 1)
        fail(source, fmt::format("{}[{}] = {} is not a rate in [0, 1]", name, i, (*v)[i]), side);
  auto check_opponents = [&](const std::vector<int32_t>& o, size_t n_self, size_t n_other,
                             const char* name) {
    // k + h per member (the league's strongest_opponents and history_opponents)
    if (n_self > 0 && o.size() % n_self != 0)
      fail(source,
           fmt::format("{} has {} entries, expected k per member of the {} (a multiple of {})",
                       name, o.size(), n_self, n_self),
           side);
    for (size_t i = 0; i < o.size(); ++i)
      if (o[i] < 0 || static_cast<size_t>(o[i]) >= n_other)
        fail(source, fmt::format("{}[{}] = {} is not an index in [0, {})", name, i, o[i], n_other),
             side);
  };
  for (auto [c, name] : {std::pair{l.striker_candidates, "striker_candidates"},
                         {l.goalkeeper_candidates, "goalkeeper_candidates"}})
    if (c < 0) fail(source, fmt::format("{} = {} is negative", name, c), side);
  if (l.striker_candidates > 0 && size_t(l.striker_candidates) < ng)
    fail(source,
         fmt::format("striker_candidates = {} is fewer than the {} goalkeepers",
                     l.striker_candidates, ng),
         side);
  if (l.goalkeeper_candidates > 0 && size_t(l.goalkeeper_candidates) < ns)
    fail(source,
         fmt::format("goalkeeper_candidates = {} is fewer than the {} strikers",
                     l.goalkeeper_candidates, ns),
         side);
  check_opponents(l.striker_opponents, ns,
                  l.striker_candidates > 0 ? size_t(l.striker_candidates) : ng,
                  "striker_opponents");
  check_opponents(l.goalkeeper_opponents, ng,
                  l.goalkeeper_candidates > 0 ? size_t(l.goalkeeper_candidates) : ns,
                  "goalkeeper_opponents");
  check_json(l.config_json, "config_json", source, side);
}

// ---- League: struct <-> FlatBuffer ----------------------------------------------------

std::vector<uint8_t> serialize_league(const LeagueCheckpoint& l, const std::string& source) {
  validate(l, source, Side::save);
  flatbuffers::FlatBufferBuilder b(4096);
  b.ForceDefaults(true);
  auto members = [&](const std::vector<LeagueMember>& ms) {
    std::vector<flatbuffers::Offset<fb::LeagueMember>> out;
    for (const auto& m : ms) {
      uint8_t bytes[32];
      from_hex(m.sha256, bytes);  // validated above
      fb::Sha256 h(flatbuffers::span<const uint8_t, 32>(bytes, 32));
      out.push_back(fb::CreateLeagueMemberDirect(b, m.path.c_str(), &h));
    }
    return b.CreateVector(out);
  };
  const int32_t ns = static_cast<int32_t>(l.strikers.size());
  const int32_t ng = static_cast<int32_t>(l.goalkeepers.size());
  auto matrix = [&](const std::vector<double>& v) {
    int32_t rows = v.empty() ? 0 : ns, cols = v.empty() ? 0 : ng;
    return fb::CreateMatrixDirect(b, rows, cols, &v);
  };
  auto strikers = members(l.strikers);
  auto goalkeepers = members(l.goalkeepers);
  auto ret = matrix(l.striker_return);
  auto goal = matrix(l.goal_rate);
  auto behind = matrix(l.behind_striker_rate);
  auto so = b.CreateVector(l.striker_opponents);
  auto go = b.CreateVector(l.goalkeeper_opponents);
  auto rng = b.CreateVector(l.rng_state);
  auto config = b.CreateString(l.config_json);
  fb::Sha256 zero;
  auto root = fb::CreateLeagueCheckpoint(
      b, kLeagueCheckpointVersion, &zero, l.iteration, strikers, goalkeepers, ret, goal, behind,
      l.episodes_per_pair, so, go, rng, config, l.striker_candidates, l.goalkeeper_candidates);
  fb::FinishLeagueCheckpointBuffer(b, root);
  return finish(b);
}

LeagueCheckpoint parse_league(const uint8_t* raw, size_t size, const std::string& source,
                              bool check_sum) {
  if (!raw) size = 0;
  static constexpr uint8_t kEmpty[8] = {};
  Aligned a(raw ? raw : kEmpty, size);
  check_container(a.data, size, source, CheckpointKind::league,
                  [](flatbuffers::Verifier& v) { return fb::VerifyLeagueCheckpointBuffer(v); });
  const auto* r = fb::GetLeagueCheckpoint(a.data);
  if (check_sum) check_checksum(a.data, size, r->checksum(), source);
  check_version(r->schema_version(), source, kLeagueCheckpointVersion);
  LeagueCheckpoint l;
  l.iteration = r->iteration();
  auto members = [](const flatbuffers::Vector<flatbuffers::Offset<fb::LeagueMember>>* v) {
    std::vector<LeagueMember> out;
    for (const auto* m : *v)
      out.push_back({m->path()->str(), hex_string(m->sha256()->bytes()->Data(), 32)});
    return out;
  };
  l.strikers = members(r->strikers());
  l.goalkeepers = members(r->goalkeepers());
  const size_t ns = l.strikers.size(), ng = l.goalkeepers.size();
  auto matrix = [&](const fb::Matrix* m, const char* name) {
    std::vector<double> v;
    if (!m) return v;
    v = copy_vec(m->data());
    bool shape_ok =
        v.empty() ? (m->rows() == 0 && m->cols() == 0)
                  : (m->rows() >= 0 && m->cols() >= 0 && static_cast<size_t>(m->rows()) == ns &&
                     static_cast<size_t>(m->cols()) == ng);
    if (!shape_ok)
      fail(source,
           fmt::format("{} is a {} x {} matrix with {} entries, expected {} strikers x {} "
                       "goalkeepers",
                       name, m->rows(), m->cols(), v.size(), ns, ng),
           Side::load);
    return v;
  };
  l.striker_return = matrix(r->striker_return(), "striker_return");
  l.goal_rate = matrix(r->goal_rate(), "goal_rate");
  l.behind_striker_rate = matrix(r->behind_striker_rate(), "behind_striker_rate");
  l.episodes_per_pair = r->episodes_per_pair();
  l.striker_opponents = copy_vec(r->striker_opponents());
  l.goalkeeper_opponents = copy_vec(r->goalkeeper_opponents());
  l.striker_candidates = r->striker_candidates();
  l.goalkeeper_candidates = r->goalkeeper_candidates();
  l.rng_state = copy_vec(r->rng_state());
  l.config_json = copy_str(r->config_json());
  validate(l, source, Side::load);
  return l;
}

fs::path folder_of(const std::string& path) {
  fs::path dir = fs::path(path).parent_path();
  return dir.empty() ? fs::path(".") : dir;
}

}  // namespace

// ---- League ---------------------------------------------------------------------------

std::vector<uint8_t> serialize_league_checkpoint(const LeagueCheckpoint& league) {
  return serialize_league(league, "league checkpoint");
}

LeagueCheckpoint parse_league_checkpoint(const uint8_t* data, size_t size,
                                         const std::string& source) {
  return parse_league(data, size, source, true);
}

void save_league_checkpoint(const LeagueCheckpoint& league, const std::string& path) {
  auto bytes = serialize_league(league, path);
  write_file_atomic(path, bytes.data(), bytes.size());
}

LeagueCheckpoint load_league_checkpoint(const std::string& path) {
  auto bytes = read_file_bytes(path);
  return parse_league(bytes.data(), bytes.size(), path, true);
}

LeagueMember make_league_member(const std::string& league_path, const std::string& agent_path) {
  std::error_code ec;
  fs::path base = fs::absolute(folder_of(league_path), ec);
  fs::path agent = fs::absolute(agent_path, ec);
  if (ec)
    throw CheckpointError(fmt::format("{}: cannot resolve the path: {}", agent_path, ec.message()));
  fs::path rel = agent.lexically_normal().lexically_relative(base.lexically_normal());
  if (rel.empty())
    throw CheckpointError(fmt::format("{}: cannot be expressed relative to the folder of {}",
                                      agent_path, league_path));
  return {rel.generic_string(), sha256_file_hex(agent_path)};
}

std::string league_member_path(const std::string& league_path, const LeagueMember& member) {
  return (folder_of(league_path) / fs::path(member.path)).string();
}

AgentCheckpoint load_league_member(const std::string& league_path, const LeagueMember& member) {
  const std::string path = league_member_path(league_path, member);
  auto bytes = read_file_bytes(path);
  std::string got = sha256_hex(bytes.data(), bytes.size());
  if (got != member.sha256)
    throw CheckpointError(fmt::format(
        "{}: league member {} has SHA-256 {} but the league recorded {}: the agent file was "
        "replaced or modified after the league was saved; restore it or re-save the league",
        league_path, path, got, member.sha256));
  return parse_agent_checkpoint(bytes.data(), bytes.size(), path);
}

// ---- detail ---------------------------------------------------------------------------

namespace detail {

LeagueCheckpoint parse_league_checkpoint_unchecked(const uint8_t* data, size_t size,
                                                   const std::string& source) {
  return parse_league(data, size, source, false);
}

}  // namespace detail

}  // namespace foos
