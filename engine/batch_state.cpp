#include "engine/batch_state.h"

namespace foos {

void RodState::resize(int n) {
  for (LaneF* a :
       {&lateral, &lateral_vel, &angle, &angular_vel, &cmd_lateral, &cmd_angular, &contact})
    a->setZero(n);
}

void BatchState::resize(int n) {
  padded = n;
  for (LaneF* a : {&px, &py, &pz, &vx, &vy, &vz, &wx, &wy, &wz, &rest_time, &potential})
    a->setZero(n);
  for (auto& r : rod) r.resize(n);
  episode_step.setZero(n);
  episode.setZero(n);
  events.setZero(n);
}

}  // namespace foos
