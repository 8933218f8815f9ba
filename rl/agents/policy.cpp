#include "rl/agents/policy.h"

#include <fmt/format.h>

#include <algorithm>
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
      scripted_commands(kinds_[size_t(req.env.env_id(e) % uint32_t(k))], req.role, req.env, e, 1,
                        seed_, actions);
    }
}

MixedPolicy::MixedPolicy(std::vector<std::unique_ptr<Policy>> parts) {
  if (parts.empty()) throw std::invalid_argument("a mixture needs at least one policy");
  for (auto& p : parts) {
    if (!p) throw std::invalid_argument("a mixture's part has no policy (none cannot mix)");
    needs_obs_ = needs_obs_ || p->needs_observations();
    parts_.push_back(Part{std::move(p), {}, {}, {}, {}, {}});
  }
}

std::string MixedPolicy::name() const {
  std::string n;
  for (const Part& p : parts_) n += (n.empty() ? "" : "+") + p.policy->name();
  return n;
}

void MixedPolicy::act(const ActRequest& req, int32_t*, float* actions) {
  const int k = int(parts_.size());
  const int D = needs_obs_ ? req.env.obs_dim(req.role) : 0;
  for (Part& p : parts_) p.slices.clear(), p.rows.clear();
  int row = 0;
  for (const EnvSlice& s : req.slices)
    for (int j = 0; j < s.count; ++j, ++row) {
      const int e = s.begin + j;
      Part& p = parts_[size_t(req.env.env_id(e) % uint32_t(k))];
      if (!p.slices.empty() && p.slices.back().begin + p.slices.back().count == e)
        ++p.slices.back().count;
      else
        p.slices.push_back({e, 1});
      p.rows.push_back(row);
    }
  const int nbins = req.env.config().action_bins, c = (nbins - 1) / 2;
  for (Part& p : parts_) {
    const int n = int(p.rows.size());
    if (n == 0) continue;
    const float* obs = nullptr;
    if (p.policy->needs_observations()) {
      p.obs.resize(size_t(n) * size_t(D));
      for (int i = 0; i < n; ++i)
        std::copy_n(req.obs + size_t(p.rows[size_t(i)]) * size_t(D), size_t(D),
                    p.obs.data() + size_t(i) * size_t(D));
      obs = p.obs.data();
    }
    p.actions.assign(size_t(n) * 2, 0.0f);
    p.bins.assign(size_t(n) * 2, 0);
    p.policy->act(ActRequest{req.env, req.role, p.slices, n, obs}, p.bins.data(), p.actions.data());
    const ActionKind kind = p.policy->action_kind();
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 2; ++a) {
        const size_t from = size_t(i) * 2 + size_t(a);
        float v = p.actions[from];
        if (kind == ActionKind::bins) {
          if (p.bins[from] < 0 || p.bins[from] >= nbins)
            throw std::invalid_argument(fmt::format("{}: bin {} outside [0, {}] in a mixture",
                                                    p.policy->name(), p.bins[from], nbins - 1));
          v = float(p.bins[from] - c) / float(c);
        } else if (kind == ActionKind::continuous)
          v = std::clamp(v, -1.0f, 1.0f);
        actions[size_t(p.rows[size_t(i)]) * 2 + size_t(a)] = v;
      }
  }
}

std::vector<uint64_t> MixedPolicy::rng_state() const {
  std::vector<uint64_t> out;
  for (const Part& p : parts_) {
    const std::vector<uint64_t> s = p.policy->rng_state();
    out.push_back(s.size());
    out.insert(out.end(), s.begin(), s.end());
  }
  return out;
}

void MixedPolicy::set_rng_state(const std::vector<uint64_t>& s) {
  size_t at = 0;
  for (Part& p : parts_) {
    if (at >= s.size()) throw std::invalid_argument("a mixture's random state is too short");
    const size_t n = size_t(s[at++]);
    if (at + n > s.size()) throw std::invalid_argument("a mixture's random state is too short");
    p.policy->set_rng_state(std::vector<uint64_t>(s.begin() + long(at), s.begin() + long(at + n)));
    at += n;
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
