#include "bench/mujoco_peer.h"

#include "bench/median_rate.h"

#include <fmt/core.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

#ifdef FOOS_HAVE_MUJOCO
#include <mujoco/mujoco.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "kernels/rng.h"
#endif

namespace foos::bench {

#ifdef FOOS_HAVE_MUJOCO
bool mujoco_available() {
  return true;
}

namespace {
long g_warnings = 0;
void count_warning(const char*) {
  ++g_warnings;
}  // counted, reported once, not printed per step
}  // namespace

double mujoco_env_steps_per_s(const EnvConfig& cfg, int envs, int threads, double seconds,
                              int repeats) {
  mju_user_warning = count_warning;
  char err[1000] = "";
  mjModel* m = mj_loadXML(FOOS_MUJOCO_MODEL, nullptr, err, sizeof err);
  if (!m)
    throw std::runtime_error(
        fmt::format("{}: MuJoCo could not load the model: {}", FOOS_MUJOCO_MODEL, err));
  m->opt.timestep = cfg.table.substep_dt();
  const int substeps = cfg.table.substeps;
  std::vector<mjData*> data(envs);
  for (auto& d : data) d = mj_makeData(m);
  const float limits[4] = {cfg.table.lateral_speed, cfg.table.angular_speed,
                           cfg.table.lateral_speed, cfg.table.angular_speed};
  tbb::task_arena arena(threads);
  long step_counter = 0;
  auto run = [&](long steps) {
    for (long s = 0; s < steps; ++s, ++step_counter) {
      arena.execute([&] {
        tbb::parallel_for(0, envs, [&](int i) {
          auto u = kernels::philox(11, 99, uint32_t(i), uint32_t(step_counter), 0);
          for (int a = 0; a < 4 && a < m->nu; ++a)
            data[i]->ctrl[a] = (2.0 * kernels::u01(u[a]) - 1.0) * limits[a];
          for (int k = 0; k < substeps; ++k) mj_step(m, data[i]);
          // keep the ball in play like the auto-reset does
          if (data[i]->qpos[0] < 0.0 || data[i]->qpos[0] > 0.45) mj_resetData(m, data[i]);
        });
      });
    }
  };
  double rate = median_rate(run, envs, seconds, repeats);
  if (g_warnings > 0)
    fmt::print(stderr, "bench: MuJoCo reported {} warnings (instabilities)\n", g_warnings);
  for (auto d : data) mj_deleteData(d);
  mj_deleteModel(m);
  return rate;
}
#else
bool mujoco_available() {
  return false;
}
double mujoco_env_steps_per_s(const EnvConfig&, int, int, double, int) {
  throw std::runtime_error("this build has no MuJoCo");
}
#endif

}  // namespace foos::bench
