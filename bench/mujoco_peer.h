// The MuJoCo peer of foos bench sim: the same table (bench/table.xml), the same sub-step,
// one mjData per environment, the same threads (oneTBB over environments).
#pragma once

#include "engine/table.h"

namespace foos::bench {

bool mujoco_available();
// Median environment steps per second (one step = substeps mj_step calls) with random
// commands for both rods, like measure_foos in cli/cmd_bench_sim.cpp.
double mujoco_env_steps_per_s(const EnvConfig& cfg, int envs, int threads, double seconds,
                              int repeats);

}  // namespace foos::bench
