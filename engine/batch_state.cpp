#include "engine/batch_state.h"

namespace foos {

void RodState::resize(int n) {
  visit(*this, [n](const char*, LaneF& a) { a.setZero(n); });
}

void BatchState::resize(int n) {
  padded = n;
  visit(*this, [n](const char*, auto& a) { a.setZero(n); });
}

}  // namespace foos
