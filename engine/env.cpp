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
#include <cfloat>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "engine/randomize.h"
#include "engine/rewards.h"
#include "engine/sensors.h"
#include "engine/step_params.h"
#include "kernels/physics.h"
#include "kernels/rng.h"
#include "kernels/transpose.h"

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
  p.half_width = t.half_width();
  p.field_length = t.field_length;
  p.ceiling = t.wall_height;
  p.goal_half_width = 0.5f * t.goal_width;
  p.goal_height = t.goal_height;
  p.ramp_height = t.ramp_height;
  p.ramp_slope = t.ramp_height / t.ramp_length;
  p.ramp_length = t.ramp_length;
  p.ramp_inv_norm = 1.0f / std::sqrt(1.0f + p.ramp_slope * p.ramp_slope);
  p.rod_height = t.rod_height;
  p.reach = t.figure_reach;
  p.figure_radius = t.figure_radius;
  // the constants a lane may have of its own (randomize): one derivation for both
  const kernels::LaneParams<float> k = lane_params(physics_values(t), p.h);
  p.roll_dv = k.roll_dv;
  p.wall_e = k.wall_e;
  p.wall_mu = k.wall_mu;
  p.field_mu = k.field_mu;
  p.field_mu_static = k.field_mu_static;
  p.figure_e = k.figure_e;
  p.figure_mu = k.figure_mu;
  p.restitution_threshold = t.restitution_threshold;
  p.slop = t.contact_slop;
  p.baumgarte = t.contact_baumgarte;
  p.rest_speed = t.rest_speed;
  p.nip_cos = k.nip_cos;
  p.nip_cos_wall = k.nip_cos_wall;
  p.pinch_mu = k.pinch_mu;
  p.iterations = t.solver_iterations;
  p.lever_pad = 1.41421357f * t.ball_radius;
  p.cull_contacts = true;
  for (Role r : {Role::goalkeeper, Role::striker}) {
    const RodDesc& rod = t.rod(r);
    int i = int(r);
    p.rod_x[i] = rod.x;
    p.travel[i] = rod.travel;
    bool present = r == Role::striker || cfg.goalkeeper_present;
    p.figures[i] = present ? int(rod.figure_offsets.size()) : 0;
    for (size_t f = 0; f < rod.figure_offsets.size(); ++f) p.figure_z[i][f] = rod.figure_offsets[f];
  }
  p.lat_speed = k.lat_speed;
  p.lat_dv = k.lat_dv;
  p.ang_speed = k.ang_speed;
  p.ang_dv = k.ang_dv;
  p.commands_at_limit = cfg.randomize.command_scale == CommandScale::limit;
  return p;
}

namespace {

int channel_dim(const EnvConfig& cfg, Role r, Channel c) {
  switch (c) {
    case Channel::own_rod:
    case Channel::ball:
    case Channel::opponent:
    case Channel::motors:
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
  bool randomized = false;  // some lane may have parameters of its own (cfg.randomize)
  bool sensors = false;     // the camera and actuator pipeline runs (cfg.sensors)
  explicit Impl(int threads) : arena(threads > 0 ? threads : tbb::task_arena::automatic) {}
};

int observation_dim(const EnvConfig& cfg, Role r) {
  validate(cfg, "config");
  int d = 0;
  for (Channel c : cfg.effective_channels()) d += channel_dim(cfg, r, c);
  return d;
}

BatchEnv::BatchEnv(const EnvConfig& cfg, int num_envs, uint64_t seed, int threads, int first_env,
                   int env_period)
    : cfg_(cfg), num_envs_(num_envs), first_env_(first_env), env_period_(env_period), seed_(seed) {
  validate(cfg_, "config");
  if (first_env < 0 || int64_t(first_env) + num_envs > (int64_t(1) << 31))
    throw std::invalid_argument(fmt::format(
        "BatchEnv: first_env {} must be >= 0 with first_env + num_envs < 2^31", first_env));
  if (env_period < 0)
    throw std::invalid_argument(
        fmt::format("BatchEnv: env_period must be >= 0 (0: none), got {}", env_period));
  if (num_envs < 1)
    throw std::invalid_argument(
        fmt::format("BatchEnv: need at least 1 environment, got {}", num_envs));
  if (threads < 0)
    throw std::invalid_argument(fmt::format("BatchEnv: threads must be >= 0, got {}", threads));
  // a batch smaller than one wide chunk steps narrow chunks (the same bits, less padding)
  chunk_lanes_ = num_envs < kLanes ? lanes::kNarrowLanes : kLanes;
  padded_ = (num_envs + chunk_lanes_ - 1) / chunk_lanes_ * chunk_lanes_;
  game_spawns_.assign(size_t(padded_), cfg_.table.game_spawns);
  impl_ = std::make_unique<Impl>(threads);
  impl_->params = make_step_params(cfg_);
  impl_->channels = cfg_.effective_channels();
  impl_->randomized = cfg_.randomize.any();
  impl_->sensors = cfg_.sensors.any();
  for (Role r : {Role::goalkeeper, Role::striker}) obs_dim_[int(r)] = observation_dim(cfg_, r);
  state_.resize(padded_);
  if (impl_->sensors) state_.sensor.resize(padded_);
  reset(nullptr, nullptr);
}

BatchEnv::~BatchEnv() = default;

int BatchEnv::threads() const {
  return impl_->arena.max_concurrency();
}

// Start state of environment `lane` (numbered `id` for its random stream) for its current
// episode number (domain.md, "Episodes"): at rest on a spawn line, rods centred and
// upright; the episode's own parameters drawn (randomize, sensors) and the camera's first
// frame taken. In the game the side alternates with the episode number: even episodes in front
// of the striker (Fig. 2), odd ones in front of the goalkeeper on its wider line (Fig. 9).
// `rule` is the lane's spawn rule (the table's game_spawns unless set_game_spawns changed it).
static void spawn(const EnvConfig& cfg, uint64_t seed, BatchState& s, int lane, uint32_t id,
                  const BallStart* fixed, GameSpawns rule) {
  const TableDesc& t = cfg.table;
  auto u = kernels::philox(seed, kernels::kStreamSpawn, id, s.episode[lane], 0);
  float x, z;
  const bool keeper_side =
      cfg.task == Task::game &&
      (rule == GameSpawns::alternate ? s.episode[lane] % 2 == 1 : rule == GameSpawns::goalkeeper);
  if (keeper_side) {
    x = t.goalkeeper.x + t.goalkeeper_spawn_distance;
    z = (2.0f * kernels::u01(u[0]) - 1.0f) * t.goalkeeper_spawn_line();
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
    r.cmd_lateral[lane] = r.cmd_angular[lane] = r.contact[lane] = r.possession[lane] = 0.0f;
  }
  s.episode_step[lane] = 0;
  s.rest_time[lane] = 0.0f;
  s.potential[lane] = striker_potential(t, cfg.reward, cfg.task, s.px[lane], s.pz[lane]);
  draw_episode(cfg, seed, id, s.episode[lane], s.params, lane);
  if (cfg.sensors.any()) sensor_spawn(cfg, seed, id, s, lane);
}

void BatchEnv::reset(float* obs_goalkeeper, float* obs_striker) {
  for (int i = 0; i < padded_; ++i) {
    state_.episode[i] = 0;
    state_.events[i] = 0;
    spawn(cfg_, seed_, state_, i, env_id(i), has_ball_start_ ? &ball_start_ : nullptr,
          game_spawns_[size_t(i)]);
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
  const int nbins = cfg_.action_bins, c = (nbins - 1) / 2;
  // check every bin first (a vectorisable pass), then convert
  uint32_t bad = 0;
  for (int j = 0; j < 2 * count; ++j) bad |= uint32_t(bins[j]) >= uint32_t(nbins);
  if (bad)
    for (int j = 0; j < 2 * count; ++j)
      if (bins[j] < 0 || bins[j] >= nbins)
        throw std::invalid_argument(fmt::format(
            "{} action for environment {}, axis {} ({}): bin {} outside [0, {}]", role_name(r),
            begin + j / 2, j % 2, j % 2 == 0 ? "lateral" : "angular", bins[j], nbins - 1));
  RodState& rod = state_.rod[int(r)];
  float* lat = &rod.cmd_lateral[begin];
  float* ang = &rod.cmd_angular[begin];
  for (int i = 0; i < count; ++i) {  // bin k -> (k - 5) / 5 for 11 bins
    lat[i] = float(bins[2 * i] - c) / float(c);
    ang[i] = float(bins[2 * i + 1] - c) / float(c);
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
  // check every value first (a vectorisable pass: NaN and +-inf fail |v| <= FLT_MAX)
  uint32_t bad = 0;
  for (int j = 0; j < 2 * count; ++j) bad |= !(std::fabs(commands[j]) <= FLT_MAX);
  if (bad)
    for (int j = 0; j < 2 * count; ++j)
      if (!std::isfinite(commands[j]))
        throw std::invalid_argument(fmt::format(
            "{} action for environment {}, axis {} ({}) is {}; actions must be finite",
            role_name(r), begin + j / 2, j % 2, j % 2 == 0 ? "lateral" : "angular", commands[j]));
  RodState& rod = state_.rod[int(r)];
  float* lat = &rod.cmd_lateral[begin];
  float* ang = &rod.cmd_angular[begin];
  for (int i = 0; i < count; ++i) {
    lat[i] = std::clamp(commands[2 * i], -1.0f, 1.0f);
    ang[i] = std::clamp(commands[2 * i + 1], -1.0f, 1.0f);
  }
}

// --- physics of one chunk ---------------------------------------------------------------

// randomized: the lanes' own parameters (s.params), else the table's; sensors: the commands
// acting now (s.sensor.acting, action latency), else those given.
template <int N>
static void simulate_chunk(const StepParams& p, int substeps, bool randomized, bool sensors,
                           BatchState& s, int base) {
  using F = typename lanes::Vec<N>::F;
  auto load = [base](const LaneF& a) { return lanes::load<F>(&a[base]); };
  using lanes::store;
  BallLanes<F> b{load(s.px), load(s.py), load(s.pz), load(s.vx), load(s.vy),
                 load(s.vz), load(s.wx), load(s.wy), load(s.wz)};
  RodLanes<F> rods[kernels::kRods];
  for (int r = 0; r < kernels::kRods; ++r) {
    const RodState& rs = s.rod[r];
    const LaneF& cmd_lat = sensors ? s.sensor.acting[r][0] : rs.cmd_lateral;
    const LaneF& cmd_ang = sensors ? s.sensor.acting[r][1] : rs.cmd_angular;
    rods[r] = {load(rs.lateral), load(rs.lateral_vel), load(rs.angle),       load(rs.angular_vel),
               load(cmd_lat),    load(cmd_ang),        lanes::splat<F>(0.0f)};
  }
  kernels::LaneParams<F> k;
  if (randomized) {
    const EpisodeParams& e = s.params;
    k = {load(e.field_mu),     load(e.field_mu_static), load(e.wall_e),    load(e.wall_mu),
         load(e.figure_e),     load(e.figure_mu),       load(e.roll_dv),   load(e.nip_cos),
         load(e.nip_cos_wall), load(e.pinch_mu),        load(e.lat_speed), load(e.lat_dv),
         load(e.ang_speed),    load(e.ang_dv)};
  } else {
    k = kernels::LaneParams<F>::of_table(p);
  }
  for (int i = 0; i < substeps; ++i) kernels::substep(p, k, b, rods);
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

template <class I>
static I bit_if(I m, int bit) {
  return m & bit;
}

// The first `rows` lanes of a chunk's values into a caller's per-environment buffer
// (nothing when the caller did not ask for it).
template <class F>
static void write_chunk(float* dst, int base, int rows, F v) {
  if (!dst) return;
  if (rows == lanes::lanes_of<F>)
    lanes::store(dst + base, v);
  else
    for (int l = 0; l < rows; ++l) dst[base + l] = v[l];
}
template <class I>
static void write_bytes(uint8_t* dst, int base, int rows, I v) {
  if (!dst) return;
  typedef uint8_t Bytes __attribute__((vector_size(lanes::lanes_of<I>)));
  Bytes bytes = __builtin_convertvector(v, Bytes);
  std::memcpy(dst + base, &bytes, size_t(rows));
}
template <class I>
static void write_flags(uint8_t* dst, int base, int rows, I m) {
  write_bytes(dst, base, rows, I(m & 1));  // a mask lane is -1 or 0
}

// Can rod r reach the ball where it lies? Within its x reach (foot tip plus both radii) and
// laterally within some figure's span of travel; never when the rod is absent.
template <class F>
static lanes::Mask<F> rod_reaches(const StepParams& p, int r, F px, F pz) {
  using lanes::mand;
  using lanes::mor;
  using lanes::vabs;
  lanes::Mask<F> lateral = lanes::Mask<F>{} != 0;  // all false
  const float reach = p.reach + p.figure_radius + p.r;
  for (int f = 0; f < p.figures[r]; ++f)
    lateral = mor(lateral, vabs(pz - p.figure_z[r][f]) <= p.travel[r] + p.figure_radius + p.r);
  return mand(vabs(px - p.rod_x[r]) <= reach, lateral);
}

// Events and the striker's reward of a chunk after its physics (paper eq. 5), lane-parallel:
// the shaping F = gamma psi(s') - psi(s) on a live step; on a terminal one the event's reward
// in its place (TerminalShaping::paper) or the event's reward - psi(s) (invariant). Updates
// the chunk's bookkeeping (rest time, possession times, episode step, potential, event bits)
// and returns the reward.
template <int N>
static typename lanes::Vec<N>::F chunk_events(const EnvConfig& cfg, const StepParams& p,
                                              int max_steps, BatchState& s, int base) {
  using F = typename lanes::Vec<N>::F;
  using I = typename lanes::Vec<N>::I;
  using lanes::mand;
  using lanes::mnot;
  using lanes::mor;
  using lanes::select;
  using lanes::splat;
  using lanes::store;
  auto load = [base](const LaneF& a) { return lanes::load<F>(&a[base]); };
  const TableDesc& t = cfg.table;
  const F px = load(s.px), pz = load(s.pz);
  const F vx = load(s.vx), vy = load(s.vy), vz = load(s.vz);
  I ev = bit_if(I(load(s.rod[int(Role::striker)].contact) > 0.0f), kEventContactStriker) |
         bit_if(I(load(s.rod[int(Role::goalkeeper)].contact) > 0.0f), kEventContactGoalkeeper);
  I goal = px < -t.ball_radius;
  I behind = px > t.striker.x + t.behind_margin;
  I live = mand(mnot(goal), mnot(behind));
  // possession: the time the ball has stayed within each rod's reach; past the limit the rod
  // that holds it fouls (the rods' reaches do not overlap: validate())
  I reachable = I{} != 0;  // all false
  I foul[kNumRoles];
  for (int r = 0; r < kNumRoles; ++r) {
    const I in_reach = rod_reaches(p, r, px, pz);
    reachable = mor(reachable, in_reach);
    const F held = select(in_reach, load(s.rod[r].possession) + t.dt(), splat<F>(0.0f));
    store(&s.rod[r].possession[base], held);
    foul[r] = t.possession_limit > 0.0f ? mand(live, I(held >= t.possession_limit)) : I{} != 0;
  }
  const I fouled = mor(foul[0], foul[1]);
  F speed = lanes::vsqrt(vx * vx + vy * vy + vz * vz);
  I still = mand(I(speed < t.rest_speed), mnot(reachable));
  F rest_time = select(still, load(s.rest_time) + t.dt(), splat<F>(0.0f));
  store(&s.rest_time[base], rest_time);
  I stopped = mand(live, I(rest_time >= t.rest_time));  // out of reach: never with a foul
  I step = lanes::load<I>(&s.episode_step[base]) + 1;
  lanes::store(&s.episode_step[base], step);
  I timeout = mand(mand(mand(live, mnot(stopped)), mnot(fouled)), I(step >= max_steps));
  const RewardDesc& rw = cfg.reward;
  F psi_next = striker_potential(t, rw, cfg.task, px, pz);
  F shaping = rw.shaping_gamma * psi_next - load(s.potential);
  F event = splat<F>(0.0f);  // the terminal event's reward (a stop's is 0)
  event = select(goal, splat<F>(rw.goal), event);
  event = select(behind, splat<F>(rw.behind_striker), event);
  event = select(foul[int(Role::striker)], splat<F>(rw.striker_foul), event);
  event = select(foul[int(Role::goalkeeper)], splat<F>(rw.goalkeeper_foul), event);
  F reward;
  if (rw.terminal_shaping == TerminalShaping::invariant)  // psi(terminal) = 0
    reward = select(mor(mnot(live), mor(stopped, fouled)), event - load(s.potential), shaping);
  else  // eq. 5: the event replaces F; a stop keeps it
    reward = select(mor(mnot(live), fouled), event, shaping);
  ev = ev | bit_if(goal, kEventGoal) | bit_if(behind, kEventBehindStriker) |
       bit_if(stopped, kEventStopped) | bit_if(timeout, kEventTimeout) |
       bit_if(foul[int(Role::striker)], kEventStrikerFoul) |
       bit_if(foul[int(Role::goalkeeper)], kEventGoalkeeperFoul);
  store(&s.potential[base], psi_next);
  lanes::store(&s.events[base], ev);
  return reward;
}

void BatchEnv::step(const StepOutputs& out) {
  if (chunk_lanes_ == kLanes)
    step_chunks<kLanes>(out);
  else
    step_chunks<lanes::kNarrowLanes>(out);
}

template <int N>
void BatchEnv::step_chunks(const StepOutputs& out) {
  using F = typename lanes::Vec<N>::F;
  using I = typename lanes::Vec<N>::I;
  const StepParams& p = impl_->params;
  const int nchunks = padded_ / N;
  const int substeps = cfg_.table.substeps;
  const int max_steps = cfg_.table.max_episode_steps();
  const bool randomized = impl_->randomized, sensors = impl_->sensors;
  auto chunks = [&](const tbb::blocked_range<int>& range) {
    for (int chunk = range.begin(); chunk != range.end(); ++chunk) {
      const int base = chunk * N;
      const int rows = std::min(N, num_envs_ - base);  // the rest is padding
      if (sensors) sensor_commands(state_, base, N);
      simulate_chunk<N>(p, substeps, randomized, sensors, state_, base);
      F reward = chunk_events<N>(cfg_, p, max_steps, state_, base);
      if (sensors) sensor_frames(cfg_, seed_, first_env_, env_period_, state_, base, N);
      I ev = lanes::load<I>(&state_.events[base]);
      write_chunk(out.reward[int(Role::striker)], base, rows, reward);
      // zero-sum: the goalkeeper's reward is exactly the negative, terminal events included
      write_chunk(out.reward[int(Role::goalkeeper)], base, rows, F(-reward));
      write_flags(out.terminated, base, rows, I((ev & kTerminalEvents) != 0));
      write_flags(out.truncated, base, rows, I((ev & int(kEventTimeout)) != 0));
      write_bytes(out.events, base, rows, ev);
      // Ended episodes (a few lanes per step): final snapshot and observation, then the
      // auto-reset. Padding lanes reset too (kept alive and finite) but are never reported.
      if (lanes::any_lane(I((ev & kEndEvents) != 0)))
        for (int l = 0; l < N; ++l) {
          if (!(ev[l] & kEndEvents)) continue;
          const int i = base + l;
          if (l < rows) {
            if (out.final_snapshots) out.final_snapshots[i] = snapshot(i);
            for (int role = 0; role < kNumRoles; ++role)
              if (out.final_obs[role])
                write_observation_row(Role(role), i,
                                      out.final_obs[role] + size_t(i) * obs_dim_[role]);
          }
          state_.episode[i] += 1;
          spawn(cfg_, seed_, state_, i, env_id(i), has_ball_start_ ? &ball_start_ : nullptr,
                game_spawns_[size_t(i)]);
        }
      for (int role = 0; role < kNumRoles; ++role)
        if (out.obs[role]) write_observation_chunk<N>(Role(role), base, rows, out.obs[role]);
    }
  };
  // A grain of kGrain chunks per task; a batch of one grain runs on the calling thread
  // (entering the arena costs more than stepping a few environments).
  constexpr int kGrain = 4;
  if (nchunks <= kGrain)
    chunks(tbb::blocked_range<int>(0, nchunks));
  else
    impl_->arena.execute(
        [&] { tbb::parallel_for(tbb::blocked_range<int>(0, nchunks, kGrain), chunks); });
}

// --- observations -----------------------------------------------------------------------

// The widest observation: own rod 4, player positions kMaxFigures, ball 4, contact 1,
// in range 1, opponent 4, motors 4 (channels are listed at most once).
constexpr int kMaxObsDim = 4 + kMaxFigures + 4 + 1 + 1 + 4 + 4;

// The observation of `role`, feature by feature, in channel order (domain.md,
// "Observations"), for one environment (F = float) or a chunk (F = FloatW): `get` reads a
// state array at the environment or the chunk, `emit` takes the next feature. One
// definition serves both, so a chunk's rows equal the rows written one by one, bit for bit.
// With sensors the ball is the camera's frame (s.sensor.seen), else the simulator's.
template <class F, class Get, class Emit>
static void observation_features(const EnvConfig& cfg, const StepParams& p, bool sensors,
                                 const std::vector<Channel>& channels, const BatchState& s,
                                 Role role, Get get, Emit emit) {
  using lanes::select;
  using lanes::splat;
  const TableDesc& t = cfg.table;
  const F zero = splat<F>(0.0f), one = splat<F>(1.0f);
  auto rod_values = [&](Role r) {
    const RodState& rs = s.rod[int(r)];
    const float travel = t.rod(r).travel;
    if (p.figures[int(r)] == 0) {  // an absent rod reads as centred and still
      for (int k = 0; k < 4; ++k) emit(zero);
      return;
    }
    constexpr float kInvPi = 0.318309886f;
    emit(travel > 0 ? get(rs.lateral) / travel : zero);
    emit(get(rs.angle) * kInvPi);
    emit(get(rs.lateral_vel) / t.lateral_speed);
    emit(get(rs.angular_vel) / t.angular_speed);
  };
  const RodState& own = s.rod[int(role)];
  const LaneF& ball_x = sensors ? s.sensor.seen[0] : s.px;
  const LaneF& ball_z = sensors ? s.sensor.seen[1] : s.pz;
  const LaneF& ball_vx = sensors ? s.sensor.seen[2] : s.vx;
  const LaneF& ball_vz = sensors ? s.sensor.seen[3] : s.vz;
  for (Channel c : channels) {
    switch (c) {
      case Channel::own_rod:
        rod_values(role);
        break;
      case Channel::player_positions: {
        F lateral = get(own.lateral);
        for (float off : t.rod(role).figure_offsets) emit(encode_ball_z(t, off + lateral));
        break;
      }
      case Channel::ball: {
        const float vc = t.ball_velocity_clip;
        emit(encode_ball_x(t, get(ball_x)));
        emit(encode_ball_z(t, get(ball_z)));
        emit(lanes::vclamp(get(ball_vx), -vc, vc) / vc);
        emit(lanes::vclamp(get(ball_vz), -vc, vc) / vc);
        break;
      }
      case Channel::contact:
        emit(select(get(own.contact) > 0.0f, one, zero));
        break;
      case Channel::in_range:
        emit(select(lanes::vabs(get(ball_x) - t.rod(role).x) <= p.reach + p.figure_radius + p.r,
                    one, zero));
        break;
      case Channel::opponent:
        rod_values(other(role));
        break;
      case Channel::motors: {
        // the episode's servo limits (randomize), each over the table's minus 1: 0 on the
        // nominal table, exactly (the lanes then hold the table's values)
        const EpisodeParams& e = s.params;
        emit(get(e.lat_speed) / p.lat_speed - one);
        emit(get(e.lat_dv) / p.lat_dv - one);
        emit(get(e.ang_speed) / p.ang_speed - one);
        emit(get(e.ang_dv) / p.ang_dv - one);
        break;
      }
    }
  }
}

void BatchEnv::write_observation_row(Role role, int i, float* o) const {
  observation_features<float>(
      cfg_, impl_->params, impl_->sensors, impl_->channels, state_, role,
      [i](const LaneF& a) { return a[i]; }, [&o](float v) { *o++ = v; });
}

// Rows [base, base + rows) of role's observations: the features of the chunk lane-parallel,
// then transposed into the caller's row-major [E][obs_dim] buffer.
template <int N>
void BatchEnv::write_observation_chunk(Role role, int base, int rows, float* obs) const {
  using F = typename lanes::Vec<N>::F;
  const int dim = obs_dim_[int(role)];
  alignas(64) float features[kMaxObsDim][N];
  int k = 0;
  observation_features<F>(
      cfg_, impl_->params, impl_->sensors, impl_->channels, state_, role,
      [base](const LaneF& a) { return lanes::load<F>(&a[base]); },
      [&](F v) { lanes::store(features[k++], v); });
  kernels::tile_to_rows<N>(&features[0][0], dim, rows, obs + size_t(base) * dim);
}

void BatchEnv::write_observations(Role r, float* obs) const {
  for (int base = 0; base < num_envs_; base += chunk_lanes_) {
    const int rows = std::min(chunk_lanes_, num_envs_ - base);
    if (chunk_lanes_ == kLanes)
      write_observation_chunk<kLanes>(r, base, rows, obs);
    else
      write_observation_chunk<lanes::kNarrowLanes>(r, base, rows, obs);
  }
}

void BatchEnv::set_physics(int env, const std::array<float, kNumRandomParams>& values) {
  if (env < 0 || env >= num_envs_)
    throw std::invalid_argument(
        fmt::format("set_physics: environment {} outside the batch of {}", env, num_envs_));
  // each value inside its key's limits (a limit itself as the float it reads as)
  for (int k = 0; k < kNumRandomParams; ++k) {
    const auto [lo, hi] = random_param_limits(RandomParam(k));
    const float v = values[k];
    if (!(v >= float(lo) && v <= float(hi)))
      throw std::invalid_argument(fmt::format("set_physics: {} = {} outside its key's [{}, {}]",
                                              random_param_name(RandomParam(k)), v, lo, hi));
  }
  store_lane_params(lane_params(values, cfg_.table.substep_dt()), state_.params, env);
  impl_->randomized = true;  // the chunks read every lane's own values from now on
}

void BatchEnv::set_ball_start(const BallStart& start) {
  for (int k = 0; k < 3; ++k)
    for (auto [what, v] : {std::pair{"position", start.pos[k]}, {"velocity", start.vel[k]}})
      if (!std::isfinite(v))
        throw std::invalid_argument(fmt::format(
            "ball start: {} component {} is {}; give finite numbers", what, "xyz"[k], v));
  ball_start_ = start;
  has_ball_start_ = true;
}

void BatchEnv::set_game_spawns(int begin, int count, GameSpawns rule) {
  if (begin < 0 || count < 0 || begin + count > num_envs_)
    throw std::invalid_argument(
        fmt::format("set_game_spawns: environments [{}, {}) outside the batch of {}", begin,
                    begin + count, num_envs_));
  std::fill_n(game_spawns_.begin() + begin, count, rule);
}

}  // namespace foos
