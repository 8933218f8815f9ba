#include "rl/agents/policy_spec.h"

#include <fmt/format.h>

#include <filesystem>
#include <stdexcept>

#include "rl/agents/agent_checkpoint.h"
#include "rl/agents/agent_policy.h"
#include "rl/files/checkpoint_io.h"

namespace foos {

std::string PolicySpec::name() const {
  switch (kind) {
    case Kind::none:
      return "none";
    case Kind::scripted:
    case Kind::mixture: {
      std::string n;
      for (ScriptedKind k : scripted)
        n += (n.empty() ? "" : "+") + std::string(scripted_kind_name(k));
      for (const PolicySpec& p : parts) n += (n.empty() ? "" : "+") + p.name();
      return n;
    }
    case Kind::checkpoint:
    case Kind::agent:
      break;
  }
  return path;
}

bool PolicySpec::has_agent() const {
  if (is_agent()) return true;
  for (const PolicySpec& p : parts)
    if (p.has_agent()) return true;
  return false;
}

void PolicySpec::set_deterministic(bool d) {
  deterministic = d;
  for (PolicySpec& p : parts) p.set_deterministic(d);
}

void PolicySpec::load_checkpoint(const std::string& option) {
  for (PolicySpec& p : parts) p.load_checkpoint(option);
  if (kind != Kind::checkpoint || loaded) return;
  if (!std::filesystem::is_regular_file(path))
    throw std::invalid_argument(fmt::format(
        "{} {}: not a policy (none, idle, random, tracker or a mixture such as tracker+random) "
        "and no such checkpoint file",
        option, path));
  loaded = std::make_shared<const AgentCheckpoint>(load_agent_checkpoint(path));
}

PolicySpec parse_policy_spec(const std::string& text) {
  PolicySpec s;
  if (text == "none") return s;
  if (is_scripted_policy_name(text)) return scripted_policy_spec(scripted_kind_from_name(text));
  // a file wins over a mixture's name (a folder may have a '+' in its name)
  if (text.find('+') != std::string::npos && !std::filesystem::is_regular_file(text)) {
    std::vector<PolicySpec> parts;
    size_t start = 0;
    while (true) {
      const size_t end = text.find('+', start);
      const std::string part = text.substr(start, end == std::string::npos ? end : end - start);
      if (is_scripted_policy_name(part))
        parts.push_back(scripted_policy_spec(scripted_kind_from_name(part)));
      else if (std::filesystem::is_regular_file(part))
        parts.push_back(checkpoint_policy_spec(part, true));
      else
        throw std::invalid_argument(fmt::format(
            "'{}': '{}' is neither a scripted policy nor a checkpoint file; a mixture joins "
            "idle, random, tracker and agent checkpoints with '+' (e.g. tracker+random)",
            text, part));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return mixture_policy_spec(std::move(parts));
  }
  return checkpoint_policy_spec(text, true);
}

PolicySpec mixture_policy_spec(std::vector<PolicySpec> parts) {
  PolicySpec s;
  s.kind = PolicySpec::Kind::mixture;
  bool scripted = true;
  for (const PolicySpec& p : parts) {
    if (p.kind == PolicySpec::Kind::none || p.kind == PolicySpec::Kind::mixture)
      throw std::invalid_argument(
          fmt::format("a mixture's part '{}' must be a scripted policy or an agent", p.name()));
    scripted = scripted && p.kind == PolicySpec::Kind::scripted;
  }
  if (scripted)
    for (const PolicySpec& p : parts) s.scripted.push_back(p.scripted.at(0));
  else
    s.parts = std::move(parts);
  return s;
}

PolicySpec checkpoint_policy_spec(std::string path, bool deterministic) {
  PolicySpec s;
  s.kind = PolicySpec::Kind::checkpoint;
  s.path = std::move(path);
  s.deterministic = deterministic;
  return s;
}

PolicySpec scripted_policy_spec(ScriptedKind kind) {
  PolicySpec s;
  s.kind = PolicySpec::Kind::scripted;
  s.scripted = {kind};
  return s;
}

PolicySpec agent_policy_spec(const Agent& agent, std::string name, bool deterministic) {
  PolicySpec s;
  s.kind = PolicySpec::Kind::agent;
  s.agent = &agent;
  s.path = std::move(name);
  s.deterministic = deterministic;
  return s;
}

void expect_plays(const AgentCheckpoint& ck, Role role, const EnvConfig& cfg,
                  const std::string& source) {
  std::vector<std::string> channels;
  for (Channel c : cfg.effective_channels()) channels.push_back(channel_name(c));
  expect_observation_spec(ck, role_name(role), channels, observation_dim(cfg, role), source);
  const bool continuous = cfg.action_space == ActionSpace::continuous;
  expect_action_spec(
      ck, action_space_name(cfg.action_space),
      continuous ? std::vector<int32_t>{2} : std::vector<int32_t>{cfg.action_bins, cfg.action_bins},
      source);
}

std::unique_ptr<Policy> make_policy(const PolicySpec& spec, Role role, const EnvConfig& cfg,
                                    uint64_t seed) {
  switch (spec.kind) {
    case PolicySpec::Kind::none:
      return nullptr;
    case PolicySpec::Kind::scripted:
      return std::make_unique<ScriptedPolicy>(spec.scripted.at(0), seed);
    case PolicySpec::Kind::mixture: {
      if (spec.parts.empty()) return std::make_unique<MixedScriptedPolicy>(spec.scripted, seed);
      std::vector<std::unique_ptr<Policy>> parts;
      for (const PolicySpec& p : spec.parts) parts.push_back(make_policy(p, role, cfg, seed));
      return std::make_unique<MixedPolicy>(std::move(parts));
    }
    case PolicySpec::Kind::checkpoint: {
      std::shared_ptr<const AgentCheckpoint> read = spec.loaded;
      if (!read) read = std::make_shared<const AgentCheckpoint>(load_agent_checkpoint(spec.path));
      const AgentCheckpoint& ck = *read;
      expect_plays(ck, role, cfg, spec.path);
      return std::make_unique<AgentPolicy>(from_checkpoint(ck, spec.path), spec.path, seed,
                                           spec.deterministic);
    }
    case PolicySpec::Kind::agent:
      expect_plays(checkpoint_header(*spec.agent), role, cfg, spec.path);
      return std::make_unique<AgentPolicy>(*spec.agent, spec.path, seed, spec.deterministic);
  }
  throw std::logic_error("make_policy: unknown kind");
}

}  // namespace foos
