// Google Benchmark micro-benchmarks of the simulator: one control step of a whole batch,
// and the sub-step kernel on one chunk, SIMD against its scalar reference (the ratio is the
// SIMD speed-up; compare items_per_second in the same run).
#include <benchmark/benchmark.h>

#include "engine/env.h"
#include "engine/scripted_policy.h"
#include "engine/step_params.h"
#include "kernels/physics.h"

namespace {

using namespace foos;

void BM_BatchStep(benchmark::State& state) {
  EnvConfig cfg;
  cfg.task = Task::game;
  const int envs = int(state.range(0)), threads = int(state.range(1));
  BatchEnv env(cfg, envs, 1, threads);
  StepOutputs out;
  for (auto _ : state) {
    apply_scripted(ScriptedKind::random, Role::striker, env, 1);
    apply_scripted(ScriptedKind::random, Role::goalkeeper, env, 1);
    env.step(out);
  }
  state.SetItemsProcessed(state.iterations() * envs);
}
BENCHMARK(BM_BatchStep)->Args({4096, 1})->Args({16384, 1})->Args({16384, 2})->UseRealTime();

template <class F>
void substep_bench(benchmark::State& state, int lanes_per_call) {
  EnvConfig cfg;
  kernels::StepParams p = make_step_params(cfg);
  kernels::BallLanes<F> b{};
  kernels::RodLanes<F> rods[2]{};
  b.px = lanes::splat<F>(cfg.table.striker.x - 0.03f);
  b.py = lanes::splat<F>(cfg.table.ball_radius);
  b.vx = lanes::splat<F>(-2.0f);
  for (auto& r : rods) r.cmd_ang = lanes::splat<F>(0.5f);
  for (auto _ : state) {
    kernels::substep(p, b, rods);
    benchmark::DoNotOptimize(b);
    // keep the ball in front of the rods so the contacts stay busy
    b.px = lanes::select(b.px < 0.05f, lanes::splat<F>(cfg.table.striker.x - 0.03f), b.px);
  }
  state.SetItemsProcessed(state.iterations() * lanes_per_call);
}
void BM_SubstepSimd(benchmark::State& s) {
  substep_bench<lanes::FloatW>(s, lanes::kLanes);
}
void BM_SubstepScalar(benchmark::State& s) {
  substep_bench<float>(s, 1);
}
BENCHMARK(BM_SubstepSimd);
BENCHMARK(BM_SubstepScalar);

}  // namespace

BENCHMARK_MAIN();
