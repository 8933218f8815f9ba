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

option(FOOS_NATIVE "Compile for this machine's CPU (-march=native); off gives a portable x86-64-v2 build" ON)
option(FOOS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FOOS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FOOS_BUILD_BENCH "Build the benchmarks (Google Benchmark, MuJoCo peer)" ON)
option(FOOS_MPI "Build the distributed league (mpirun -np K foos league) when MPI is found" ON)
option(FOOS_ENGINE_ONLY "Developer switch: build only the simulator, foos sim / bench sim and the engine tests" OFF)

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
if(FOOS_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native FOOS_HAS_MARCH_NATIVE)
  if(FOOS_HAS_MARCH_NATIVE)
    target_compile_options(foos_options INTERFACE -march=native)
  endif()
else()
  # -Wno-psabi: the lane types are wider than an SSE register, so passing one by value
  # between (always inlined) kernels "changes the ABI"; nothing crosses a library boundary.
  target_compile_options(foos_options INTERFACE -march=x86-64-v2 -Wno-psabi)
endif()
if(FOOS_SANITIZE)
  target_compile_options(foos_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                -fno-sanitize-recover=undefined)
  target_link_options(foos_options INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(schemas)
add_subdirectory(rl)
if(NOT FOOS_ENGINE_ONLY)
  add_subdirectory(fuzz)  # libFuzzer target for the checkpoint loader (clang only)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/view/CMakeLists.txt AND NOT FOOS_ENGINE_ONLY)
  add_subdirectory(view)  # replays, Embree rendering, reports
endif()
add_subdirectory(bench)  # peers always (foos bench uses them); micro-benchmarks with FOOS_BUILD_BENCH
add_subdirectory(cli)
if(FOOS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
