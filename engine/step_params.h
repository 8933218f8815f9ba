// The sub-step constants the kernels use, derived from the table description.
#pragma once

#include "engine/table.h"
#include "kernels/physics.h"

namespace foos {

kernels::StepParams make_step_params(const EnvConfig& cfg);

}  // namespace foos
