// The batch state: nothing but arrays, one lane per environment (like MuJoCo's mjData,
// for E environments at once). Every array has `padded` entries, a multiple of the chunk
// width (BatchEnv::chunk_lanes()); lanes past num_envs are simulated but never read.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "engine/table.h"

namespace foos {

using LaneF = Eigen::Array<float, Eigen::Dynamic, 1>;    // one float per environment
using LaneI = Eigen::Array<int32_t, Eigen::Dynamic, 1>;  // one int per environment
using LaneU = Eigen::Array<uint32_t, Eigen::Dynamic, 1>;

struct RodState {
  LaneF lateral;      // m, offset from the centred position, |lateral| <= travel
  LaneF lateral_vel;  // m/s
  LaneF angle;        // rad, wrapped to [-pi, pi); 0 = figures upright (feet down),
                      // positive rotates the feet towards +x (towards the striker end)
  LaneF angular_vel;  // rad/s
  LaneF cmd_lateral;  // command in [-1, 1] (fraction of lateral_speed)
  LaneF cmd_angular;  // command in [-1, 1] (fraction of angular_speed)
  LaneF contact;      // 1 if a figure of this rod touched the ball during the last step
  LaneF possession;   // s the ball has stayed within this rod's reach (the possession rule)
  void resize(int n);

  // Calls f(name, array) for every array above, in this order: the one list of the rod's
  // state (checkpoints, bit comparisons). A new array goes here and into kFields.
  template <class S, class F>
  static void visit(S& rod, F&& f) {
    f("lateral", rod.lateral), f("lateral_vel", rod.lateral_vel), f("angle", rod.angle);
    f("angular_vel", rod.angular_vel), f("cmd_lateral", rod.cmd_lateral);
    f("cmd_angular", rod.cmd_angular), f("contact", rod.contact);
    f("possession", rod.possession);
  }
  static constexpr int kFields = 8;
};
// A field added to the struct but not to visit() and kFields fails here, at compile time.
static_assert(sizeof(RodState) == RodState::kFields * sizeof(LaneF),
              "RodState: every array must be listed in RodState::visit and kFields");

// The constants each environment's current episode runs with: the kernels' LaneParams
// (kernels/physics.h) and the sensors' draws, one lane per environment. They are drawn at
// every spawn from the config's `randomize` and `sensors` intervals, keyed by (seed,
// environment, episode) (engine/randomize.cpp), so they are no state of their own:
// checkpoints leave them out, and import_state draws them again.
struct EpisodeParams {
  LaneF field_mu, field_mu_static, wall_e, wall_mu, figure_e, figure_mu;
  LaneF roll_dv;  // m/s, rolling_deceleration per sub-step
  LaneF nip_cos, nip_cos_wall, pinch_mu;
  LaneF lat_speed, lat_dv, ang_speed, ang_dv;  // m/s, m/s per sub-step, rad/s, rad/s per sub-step
  LaneI obs_latency, act_latency;              // control steps
  LaneF position_noise, velocity_noise;        // m, m/s (standard deviations)
  LaneF frame_drop;                            // probability
  void resize(int n);

  template <class S, class F>
  static void visit(S& p, F&& f) {
    f("field_mu", p.field_mu), f("field_mu_static", p.field_mu_static), f("wall_e", p.wall_e);
    f("wall_mu", p.wall_mu), f("figure_e", p.figure_e), f("figure_mu", p.figure_mu);
    f("roll_dv", p.roll_dv), f("nip_cos", p.nip_cos), f("nip_cos_wall", p.nip_cos_wall);
    f("pinch_mu", p.pinch_mu), f("lat_speed", p.lat_speed), f("lat_dv", p.lat_dv);
    f("ang_speed", p.ang_speed), f("ang_dv", p.ang_dv), f("obs_latency", p.obs_latency);
    f("act_latency", p.act_latency), f("position_noise", p.position_noise);
    f("velocity_noise", p.velocity_noise), f("frame_drop", p.frame_drop);
  }
  static constexpr int kFields = 19;
};
static_assert(sizeof(EpisodeParams) == EpisodeParams::kFields * sizeof(LaneF),
              "EpisodeParams: every array must be listed in EpisodeParams::visit and kFields");

// What the camera and the actuators hold from one step to the next (the `sensors` section,
// engine/sensors.cpp): the ring of the last kFrames camera frames of the ball (x, z, vx, vz
// as seen), the last frame that arrived and its step, the frame the observation shows, and
// the ring of the commands given in the last kFrames steps with the ones that act now.
// Allocated only when the config has sensors (SensorDesc::any); then it is state like the
// rest, in checkpoints and in the state hash.
struct SensorState {
  static constexpr int kFrames = kMaxLatency + 1;
  LaneF frame[kFrames][4];
  LaneF last_x, last_z;  // m, the last frame that arrived (the difference velocity's base)
  LaneI last_step;       // its episode step
  LaneF seen[4];         // the frame the observation shows: x, z, vx, vz
  LaneF given[kNumRoles][kFrames][2];  // commands as given, by episode step mod kFrames
  LaneF acting[kNumRoles][2];          // commands acting in this step
  void resize(int n);

  template <class S, class F>
  static void visit(S& s, F&& f) {
    for (int k = 0; k < kFrames; ++k)
      for (int c = 0; c < 4; ++c)
        f(("sensor.frame" + std::to_string(k) + "." + "xzuv"[c]).c_str(), s.frame[k][c]);
    f("sensor.last_x", s.last_x), f("sensor.last_z", s.last_z), f("sensor.last_step", s.last_step);
    for (int c = 0; c < 4; ++c) f((std::string("sensor.seen.") + "xzuv"[c]).c_str(), s.seen[c]);
    for (int r = 0; r < kNumRoles; ++r)
      for (int a = 0; a < 2; ++a) {
        const std::string rod = std::string("sensor.") + role_name(Role(r)) + ".";
        for (int k = 0; k < kFrames; ++k)
          f((rod + "given" + std::to_string(k) + "." + "la"[a]).c_str(), s.given[r][k][a]);
        f((rod + "acting." + "la"[a]).c_str(), s.acting[r][a]);
      }
  }
  static constexpr int kFields = kFrames * 4 + 3 + 4 + kNumRoles * (kFrames + 1) * 2;
};
static_assert(sizeof(SensorState) == SensorState::kFields * sizeof(LaneF),
              "SensorState: every array must be listed in SensorState::visit and kFields");

struct BatchState {
  int padded = 0;
  // ball
  LaneF px, py, pz;  // m, ball centre
  LaneF vx, vy, vz;  // m/s
  LaneF wx, wy, wz;  // rad/s, angular velocity
  RodState rod[kNumRoles];
  // episode bookkeeping
  LaneI episode_step;  // control steps since the episode started
  LaneU episode;    // episodes started in this environment (0-based); spawn side alternates with it
  LaneF rest_time;  // s the ball has been at rest out of reach
  LaneF potential;  // psi of the current state from the striker's view (eq. 1 or 8)
  LaneI events;     // Event bits of the last step
  EpisodeParams params;  // derived from (seed, environment, episode): not in visit()
  SensorState sensor;    // empty unless the config has sensors: visited by BatchEnv apart
  void resize(int n);

  // Calls f(name, array) for every array of the batch state, rods included (their names
  // are "rod.<role>.<field>"), like MuJoCo's MJDATA_POINTERS: the one list that checkpoints
  // and bit comparisons use. A new array goes here and into kFields.
  template <class S, class F>
  static void visit(S& s, F&& f) {
    f("px", s.px), f("py", s.py), f("pz", s.pz), f("vx", s.vx), f("vy", s.vy), f("vz", s.vz);
    f("wx", s.wx), f("wy", s.wy), f("wz", s.wz), f("rest_time", s.rest_time);
    f("potential", s.potential), f("episode_step", s.episode_step), f("episode", s.episode);
    f("events", s.events);
    for (int r = 0; r < kNumRoles; ++r) {
      const std::string prefix = std::string("rod.") + role_name(Role(r)) + ".";
      RodState::visit(s.rod[r], [&](const char* name, auto& a) { f((prefix + name).c_str(), a); });
    }
  }
  static constexpr int kFields = 14;  // arrays outside the rods
};
static_assert(sizeof(BatchState) ==
                  alignof(LaneF) * ((sizeof(int) + alignof(LaneF) - 1) / alignof(LaneF)) +
                      BatchState::kFields * sizeof(LaneF) + kNumRoles * sizeof(RodState) +
                      sizeof(EpisodeParams) + sizeof(SensorState),
              "BatchState: every array must be listed in BatchState::visit and kFields");

}  // namespace foos
