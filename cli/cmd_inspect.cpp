// foos inspect FILE [--json]: a readable summary of an agent checkpoint (.ckpt) or a league
// checkpoint (.league), told apart by the FlatBuffers file identifier. The file is fully
// verified first (rl/files/checkpoint_io.h), so a damaged file is reported, never half-printed.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/command.h"
#include "rl/files/checkpoint_io.h"
#include "schemas/checkpoint_generated.h"
#include "schemas/league_generated.h"

namespace foos::cli {
namespace {

using nlohmann::json;

// min / max / mean / root-mean-square of a tensor or statistics vector.
template <typename T>
json summary(const std::vector<T>& v) {
  if (v.empty()) return json::object();
  double lo = v[0], hi = v[0], sum = 0, sq = 0;
  for (T x : v) {
    lo = std::min<double>(lo, x);
    hi = std::max<double>(hi, x);
    sum += x;
    sq += static_cast<double>(x) * x;
  }
  double n = static_cast<double>(v.size());
  return {{"min", lo}, {"max", hi}, {"mean", sum / n}, {"rms", std::sqrt(sq / n)}};
}

json normalizer_json(const NormalizerStats& s) {
  std::vector<double> stdev;
  for (double v : s.var) stdev.push_back(std::sqrt(v));
  return {{"enabled", s.enabled},
          {"count", s.count},
          {"dim", s.mean.size()},
          {"mean", summary(s.mean)},
          {"std", summary(stdev)}};
}

// A config as JSON when it parses (checkpoint_io checked it does), else null.
json config_json(const std::string& text) {
  if (text.empty()) return nullptr;
  return json::parse(text, nullptr, false);
}

json agent_json(const AgentCheckpoint& c, const std::vector<uint8_t>& bytes) {
  json params = json::array();
  int64_t total = 0;
  for (const auto& t : c.params) {
    total += static_cast<int64_t>(t.data.size());
    params.push_back({{"name", t.name},
                      {"shape", t.shape},
                      {"count", t.data.size()},
                      {"values", summary(t.data)}});
  }
  return {
      {"kind", "agent"},
      {"schema_version", fb::GetAgentCheckpoint(bytes.data())->schema_version()},
      {"role", c.role},
      {"observation", {{"channels", c.channels}, {"dim", c.obs_dim}}},
      {"action", {{"space", c.action_space}, {"nvec", c.action_nvec}}},
      {"params", params},
      {"param_count", total},
      {"adam", {{"step", c.adam_step}, {"tensors", c.adam_m.size()}}},
      {"obs_norm", normalizer_json(c.obs_norm)},
      {"ret_norm", normalizer_json(c.ret_norm)},
      {"ret_running_envs", c.ret_running.size()},
      {"rng_state_words", c.rng_state.size()},
      {"counters",
       {{"samples", c.samples},
        {"rollouts", c.rollouts},
        {"updates", c.updates},
        {"wall_s", c.wall_s}}},
      {"train_config", config_json(c.train_config_json)},
      {"table_config", config_json(c.table_config_json)},
  };
}

// "ok", "missing" or "modified" for a league member, without throwing.
std::string member_status(const std::string& league_path, const LeagueMember& m) {
  const std::string p = league_member_path(league_path, m);
  if (!std::filesystem::is_regular_file(p)) return "missing";
  try {
    return sha256_file_hex(p) == m.sha256 ? "ok" : "modified";
  } catch (const CheckpointError&) {
    return "unreadable";
  }
}

json matrix_json(const std::vector<double>& v, size_t rows, size_t cols) {
  json m = json::array();
  if (v.empty()) return m;
  for (size_t i = 0; i < rows; ++i)
    m.push_back(std::vector<double>(v.begin() + static_cast<ptrdiff_t>(i * cols),
                                    v.begin() + static_cast<ptrdiff_t>((i + 1) * cols)));
  return m;
}

json league_json(const LeagueCheckpoint& l, const std::vector<uint8_t>& bytes,
                 const std::string& path) {
  auto members = [&](const std::vector<LeagueMember>& ms) {
    json a = json::array();
    for (const auto& m : ms)
      a.push_back({{"path", m.path}, {"sha256", m.sha256}, {"status", member_status(path, m)}});
    return a;
  };
  const size_t ns = l.strikers.size(), ng = l.goalkeepers.size();
  return {
      {"kind", "league"},
      {"schema_version", fb::GetLeagueCheckpoint(bytes.data())->schema_version()},
      {"iteration", l.iteration},
      {"episodes_per_pair", l.episodes_per_pair},
      {"strikers", members(l.strikers)},
      {"goalkeepers", members(l.goalkeepers)},
      {"striker_return", matrix_json(l.striker_return, ns, ng)},
      {"goal_rate", matrix_json(l.goal_rate, ns, ng)},
      {"behind_striker_rate", matrix_json(l.behind_striker_rate, ns, ng)},
      {"striker_opponents", l.striker_opponents},
      {"goalkeeper_opponents", l.goalkeeper_opponents},
      {"rng_state_words", l.rng_state.size()},
      {"config", config_json(l.config_json)},
  };
}

std::string fmt_summary(const json& s) {
  if (s.empty()) return "-";
  return fmt::format("min {:.4g}, max {:.4g}, mean {:.4g}, rms {:.4g}", s["min"].get<double>(),
                     s["max"].get<double>(), s["mean"].get<double>(), s["rms"].get<double>());
}

std::string fmt_normalizer(const json& n) {
  if (!n["enabled"].get<bool>()) return "off";
  const json& m = n["mean"];
  const json& s = n["std"];
  return fmt::format("on, {} dims, count {:.6g}, mean in [{:.4g}, {:.4g}], std in [{:.4g}, {:.4g}]",
                     n["dim"].get<size_t>(), n["count"].get<double>(), m["min"].get<double>(),
                     m["max"].get<double>(), s["min"].get<double>(), s["max"].get<double>());
}

// The first `limit` characters of a config, on one line.
std::string snippet(const json& config, size_t limit = 160) {
  if (config.is_null()) return "-";
  std::string s = config.dump();
  if (s.size() > limit) s = s.substr(0, limit) + fmt::format("... ({} chars)", s.size());
  return s;
}

void print_agent(const json& j) {
  fmt::print("role:          {}\n", j["role"].get<std::string>());
  const json& obs = j["observation"];
  fmt::print("observation:   {} floats from channels [{}]\n", obs["dim"].get<int>(),
             fmt::join(obs["channels"].get<std::vector<std::string>>(), ", "));
  fmt::print("action:        {} {{{}}}\n", j["action"]["space"].get<std::string>(),
             fmt::join(j["action"]["nvec"].get<std::vector<int>>(), ", "));
  fmt::print("parameters:    {} tensors, {} values\n", j["params"].size(),
             j["param_count"].get<int64_t>());
  for (const auto& p : j["params"])
    fmt::print("  {:<24} {:<14} {:>8}  {}\n", p["name"].get<std::string>(),
               fmt::format("{{{}}}", fmt::join(p["shape"].get<std::vector<int>>(), ", ")),
               p["count"].get<size_t>(), fmt_summary(p["values"]));
  fmt::print("adam:          step {}, moments for {} tensors\n", j["adam"]["step"].get<int64_t>(),
             j["adam"]["tensors"].get<size_t>());
  fmt::print("obs_norm:      {}\n", fmt_normalizer(j["obs_norm"]));
  fmt::print("ret_norm:      {}\n", fmt_normalizer(j["ret_norm"]));
  fmt::print("ret_running:   {} environments\n", j["ret_running_envs"].get<size_t>());
  fmt::print("rng_state:     {} words\n", j["rng_state_words"].get<size_t>());
  const json& c = j["counters"];
  fmt::print("counters:      {} samples, {} rollouts, {} updates, {:.1f} s\n",
             c["samples"].get<int64_t>(), c["rollouts"].get<int64_t>(), c["updates"].get<int64_t>(),
             c["wall_s"].get<double>());
  fmt::print("train config:  {}\n", snippet(j["train_config"]));
  fmt::print("table config:  {}\n", snippet(j["table_config"]));
}

void print_matrix(const char* title, const json& m, size_t ng) {
  if (m.empty()) {
    fmt::print("{}: not evaluated yet\n", title);
    return;
  }
  fmt::print("{} (row = striker, column = goalkeeper):\n     ", title);
  for (size_t g = 0; g < ng; ++g) fmt::print("{:>10}", fmt::format("gk{}", g));
  fmt::print("\n");
  for (size_t s = 0; s < m.size(); ++s) {
    fmt::print("  s{:<2}", s);
    for (const auto& x : m[s]) fmt::print("{:>10.4g}", x.get<double>());
    fmt::print("\n");
  }
}

void print_league(const json& j) {
  fmt::print("iteration:     {} completed, {} episodes per pair\n", j["iteration"].get<int>(),
             j["episodes_per_pair"].get<int>());
  for (const char* role : {"strikers", "goalkeepers"}) {
    fmt::print("{} ({}):\n", role, j[role].size());
    size_t i = 0;
    for (const auto& m : j[role])
      fmt::print("  {:>2}  {:<40} sha256 {}...  {}\n", i++, m["path"].get<std::string>(),
                 m["sha256"].get<std::string>().substr(0, 16), m["status"].get<std::string>());
  }
  const size_t ng = j["goalkeepers"].size();
  print_matrix("striker return", j["striker_return"], ng);
  print_matrix("goal rate", j["goal_rate"], ng);
  print_matrix("behind-striker rate", j["behind_striker_rate"], ng);
  fmt::print("opponents:     strikers -> goalkeepers [{}], goalkeepers -> strikers [{}]\n",
             fmt::join(j["striker_opponents"].get<std::vector<int>>(), ", "),
             fmt::join(j["goalkeeper_opponents"].get<std::vector<int>>(), ", "));
  fmt::print("rng_state:     {} words\n", j["rng_state_words"].get<size_t>());
  fmt::print("config:        {}\n", snippet(j["config"]));
}

void run_inspect(const std::string& path, bool as_json) {
  auto bytes = read_file_bytes(path);
  json j;
  switch (detect_checkpoint_kind(bytes.data(), bytes.size())) {
    case CheckpointKind::agent:
      j = agent_json(parse_agent_checkpoint(bytes.data(), bytes.size(), path), bytes);
      break;
    case CheckpointKind::league:
      j = league_json(parse_league_checkpoint(bytes.data(), bytes.size(), path), bytes, path);
      break;
    case CheckpointKind::unknown:
      // The agent loader words the error (too short / foreign identifier).
      parse_agent_checkpoint(bytes.data(), bytes.size(), path);
      return;
  }
  j["file"] = path;
  j["bytes"] = bytes.size();
  j["sha256"] = sha256_hex(bytes.data(), bytes.size());
  if (as_json) {
    fmt::print("{}\n", j.dump(2));
    return;
  }
  fmt::print("{} checkpoint {} ({} bytes, schema version {}, sha256 {})\n",
             j["kind"].get<std::string>(), path, bytes.size(), j["schema_version"].get<int>(),
             j["sha256"].get<std::string>());
  if (j["kind"] == "agent")
    print_agent(j);
  else
    print_league(j);
}

Registrar reg("", [](CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "inspect", "Print a summary of an agent checkpoint (.ckpt) or a league file (.league)");
  auto file = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  sub->add_option("FILE", *file, "Checkpoint or league file")->required();
  sub->add_flag("--json", *as_json, "Print the summary as JSON");
  sub->callback([file, as_json] { run_inspect(*file, *as_json); });
});

}  // namespace
}  // namespace foos::cli
