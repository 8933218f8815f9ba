#include "engine/batch_state.h"

namespace foos {

void RodState::resize(int n) {
  visit(*this, [n](const char*, LaneF& a) { a.setZero(n); });
}

void EpisodeParams::resize(int n) {
  visit(*this, [n](const char*, auto& a) { a.setZero(n); });
}

void SensorState::resize(int n) {
  visit(*this, [n](const char*, auto& a) { a.setZero(n); });
}

// The sensor state keeps its size: BatchEnv allocates it when the config has sensors.
void BatchState::resize(int n) {
  padded = n;
  visit(*this, [n](const char*, auto& a) { a.setZero(n); });
  params.resize(n);
}

}  // namespace foos
