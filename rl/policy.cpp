#include "rl/policy.h"

#include <fmt/format.h>

#include <stdexcept>

namespace foos {

void ScriptedPolicy::act(const ActRequest& req, int32_t*, float* actions) {
  for (const EnvSlice& s : req.slices) {
    scripted_commands(kind_, req.role, req.env, s.begin, s.count, seed_, actions);
    actions += size_t(s.count) * 2;
  }
}

bool is_scripted_spec(const std::string& spec) {
  return spec == "none" || is_scripted_policy_name(spec);
}

std::unique_ptr<Policy> make_scripted_policy(const std::string& spec, Role role, uint64_t seed) {
  if (spec == "none") {
    if (role == Role::striker)
      throw std::invalid_argument(
          "--striker none: the striker needs a policy (idle, random, tracker)");
    return nullptr;
  }
  if (!is_scripted_policy_name(spec))
    throw std::invalid_argument(fmt::format(
        "--{} {}: unknown policy; use idle, random or tracker{}, or an agent checkpoint file",
        role_name(role), spec, role == Role::goalkeeper ? ", or none for an empty goal" : ""));
  return std::make_unique<ScriptedPolicy>(scripted_kind_from_name(spec), seed);
}

}  // namespace foos
