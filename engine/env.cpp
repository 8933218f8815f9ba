// The step pipeline of the batched simulator. One control step of a chunk of kLanes
// environments reads top to bottom:
//
//   load lanes -> [substeps x: motor, forces, contacts, solve, rolling, integrate]
//   -> store lanes -> events -> rewards -> observations -> auto-reset (final observations)
//
// Chunks are independent, so oneTBB spreads them over threads in any partition without
// changing a single bit of any environment's trajectory.
#include "engine/env.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/rewards.h"
#include "engine/step_params.h"
#include "kernels/physics.h"
#include "kernels/rng.h"

namespace foos {

using kernels::BallLanes;
using kernels::RodLanes;
using kernels::StepParams;
using lanes::FloatW;
using lanes::kLanes;

StepParams make_step_params(const EnvConfig& cfg) {
  const TableDesc& t = cfg.table;
  StepParams p{};
  p.h = t.substep_dt();
  p.inv_h = 1.0f / p.h;
  p.r = t.ball_radius;
  p.mass = t.ball_mass;
  p.inv_mass = 1.0f / t.ball_mass;
  p.mass_t = 2.0f * t.ball_mass / 7.0f;
  p.r_over_inertia = t.ball_radius / (0.4f * t.ball_mass * t.ball_radius * t.ball_radius);
  p.gravity = t.gravity;
  p.drag_factor = 1.0f - t.linear_damping * p.h;
  p.spin_factor = std::max(0.0f, 1.0f - t.spin_damping * p.h);
  p.roll_dv = t.rolling_deceleration * p.h;
  p.half_width = t.half_width();
  p.field_length = t.field_length;
  p.ceiling = t.wall_height;
  p.goal_half_width = 0.5f * t.goal_width;
  p.goal_height = t.goal_height;
  p.ramp_height = t.ramp_height;
  p.ramp_slope = t.ramp_height / t.ramp_length;
  p.ramp_inv_norm = 1.0f / std::sqrt(1.0f + p.ramp_slope * p.ramp_slope);
  p.rod_height = t.rod_height;
  p.reach = t.figure_reach;
  p.figure_radius = t.figure_radius;
  p.wall_e = t.wall_restitution;
  p.wall_mu = t.wall_friction;
  p.field_mu = t.field_friction;
  p.field_mu_static = t.field_static_friction;
  p.figure_e = t.figure_restitution;
  p.figure_mu = t.figure_friction;
  p.restitution_threshold = t.restitution_threshold;
  p.slop = t.contact_slop;
  p.baumgarte = t.contact_baumgarte;
  p.rest_speed = t.rest_speed;
  p.iterations = t.solver_iterations;
  for (Role r : {Role::goalkeeper, Role::striker}) {
    const RodDesc& rod = t.rod(r);
    int i = int(r);
    p.rod_x[i] = rod.x;
    p.travel[i] = rod.travel;
    bool present = r == Role::striker || cfg.goalkeeper_present;
    p.figures[i] = present ? int(rod.figure_offsets.size()) : 0;
    for (size_t f = 0; f < rod.figure_offsets.size(); ++f) p.figure_z[i][f] = rod.figure_offsets[f];
  }
  p.lat_speed = t.lateral_speed;
  p.lat_dv = t.lateral_accel * p.h;
  p.ang_speed = t.angular_speed;
  p.ang_dv = t.angular_accel * p.h;
  return p;
}

namespace {

int channel_dim(const EnvConfig& cfg, Role r, Channel c) {
  switch (c) {
    case Channel::own_rod:
    case Channel::ball:
    case Channel::opponent:
      return 4;
    case Channel::player_positions:
      return int(cfg.table.rod(r).figure_offsets.size());
    case Channel::contact:
    case Channel::in_range:
      return 1;
  }
  return 0;
}

}  // namespace

struct BatchEnv::Impl {
  StepParams params;
  tbb::task_arena arena;
  std::vector<Channel> channels;
  explicit Impl(int threads) : arena(threads > 0 ? threads : tbb::task_arena::automatic) {}
};

BatchEnv::BatchEnv(const EnvConfig& cfg, int num_envs, uint64_t seed, int threads)
    : cfg_(cfg), num_envs_(num_envs), seed_(seed) {
  validate(cfg_, "config");
  if (num_envs < 1)
    throw std::invalid_argument(
        fmt::format("BatchEnv: need at least 1 environment, got {}", num_envs));
  if (threads < 0)
    throw std::invalid_argument(fmt::format("BatchEnv: threads must be >= 0, got {}", threads));
  padded_ = (num_envs + kLanes - 1) / kLanes * kLanes;
  impl_ = std::make_unique<Impl>(threads);
  impl_->params = make_step_params(cfg_);
  impl_->channels = cfg_.effective_channels();
  for (Role r : {Role::goalkeeper, Role::striker}) {
    int d = 0;
    for (Channel c : impl_->channels) d += channel_dim(cfg_, r, c);
    obs_dim_[int(r)] = d;
  }
  state_.resize(padded_);
  reset(nullptr, nullptr);
}

BatchEnv::~BatchEnv() = default;

int BatchEnv::threads() const {
  return impl_->arena.max_concurrency();
}

// Start state of environment `lane` for its current episode number (domain.md, "Episodes"):
// at rest on a spawn line, rods centred and upright. In the game the side alternates with
// the episode number: even episodes in front of the striker (Fig. 2), odd ones in front of
// the goalkeeper on its wider line (Fig. 9).
static void spawn(const EnvConfig& cfg, uint64_t seed, BatchState& s, int lane,
                  const BallStart* fixed) {
  const TableDesc& t = cfg.table;
  auto u = kernels::philox(seed, kernels::kStreamSpawn, uint32_t(lane), s.episode[lane], 0);
  float x, z;
  bool keeper_side = cfg.task == Task::game && (s.episode[lane] % 2 == 1);
  if (keeper_side) {
    x = t.goalkeeper.x + t.goalkeeper_spawn_distance;
    z = (2.0f * kernels::u01(u[0]) - 1.0f) * t.goalkeeper_spawn_half_width;
  } else {
    int nfig = int(t.striker.figure_offsets.size());
    int f = std::min(nfig - 1, int(kernels::u01(u[0]) * float(nfig)));
    x = t.striker.x - t.striker_spawn_distance;
    z = t.striker.figure_offsets[f] +
        (2.0f * kernels::u01(u[1]) - 1.0f) * t.striker_spawn_half_length;
  }
  z = std::clamp(z, -t.half_width() + t.ball_radius, t.half_width() - t.ball_radius);
  s.px[lane] = x;
  s.py[lane] = t.ball_radius;
  s.pz[lane] = z;
  s.vx[lane] = s.vy[lane] = s.vz[lane] = 0.0f;
  if (fixed) {
    s.px[lane] = fixed->pos[0];
    s.py[lane] = fixed->pos[1];
    s.pz[lane] = fixed->pos[2];
    s.vx[lane] = fixed->vel[0];
    s.vy[lane] = fixed->vel[1];
    s.vz[lane] = fixed->vel[2];
  }
  s.wx[lane] = s.wy[lane] = s.wz[lane] = 0.0f;
  for (auto& r : s.rod) {
    r.lateral[lane] = r.lateral_vel[lane] = r.angle[lane] = r.angular_vel[lane] = 0.0f;
    r.cmd_lateral[lane] = r.cmd_angular[lane] = r.contact[lane] = 0.0f;
  }
  s.episode_step[lane] = 0;
  s.rest_time[lane] = 0.0f;
  s.potential[lane] = striker_potential(t, cfg.task, s.px[lane], s.pz[lane]);
}

void BatchEnv::reset(float* obs_goalkeeper, float* obs_striker) {
  for (int i = 0; i < padded_; ++i) {
    state_.episode[i] = 0;
    state_.events[i] = 0;
    spawn(cfg_, seed_, state_, i, has_ball_start_ ? &ball_start_ : nullptr);
  }
  if (obs_goalkeeper) write_observations(Role::goalkeeper, obs_goalkeeper);
  if (obs_striker) write_observations(Role::striker, obs_striker);
}

namespace {
void check_range(int begin, int count, int n) {
  if (begin < 0 || count < 0 || begin + count > n)
    throw std::invalid_argument(fmt::format(
        "actions for environments [{}, {}) outside the batch of {}", begin, begin + count, n));
}
}  // namespace

void BatchEnv::set_actions_discrete(Role r, int begin, int count, const int32_t* bins) {
  check_range(begin, count, num_envs_);
  if (cfg_.action_space != ActionSpace::multi_discrete)
    throw std::invalid_argument(
        "discrete actions given, but the config's task.action_space is continuous");
  const int c = (cfg_.action_bins - 1) / 2;
  RodState& rod = state_.rod[int(r)];
  for (int i = 0; i < count; ++i)
    for (int a = 0; a < 2; ++a) {
      int32_t k = bins[2 * i + a];
      if (k < 0 || k >= cfg_.action_bins)
        throw std::invalid_argument(fmt::format(
            "{} action for environment {}, axis {} ({}): bin {} outside [0, {}]", role_name(r),
            begin + i, a, a == 0 ? "lateral" : "angular", k, cfg_.action_bins - 1));
      float cmd = float(k - c) / float(c);  // bin k -> (k - 5) / 5 for 11 bins
      (a == 0 ? rod.cmd_lateral : rod.cmd_angular)[begin + i] = cmd;
    }
}

void BatchEnv::set_actions_continuous(Role r, int begin, int count, const float* commands) {
  if (cfg_.action_space != ActionSpace::continuous)
    throw std::invalid_argument(
        "continuous actions given, but the config's task.action_space is multi_discrete");
  set_commands(r, begin, count, commands);
}

void BatchEnv::set_commands(Role r, int begin, int count, const float* commands) {
  check_range(begin, count, num_envs_);
  RodState& rod = state_.rod[int(r)];
  for (int i = 0; i < count; ++i)
    for (int a = 0; a < 2; ++a) {
      float v = commands[2 * i + a];
      if (!std::isfinite(v))
        throw std::invalid_argument(
            fmt::format("{} action for environment {}, axis {} ({}) is {}; actions must be finite",
                        role_name(r), begin + i, a, a == 0 ? "lateral" : "angular", v));
      (a == 0 ? rod.cmd_lateral : rod.cmd_angular)[begin + i] = std::clamp(v, -1.0f, 1.0f);
    }
}

// --- physics of one chunk ---------------------------------------------------------------

static void simulate_chunk(const StepParams& p, int substeps, BatchState& s, int base) {
  using lanes::load;
  using lanes::store;
  BallLanes<FloatW> b{load(&s.px[base]), load(&s.py[base]), load(&s.pz[base]),
                      load(&s.vx[base]), load(&s.vy[base]), load(&s.vz[base]),
                      load(&s.wx[base]), load(&s.wy[base]), load(&s.wz[base])};
  RodLanes<FloatW> rods[kernels::kRods];
  for (int r = 0; r < kernels::kRods; ++r) {
    const RodState& rs = s.rod[r];
    rods[r] = {load(&rs.lateral[base]),     load(&rs.lateral_vel[base]),
               load(&rs.angle[base]),       load(&rs.angular_vel[base]),
               load(&rs.cmd_lateral[base]), load(&rs.cmd_angular[base]),
               lanes::splat<FloatW>(0.0f)};
  }
  for (int k = 0; k < substeps; ++k) kernels::substep(p, b, rods);
  store(&s.px[base], b.px), store(&s.py[base], b.py), store(&s.pz[base], b.pz);
  store(&s.vx[base], b.vx), store(&s.vy[base], b.vy), store(&s.vz[base], b.vz);
  store(&s.wx[base], b.wx), store(&s.wy[base], b.wy), store(&s.wz[base], b.wz);
  for (int r = 0; r < kernels::kRods; ++r) {
    RodState& rs = s.rod[r];
    store(&rs.lateral[base], rods[r].lat), store(&rs.lateral_vel[base], rods[r].latv);
    store(&rs.angle[base], rods[r].ang), store(&rs.angular_vel[base], rods[r].angv);
    store(&rs.contact[base], rods[r].contact);
  }
}

// Can any present rod reach the ball where it lies? Within a rod's x reach (foot tip plus
// both radii) and laterally within some figure's span of travel.
static bool ball_reachable(const StepParams& p, const BatchState& s, int i) {
  float reach = p.reach + p.figure_radius + p.r;
  for (int r = 0; r < kernels::kRods; ++r) {
    if (p.figures[r] == 0 || std::fabs(s.px[i] - p.rod_x[r]) > reach) continue;
    for (int f = 0; f < p.figures[r]; ++f)
      if (std::fabs(s.pz[i] - p.figure_z[r][f]) <= p.travel[r] + p.figure_radius + p.r) return true;
  }
  return false;
}

// Events and the striker's reward of one environment after its physics (paper eq. 5):
// +goal, behind_striker, or the shaping F = gamma psi(s') - psi(s).
static float events_and_reward(const EnvConfig& cfg, const StepParams& p, BatchState& s, int i) {
  const TableDesc& t = cfg.table;
  int ev = 0;
  if (s.rod[int(Role::striker)].contact[i] > 0) ev |= kEventContactStriker;
  if (s.rod[int(Role::goalkeeper)].contact[i] > 0) ev |= kEventContactGoalkeeper;
  bool goal = s.px[i] < -t.ball_radius;
  bool behind = s.px[i] > t.striker.x + t.behind_margin;
  float speed = std::sqrt(s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i]);
  bool still = speed < t.rest_speed && !ball_reachable(p, s, i);
  s.rest_time[i] = still ? s.rest_time[i] + t.dt() : 0.0f;
  bool stopped = !goal && !behind && s.rest_time[i] >= t.rest_time;
  s.episode_step[i] += 1;
  bool timeout = !goal && !behind && !stopped && s.episode_step[i] >= t.max_episode_steps();
  float psi_next = striker_potential(t, cfg.task, s.px[i], s.pz[i]);
  float reward = t.shaping_gamma * psi_next - s.potential[i];
  if (goal) reward = t.goal_reward, ev |= kEventGoal;
  if (behind) reward = t.behind_striker_reward, ev |= kEventBehindStriker;
  if (stopped) ev |= kEventStopped;
  if (timeout) ev |= kEventTimeout;
  s.potential[i] = psi_next;
  s.events[i] = ev;
  return reward;
}

void BatchEnv::step(const StepOutputs& out) {
  const StepParams& p = impl_->params;
  const int nchunks = padded_ / kLanes;
  const int substeps = cfg_.table.substeps;
  impl_->arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, nchunks, 4), [&](const tbb::blocked_range<int>& range) {
          for (int chunk = range.begin(); chunk != range.end(); ++chunk) {
            const int base = chunk * kLanes;
            simulate_chunk(p, substeps, state_, base);
            const int end = std::min(base + kLanes, num_envs_);
            for (int i = base; i < base + kLanes; ++i) {
              float r = events_and_reward(cfg_, p, state_, i);
              if (i >= end) {  // padding lanes: keep them alive and finite, never report them
                if (state_.events[i] &
                    (kEventGoal | kEventBehindStriker | kEventStopped | kEventTimeout)) {
                  state_.episode[i] += 1;
                  spawn(cfg_, seed_, state_, i, has_ball_start_ ? &ball_start_ : nullptr);
                }
                continue;
              }
              uint8_t ev = uint8_t(state_.events[i]);
              bool term = ev & (kEventGoal | kEventBehindStriker | kEventStopped);
              bool trunc = ev & kEventTimeout;
              if (out.reward[int(Role::striker)]) out.reward[int(Role::striker)][i] = r;
              // zero-sum: the goalkeeper's reward is exactly the negative, terminal events included
              if (out.reward[int(Role::goalkeeper)]) out.reward[int(Role::goalkeeper)][i] = -r;
              if (out.terminated) out.terminated[i] = term;
              if (out.truncated) out.truncated[i] = trunc;
              if (out.events) out.events[i] = ev;
              if (term || trunc) {
                if (out.final_snapshots) out.final_snapshots[i] = snapshot(i);
                for (int role = 0; role < kNumRoles; ++role)
                  if (out.final_obs[role])
                    write_observation_row(Role(role), i,
                                          out.final_obs[role] + size_t(i) * obs_dim_[role]);
                state_.episode[i] += 1;
                spawn(cfg_, seed_, state_, i, has_ball_start_ ? &ball_start_ : nullptr);
              }
              for (int role = 0; role < kNumRoles; ++role)
                if (out.obs[role])
                  write_observation_row(Role(role), i, out.obs[role] + size_t(i) * obs_dim_[role]);
            }
          }
        });
  });
}

// --- observations -----------------------------------------------------------------------

void BatchEnv::write_observation_row(Role role, int i, float* o) const {
  const TableDesc& t = cfg_.table;
  const StepParams& p = impl_->params;
  auto rod_values = [&](Role r, float*& dst) {
    const RodState& rs = state_.rod[int(r)];
    float travel = t.rod(r).travel;
    bool present = p.figures[int(r)] > 0;
    constexpr float kInvPi = 0.318309886f;
    *dst++ = present && travel > 0 ? rs.lateral[i] / travel : 0.0f;
    *dst++ = present ? rs.angle[i] * kInvPi : 0.0f;
    *dst++ = present ? rs.lateral_vel[i] / t.lateral_speed : 0.0f;
    *dst++ = present ? rs.angular_vel[i] / t.angular_speed : 0.0f;
  };
  const RodState& own = state_.rod[int(role)];
  for (Channel c : impl_->channels) {
    switch (c) {
      case Channel::own_rod:
        rod_values(role, o);
        break;
      case Channel::player_positions:
        for (float off : t.rod(role).figure_offsets) *o++ = encode_ball_z(t, off + own.lateral[i]);
        break;
      case Channel::ball: {
        float vc = t.ball_velocity_clip;
        *o++ = encode_ball_x(t, state_.px[i]);
        *o++ = encode_ball_z(t, state_.pz[i]);
        *o++ = std::clamp(state_.vx[i], -vc, vc) / vc;
        *o++ = std::clamp(state_.vz[i], -vc, vc) / vc;
        break;
      }
      case Channel::contact:
        *o++ = own.contact[i] > 0 ? 1.0f : 0.0f;
        break;
      case Channel::in_range:
        *o++ = std::fabs(state_.px[i] - t.rod(role).x) <= p.reach + p.figure_radius + p.r ? 1.0f
                                                                                          : 0.0f;
        break;
      case Channel::opponent:
        rod_values(other(role), o);
        break;
    }
  }
}

void BatchEnv::write_observations(Role r, float* obs) const {
  for (int i = 0; i < num_envs_; ++i)
    write_observation_row(r, i, obs + size_t(i) * obs_dim_[int(r)]);
}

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

}  // namespace foos
