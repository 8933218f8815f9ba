/* The single-observation latency of an exported C header (foos bench export, docs/export.md).
 *
 *   cc -std=c99 -O2 -march=native -ffp-contract=off -I DIR -DPOLICY_HEADER='"policy.h"' \
 *      bench/export_latency.c -o latency -lm
 *   latency OBS.f32 EXPECTED N CALLS
 *
 * The header is exported with --name policy. OBS.f32 holds N raw observations (float32,
 * [N][POLICY_OBS_DIM]), EXPECTED the foos policy's actions on them (int32 bins or float32
 * commands, [N][POLICY_ACTION_DIMS]). It counts the observations whose action equals foos's,
 * pins itself to the core it runs on, warms up, then times CALLS calls one by one (each on
 * the next observation) and prints one JSON line: the median, 99th percentile, minimum and
 * maximum in microseconds. */
#define _GNU_SOURCE
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include POLICY_HEADER

#ifdef POLICY_BINS
typedef int32_t action_t;
#else
typedef float action_t;
#endif

static void* read_all(const char* path, size_t bytes) {
  FILE* f = fopen(path, "rb");
  void* p = malloc(bytes ? bytes : 1);
  if (!f || !p || fread(p, 1, bytes, f) != bytes) {
    fprintf(stderr, "export_latency: cannot read %zu bytes from %s\n", bytes, path);
    exit(1);
  }
  fclose(f);
  return p;
}

static double now_us(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e6 + (double)t.tv_nsec * 1e-3;
}

static int by_value(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

int main(int argc, char** argv) {
  long n, calls, i, agree = 0;
  int cpu;
  float* obs;
  action_t* expected;
  action_t out[POLICY_ACTION_DIMS];
  double* t;
  volatile double sink = 0;
  cpu_set_t set;
  if (argc != 5) {
    fprintf(stderr, "usage: export_latency OBS.f32 EXPECTED N CALLS\n");
    return 2;
  }
  n = atol(argv[3]);
  calls = atol(argv[4]);
  if (n < 1 || calls < 1) return 2;
  obs = (float*)read_all(argv[1], sizeof(float) * (size_t)n * POLICY_OBS_DIM);
  expected = (action_t*)read_all(argv[2], sizeof(action_t) * (size_t)n * POLICY_ACTION_DIMS);
  for (i = 0; i < n; ++i) {
    policy_act(obs + i * POLICY_OBS_DIM, out);
    agree += memcmp(out, expected + i * POLICY_ACTION_DIMS, sizeof out) == 0;
  }
  cpu = sched_getcpu();
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  sched_setaffinity(0, sizeof set, &set);
  for (i = 0; i < 2000; ++i) {
    policy_act(obs + (i % n) * POLICY_OBS_DIM, out);
    sink += (double)out[0];
  }
  t = (double*)malloc(sizeof(double) * (size_t)calls);
  if (!t) return 1;
  for (i = 0; i < calls; ++i) {
    const double t0 = now_us();
    policy_act(obs + (i % n) * POLICY_OBS_DIM, out);
    t[i] = now_us() - t0;
    sink += (double)out[0];
  }
  qsort(t, (size_t)calls, sizeof(double), by_value);
  printf(
      "{\"calls\": %ld, \"cpu\": %d, \"median_us\": %.4f, \"p99_us\": %.4f, \"min_us\": %.4f, "
      "\"max_us\": %.4f, \"agree\": %ld, \"observations\": %ld}\n",
      calls, cpu, t[calls / 2], t[(long)(0.99 * (double)(calls - 1))], t[0], t[calls - 1], agree,
      n);
  free(t);
  free(obs);
  free(expected);
  return sink == -1.0;
}
