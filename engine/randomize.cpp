#include "engine/randomize.h"

#include <algorithm>
#include <cmath>

#include "kernels/rng.h"

namespace foos {

std::pair<double, double> random_param_limits(RandomParam p) {
  switch (p) {
    case RandomParam::wall_restitution:
    case RandomParam::figure_restitution:
      return {0, 1};
    case RandomParam::rolling_deceleration:
      return {0, 50};
    case RandomParam::lateral_speed:
      return {0.01, 100};
    case RandomParam::lateral_accel:
      return {0.01, 1e5};
    case RandomParam::angular_speed:
      return {0.01, 1e4};
    case RandomParam::angular_accel:
      return {0.01, 1e7};
    default:
      return {0, 5};  // friction coefficients
  }
}

PhysicsValues physics_values(const TableDesc& t) {
  PhysicsValues v;
  for (int k = 0; k < kNumRandomParams; ++k) v[k] = t.*random_param_member(RandomParam(k));
  return v;
}

kernels::LaneParams<float> lane_params(const PhysicsValues& v, float h) {
  auto at = [&](RandomParam p) { return v[int(p)]; };
  const float field_static = at(RandomParam::field_static_friction);
  const float wall_mu = at(RandomParam::wall_friction);
  const float figure_mu = at(RandomParam::figure_friction);
  kernels::LaneParams<float> k;
  k.field_mu = at(RandomParam::field_friction);
  k.field_mu_static = field_static;
  k.wall_e = at(RandomParam::wall_restitution);
  k.wall_mu = wall_mu;
  k.figure_e = at(RandomParam::figure_restitution);
  k.figure_mu = figure_mu;
  k.roll_dv = at(RandomParam::rolling_deceleration) * h;
  // the nip angles 2 atan(mu) of the smaller static coefficient (kernels: pin_rod, nipped)
  k.nip_cos = std::cos(2.0f * std::atan(std::min(field_static, figure_mu)));
  k.nip_cos_wall = std::cos(2.0f * std::atan(std::min(wall_mu, figure_mu)));
  k.pinch_mu = std::min({field_static, wall_mu, figure_mu});
  k.lat_speed = at(RandomParam::lateral_speed);
  k.lat_dv = at(RandomParam::lateral_accel) * h;
  k.ang_speed = at(RandomParam::angular_speed);
  k.ang_dv = at(RandomParam::angular_accel) * h;
  return k;
}

namespace {

// The 16 uniforms of an episode: 4 Philox blocks of (seed, randomize, id, episode, block).
struct EpisodeUniforms {
  float u[16];
  EpisodeUniforms(uint64_t seed, uint32_t id, uint32_t episode) {
    for (uint32_t b = 0; b < 4; ++b) {
      auto x = kernels::philox(seed, kernels::kStreamRandomize, id, episode, b);
      for (int j = 0; j < 4; ++j) u[4 * b + j] = kernels::u01(x[j]);
    }
  }
};

float uniform(const DrawRange& r, float u) {
  return r.fixed() ? r.lo : r.lo + (r.hi - r.lo) * u;
}
// An integer of [lo, hi], each equally likely.
int32_t uniform_int(const DrawRange& r, float u) {
  const int32_t lo = int32_t(r.lo), n = int32_t(r.hi) - lo + 1;
  return lo + std::min(n - 1, int32_t(u * float(n)));
}

// Uniforms 0..10 go to the physics in RandomParam order, 11..15 to the sensors.
constexpr int kSensorUniforms = kNumRandomParams;
static_assert(kNumRandomParams + 5 <= 16, "an episode draws 16 uniforms");

}  // namespace

PhysicsValues draw_physics(const EnvConfig& cfg, uint64_t seed, uint32_t id, uint32_t episode) {
  PhysicsValues v = physics_values(cfg.table);
  if (!cfg.randomize.any()) return v;
  const EpisodeUniforms e(seed, id, episode);
  for (int k = 0; k < kNumRandomParams; ++k)
    if (cfg.randomize.on[k]) v[k] = uniform(cfg.randomize.range[k], e.u[k]);
  return v;
}

void store_lane_params(const kernels::LaneParams<float>& k, EpisodeParams& out, int lane) {
  out.field_mu[lane] = k.field_mu, out.field_mu_static[lane] = k.field_mu_static;
  out.wall_e[lane] = k.wall_e, out.wall_mu[lane] = k.wall_mu;
  out.figure_e[lane] = k.figure_e, out.figure_mu[lane] = k.figure_mu;
  out.roll_dv[lane] = k.roll_dv;
  out.nip_cos[lane] = k.nip_cos, out.nip_cos_wall[lane] = k.nip_cos_wall;
  out.pinch_mu[lane] = k.pinch_mu;
  out.lat_speed[lane] = k.lat_speed, out.lat_dv[lane] = k.lat_dv;
  out.ang_speed[lane] = k.ang_speed, out.ang_dv[lane] = k.ang_dv;
}

void draw_episode(const EnvConfig& cfg, uint64_t seed, uint32_t id, uint32_t episode,
                  EpisodeParams& out, int lane) {
  store_lane_params(lane_params(draw_physics(cfg, seed, id, episode), cfg.table.substep_dt()), out,
                    lane);
  const SensorDesc& d = cfg.sensors;
  if (!d.any()) {
    out.obs_latency[lane] = out.act_latency[lane] = 0;
    out.position_noise[lane] = out.velocity_noise[lane] = out.frame_drop[lane] = 0.0f;
    return;
  }
  const EpisodeUniforms e(seed, id, episode);
  const float* u = e.u + kSensorUniforms;
  out.obs_latency[lane] = uniform_int(d.observation_latency, u[0]);
  out.act_latency[lane] = uniform_int(d.action_latency, u[1]);
  out.position_noise[lane] = uniform(d.position_noise, u[2]);
  out.velocity_noise[lane] = uniform(d.velocity_noise, u[3]);
  out.frame_drop[lane] = uniform(d.frame_drop, u[4]);
}

}  // namespace foos
