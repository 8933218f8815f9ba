// The batch's state as data: one environment's snapshot, the state exported and imported
// field by field (a trainer's resume), and its hash (the golden tests).
#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <variant>

#include "engine/env.h"
#include "engine/randomize.h"

namespace foos {

EnvSnapshot BatchEnv::snapshot(int i) const {
  if (i < 0 || i >= num_envs_)
    throw std::invalid_argument(
        fmt::format("snapshot of environment {} outside the batch of {}", i, num_envs_));
  EnvSnapshot s;
  s.time = float(state_.episode_step[i]) * cfg_.table.dt();
  const LaneF* ball[9] = {&state_.px, &state_.py, &state_.pz, &state_.vx, &state_.vy,
                          &state_.vz, &state_.wx, &state_.wy, &state_.wz};
  for (int k = 0; k < 3; ++k) {
    s.ball_pos[k] = (*ball[k])[i];
    s.ball_vel[k] = (*ball[3 + k])[i];
    s.ball_spin[k] = (*ball[6 + k])[i];
  }
  for (int r = 0; r < kNumRoles; ++r) {
    const RodState& rs = state_.rod[r];
    s.rod_lateral[r] = rs.lateral[i];
    s.rod_lateral_vel[r] = rs.lateral_vel[i];
    s.rod_angle[r] = rs.angle[i];
    s.rod_angular_vel[r] = rs.angular_vel[i];
    s.command[r][0] = rs.cmd_lateral[i];
    s.command[r][1] = rs.cmd_angular[i];
  }
  s.events = uint8_t(state_.events[i]);
  s.episode = state_.episode[i];
  s.episode_step = state_.episode_step[i];
  return s;
}

namespace {
template <class A>
using LaneVector = std::vector<typename A::Scalar>;

// The whole state: the batch state's arrays, and the sensors' when the config has them.
// (The episode parameters are not state: they are drawn again from the episode counters.)
template <class S, class F>
void visit_state(S& s, bool sensors, F&& f) {
  BatchState::visit(s, f);
  if (sensors) SensorState::visit(s.sensor, f);
}
}  // namespace

std::vector<StateField> BatchEnv::export_state() const {
  std::vector<StateField> out;
  visit_state(state_, cfg_.sensors.any(), [&](const char* name, const auto& a) {
    using A = std::decay_t<decltype(a)>;
    out.push_back({name, LaneVector<A>(a.data(), a.data() + num_envs_)});
  });
  return out;
}

void BatchEnv::import_state(const std::vector<StateField>& fields, const std::string& source) {
  // check every field first, so that a bad export leaves the state untouched
  // fields that versions before them did not write, and the value they start from
  // (possession: the rule did not exist, no ball was held)
  auto added_later = [](const std::string& name) {
    return name.size() > 11 && name.compare(name.size() - 11, 11, ".possession") == 0;
  };
  static const StateField kNone{};
  auto find = [&](const char* name) -> const StateField& {
    for (const StateField& f : fields)
      if (f.name == name) return f;
    if (added_later(name)) return kNone;
    throw std::invalid_argument(
        fmt::format("{}: the batch state has no field '{}'; it was written by another version "
                    "of foos (start the run afresh)",
                    source, name));
  };
  auto check = [&](const char* name, const auto& a) {
    using V = LaneVector<std::decay_t<decltype(a)>>;
    const StateField& f = find(name);
    if (&f == &kNone) return;
    const V* v = std::get_if<V>(&f.lanes);
    if (!v)
      throw std::invalid_argument(fmt::format("{}: field '{}' has the wrong type", source, name));
    if (int(v->size()) < num_envs_)
      throw std::invalid_argument(fmt::format("{}: field '{}' has {} lanes, expected {}", source,
                                              name, v->size(), num_envs_));
  };
  const bool sensors = cfg_.sensors.any();
  visit_state(state_, sensors, check);
  visit_state(state_, sensors, [&](const char* name, auto& a) {
    const StateField& f = find(name);
    if (&f == &kNone) {
      a.setZero();
      return;
    }
    const auto& v = std::get<LaneVector<std::decay_t<decltype(a)>>>(f.lanes);
    std::copy(v.begin(), v.begin() + num_envs_, a.data());
  });
  for (int i = 0; i < num_envs_; ++i)
    draw_episode(cfg_, seed_, env_id(i), state_.episode[i], state_.params, i);
}

uint64_t BatchEnv::state_hash() const {
  uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64 offset basis
  visit_state(state_, cfg_.sensors.any(), [&](const char*, const auto& a) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(a.data());
    for (size_t i = 0; i < size_t(num_envs_) * sizeof(*a.data()); ++i)
      h = (h ^ bytes[i]) * 0x100000001b3ull;  // FNV prime
  });
  return h;
}

}  // namespace foos
