#include "engine/scripted_policy.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kernels/rng.h"

namespace foos {

namespace {
const char* kNames[] = {"idle", "random", "tracker"};

// Proportional servo towards a target: full command once the error is `full_at` away.
float toward(float error, float full_at) {
  return std::clamp(error / full_at, -1.0f, 1.0f);
}
}  // namespace

bool is_scripted_policy_name(const std::string& name) {
  return std::find(std::begin(kNames), std::end(kNames), name) != std::end(kNames);
}

ScriptedKind scripted_kind_from_name(const std::string& name) {
  for (int i = 0; i < 3; ++i)
    if (name == kNames[i]) return ScriptedKind(i);
  throw std::invalid_argument(
      fmt::format("unknown scripted policy '{}'; use idle, random or tracker", name));
}

const char* scripted_kind_name(ScriptedKind k) {
  return kNames[int(k)];
}

void scripted_commands(ScriptedKind kind, Role r, const BatchEnv& env, int begin, int count,
                       uint64_t seed, float* commands) {
  const TableDesc& t = env.table();
  const BatchState& s = env.state();
  const RodState& rod = s.rod[int(r)];
  const RodDesc& desc = t.rod(r);
  // Distances at which the servo saturates: what the rod covers in about 3 control steps.
  const float lat_full = 3.0f * t.lateral_speed * t.dt();
  const float ang_full = 0.5f;
  const float reach = t.figure_reach + t.figure_radius + t.ball_radius;
  // "In front" is towards the goal the rod attacks: -x for the striker, +x for the goalkeeper.
  const float front = r == Role::striker ? -1.0f : 1.0f;
  for (int i = 0; i < count; ++i) {
    const int e = begin + i;
    float lat = 0, ang = 0;
    switch (kind) {
      case ScriptedKind::idle:
        lat = toward(-rod.lateral[e], lat_full);
        ang = toward(-rod.angle[e], ang_full);
        break;
      case ScriptedKind::random: {
        auto u = kernels::philox(seed, kernels::kStreamScriptedBase + uint32_t(r), env.env_id(e),
                                 s.episode[e], uint32_t(s.episode_step[e]));
        const EnvConfig& cfg = env.config();
        if (cfg.action_space == ActionSpace::multi_discrete) {
          int bins = cfg.action_bins, c = (bins - 1) / 2;
          lat = float(std::min(bins - 1, int(kernels::u01(u[0]) * bins)) - c) / float(c);
          ang = float(std::min(bins - 1, int(kernels::u01(u[1]) * bins)) - c) / float(c);
        } else {
          lat = 2.0f * kernels::u01(u[0]) - 1.0f;
          ang = 2.0f * kernels::u01(u[1]) - 1.0f;
        }
        break;
      }
      case ScriptedKind::tracker: {
        // the figure whose reachable span is nearest the ball follows it laterally
        float best = 1e9f, target = 0;
        for (float off : desc.figure_offsets) {
          float want = std::clamp(s.pz[e] - off, -desc.travel, desc.travel);
          float miss = std::fabs(s.pz[e] - (off + want));
          if (miss < best) best = miss, target = want;
        }
        lat = toward(target - rod.lateral[e], lat_full);
        float dx = (s.px[e] - desc.x) * front;  // > 0 when the ball is in front of the rod
        bool kick = dx > 0 && dx < reach && best < t.figure_radius + t.ball_radius;
        // kick: swing the feet towards the goal at full speed; otherwise stand upright
        ang = kick ? front : toward(-rod.angle[e], ang_full);
        break;
      }
    }
    commands[2 * i] = lat;
    commands[2 * i + 1] = ang;
  }
}

void apply_scripted(ScriptedKind kind, Role r, BatchEnv& env, uint64_t seed) {
  // reused across calls: no allocation per step in a loop that drives a rod every step
  static thread_local std::vector<float> cmd;
  cmd.resize(size_t(env.num_envs()) * 2);
  scripted_commands(kind, r, env, 0, env.num_envs(), seed, cmd.data());
  env.set_commands(r, 0, env.num_envs(), cmd.data());
}

}  // namespace foos
