#include "rl/agents/policy.h"

#include <fmt/format.h>

#include <stdexcept>

namespace foos {

void ScriptedPolicy::act(const ActRequest& req, int32_t*, float* actions) {
  for (const EnvSlice& s : req.slices) {
    scripted_commands(kind_, req.role, req.env, s.begin, s.count, seed_, actions);
    actions += size_t(s.count) * 2;
  }
}

MixedScriptedPolicy::MixedScriptedPolicy(std::vector<ScriptedKind> kinds, uint64_t seed)
    : kinds_(std::move(kinds)), seed_(seed) {
  if (kinds_.empty()) throw std::invalid_argument("a scripted mixture needs at least one policy");
}

std::string MixedScriptedPolicy::name() const {
  std::string n;
  for (ScriptedKind k : kinds_) n += (n.empty() ? "" : "+") + std::string(scripted_kind_name(k));
  return n;
}

void MixedScriptedPolicy::act(const ActRequest& req, int32_t*, float* actions) {
  const int k = int(kinds_.size());
  for (const EnvSlice& s : req.slices)
    for (int j = 0; j < s.count; ++j, actions += 2) {
      const int e = s.begin + j;
      scripted_commands(kinds_[size_t((req.env.first_env() + e) % k)], req.role, req.env, e, 1,
                        seed_, actions);
    }
}

std::vector<ScriptedKind> scripted_mix_from_name(const std::string& name) {
  std::vector<ScriptedKind> kinds;
  if (name.find('+') == std::string::npos) return kinds;
  size_t start = 0;
  while (true) {
    const size_t end = name.find('+', start);
    const std::string part = name.substr(start, end == std::string::npos ? end : end - start);
    if (!is_scripted_policy_name(part))
      throw std::invalid_argument(fmt::format(
          "'{}': '{}' is not a scripted policy; a mixture joins idle, random and tracker "
          "with '+' (e.g. tracker+random)",
          name, part));
    kinds.push_back(scripted_kind_from_name(part));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return kinds;
}

}  // namespace foos
