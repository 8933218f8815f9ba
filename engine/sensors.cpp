// The camera pipeline, one environment at a time (a few scalar operations per step; the
// random draws are keyed by (seed, environment, episode, step) like every other draw).
#include "engine/sensors.h"

#include <algorithm>
#include <cmath>

#include "kernels/rng.h"

namespace foos {

namespace {

constexpr int kFrames = SensorState::kFrames;

// Two independent standard normal values from two uniform words (Box-Muller):
// r = sqrt(-2 ln u1) with u1 in (0, 1], angle 2 pi u2.
void gaussian_pair(uint32_t a, uint32_t b, float& g0, float& g1) {
  const float u1 = 1.0f - kernels::u01(a);
  const float r = std::sqrt(-2.0f * std::log(u1));
  const float t = 6.28318531f * kernels::u01(b);
  g0 = r * std::cos(t);
  g1 = r * std::sin(t);
}

// The camera's frame of episode step t in lane i: the ball's x and z with the position
// noise, and its velocity, exact (with noise) or from the last frame that arrived. A lost
// frame (t > 0 only) repeats the one before. Then the observation's frame, t - latency.
void camera_frame(const EnvConfig& cfg, uint64_t seed, uint32_t id, BatchState& s, int i, int t) {
  SensorState& c = s.sensor;
  const EpisodeParams& p = s.params;
  const uint32_t episode = s.episode[i];
  const int slot = t % kFrames;
  const float sx = p.position_noise[i], sv = p.velocity_noise[i], drop = p.frame_drop[i];
  std::array<uint32_t, 4> u{};
  if (sx > 0.0f || drop > 0.0f)
    u = kernels::philox(seed, kernels::kStreamCamera, id, episode, uint32_t(t));
  if (t > 0 && drop > 0.0f && kernels::u01(u[2]) < drop) {
    const int prev = (t - 1) % kFrames;
    for (int k = 0; k < 4; ++k) c.frame[slot][k][i] = c.frame[prev][k][i];
  } else {
    float x = s.px[i], z = s.pz[i];
    if (sx > 0.0f) {
      float g0, g1;
      gaussian_pair(u[0], u[1], g0, g1);
      x += sx * g0;
      z += sx * g1;
    }
    float vx = s.vx[i], vz = s.vz[i];
    if (cfg.sensors.velocity == VelocityEstimate::difference && t > 0) {
      // the displacement since the last frame that arrived over the time between them
      const float elapsed = float(t - c.last_step[i]) * cfg.table.dt();
      vx = (x - c.last_x[i]) / elapsed;
      vz = (z - c.last_z[i]) / elapsed;
    } else if (sv > 0.0f && cfg.sensors.velocity == VelocityEstimate::exact) {
      auto w = kernels::philox(seed, kernels::kStreamCameraVelocity, id, episode, uint32_t(t));
      float g0, g1;
      gaussian_pair(w[0], w[1], g0, g1);
      vx += sv * g0;
      vz += sv * g1;
    }
    c.frame[slot][0][i] = x, c.frame[slot][1][i] = z;
    c.frame[slot][2][i] = vx, c.frame[slot][3][i] = vz;
    c.last_x[i] = x, c.last_z[i] = z, c.last_step[i] = t;
  }
  const int shown = std::max(t - p.obs_latency[i], 0) % kFrames;
  for (int k = 0; k < 4; ++k) c.seen[k][i] = c.frame[shown][k][i];
}

}  // namespace

void sensor_spawn(const EnvConfig& cfg, uint64_t seed, uint32_t id, BatchState& s, int lane) {
  camera_frame(cfg, seed, id, s, lane, 0);
}

void sensor_commands(BatchState& s, int base, int n) {
  SensorState& c = s.sensor;
  for (int i = base; i < base + n; ++i) {
    const int t = s.episode_step[i], delay = s.params.act_latency[i];
    for (int r = 0; r < kNumRoles; ++r) {
      const RodState& rod = s.rod[r];
      c.given[r][t % kFrames][0][i] = rod.cmd_lateral[i];
      c.given[r][t % kFrames][1][i] = rod.cmd_angular[i];
      for (int a = 0; a < 2; ++a)
        c.acting[r][a][i] = t >= delay ? c.given[r][(t - delay) % kFrames][a][i] : 0.0f;
    }
  }
}

void sensor_frames(const EnvConfig& cfg, uint64_t seed, int first_env, int env_period,
                   BatchState& s, int base, int n) {
  for (int i = base; i < base + n; ++i)
    camera_frame(cfg, seed, uint32_t(first_env + (env_period > 0 ? i % env_period : i)), s, i,
                 s.episode_step[i]);
}

}  // namespace foos
