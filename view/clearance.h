// The Embree check of the physics: how far the ball's surface is from the table's contact
// surfaces and from the figures (triangle meshes built from the same TableDesc), by
// closest-point queries (rtcPointQuery). A negative clearance is an overlap.
#pragma once

#include <embree3/rtcore.h>

#include <string>

#include "engine/env.h"
#include "view/mesh.h"

namespace foos {

struct Clearance {
  float table = 0;   // m, ball surface to the nearest contact surface (field, ramps, walls)
  float figure = 0;  // m, ball surface to the nearest figure mesh (+inf without figures)
};

class ClearanceChecker {
 public:
  explicit ClearanceChecker(const EnvConfig& cfg);
  ~ClearanceChecker();
  ClearanceChecker(const ClearanceChecker&) = delete;
  ClearanceChecker& operator=(const ClearanceChecker&) = delete;
  Clearance measure(const EnvSnapshot& s);

 private:
  EnvConfig cfg_;
  Mesh figure_local_;
  Mesh table_mesh_;
  RTCDevice device_ = nullptr;
  RTCScene table_ = nullptr;
};

}  // namespace foos
