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
                      BatchState::kFields * sizeof(LaneF) + kNumRoles * sizeof(RodState),
              "BatchState: every array must be listed in BatchState::visit and kFields");

}  // namespace foos
