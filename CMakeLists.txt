cmake_minimum_required(VERSION 3.22)
project(foos VERSION 0.1.0 LANGUAGES CXX)

# foos: a batched foosball simulator and the PPO league that trains on it.
# Layout: engine/ (simulator), kernels/ (SIMD loops and their scalar references),
# rl/ (PPO, rollouts, league), schemas/ (FlatBuffers), cli/ (the foos command),
# bench/ (benchmarks and peers), tests/ (GoogleTest).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The instruction set: "native" (this machine's CPU, the default), or any -march value, e.g.
# x86-64-v3 (AVX2 and FMA, most laptops), x86-64-v4 (AVX-512), x86-64-v2 (SSE4.2).
# scripts/build --isa NAME sets it. FOOS_NATIVE=OFF is the older spelling of x86-64-v2.
set(FOOS_ARCH "native" CACHE STRING "Target CPU: native, or a -march value such as x86-64-v3")
option(FOOS_NATIVE "Older switch: OFF builds for x86-64-v2 (use FOOS_ARCH)" ON)
if(NOT FOOS_NATIVE)
  set(FOOS_ARCH "x86-64-v2")
endif()
option(FOOS_WERROR "Warnings are errors (scripts/test builds this way)" OFF)
option(FOOS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FOOS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FOOS_BUILD_BENCH "Build the benchmarks (Google Benchmark, MuJoCo peer)" ON)
option(FOOS_MPI "Build the distributed league (mpirun -np K foos league) when MPI is found" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(FlatBuffers REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
# MPI (docs/distributed.md) is optional: without it foos league runs on one process.
if(FOOS_MPI)
  find_package(MPI COMPONENTS CXX)
endif()

# Warnings and floating point. No -ffast-math: the SIMD kernels rely on every lane
# taking exactly the same instructions, and we want bit-identical trajectories.
add_library(foos_options INTERFACE)
target_compile_options(foos_options INTERFACE -Wall -Wextra -fno-math-errno -fno-trapping-math)
if(FOOS_WERROR)
  target_compile_options(foos_options INTERFACE -Werror)
endif()
include(CheckCXXCompilerFlag)
string(MAKE_C_IDENTIFIER "FOOS_HAS_MARCH_${FOOS_ARCH}" foos_arch_check)
check_cxx_compiler_flag(-march=${FOOS_ARCH} ${foos_arch_check})
if(NOT ${foos_arch_check})
  message(FATAL_ERROR "FOOS_ARCH=${FOOS_ARCH}: ${CMAKE_CXX_COMPILER} does not take -march=${FOOS_ARCH} "
                      "(use native, x86-64-v2, x86-64-v3 or x86-64-v4)")
endif()
# -Wno-psabi: below AVX-512 a 16-lane value is wider than a register, and clang warns at
# every call that passes one by value that "the ABI changes" with avx512f. The call sites
# it names are all inlined (FOOS_INLINE); the only out-of-line kernels (ContactSolver's
# figures and statics) take no lane values, and every file is compiled for the same
# instruction set, so no lane value crosses a boundary where the ABI could differ. The test
# Build.NoLaneValueCrossesAFunctionBoundary (tests/engine/build_test.cpp) checks the binary.
target_compile_options(foos_options INTERFACE -march=${FOOS_ARCH} -Wno-psabi)
message(STATUS "foos: instruction set -march=${FOOS_ARCH}")
# Lanes per SIMD chunk of the simulator (kernels/lanes.h picks them per instruction set);
# set only to measure another choice (8, 16 or 32).
set(FOOS_LANES "" CACHE STRING "Lanes per simulator chunk (empty: chosen per instruction set)")
if(FOOS_LANES)
  target_compile_definitions(foos_options INTERFACE FOOS_LANES=${FOOS_LANES})
endif()
if(FOOS_SANITIZE)
  target_compile_options(foos_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                -fno-sanitize-recover=undefined)
  target_link_options(foos_options INTERFACE -fsanitize=address,undefined)
endif()

# The Python module (python/, docs/python.md) when pybind11 and NumPy are found for Debian's
# interpreter. The libraries it links are then position-independent (they go into a shared
# object); the executables are PIE either way (clang's default here).
option(FOOS_PYTHON "Build the Python module (python/) when pybind11 and NumPy are found" ON)
if(FOOS_PYTHON AND NOT FOOS_SANITIZE)
  include(python/FindFoosPython.cmake)
endif()

add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(schemas)
add_subdirectory(rl)
add_subdirectory(fuzz)  # libFuzzer target for the checkpoint loader (clang only)
if(EXISTS ${PROJECT_SOURCE_DIR}/view/CMakeLists.txt)
  add_subdirectory(view)  # replays, Embree rendering, reports
endif()
add_subdirectory(bench)  # peers always (foos bench uses them); micro-benchmarks with FOOS_BUILD_BENCH
add_subdirectory(cli)
if(FOOS_PYTHON_FOUND)
  add_subdirectory(python)
endif()
if(FOOS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
