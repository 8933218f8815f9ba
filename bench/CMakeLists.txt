# Benchmarks. The foos bench subcommands (cli/) do the measurements users run; this folder
# holds the peers they compare against (MuJoCo model, PyTorch script) and Google Benchmark
# micro-benchmarks of the kernels.
# The MuJoCo peer is linked into the foos command (foos bench sim --vs-mujoco).
add_library(foos_bench_peers STATIC mujoco_peer.cpp)
target_include_directories(foos_bench_peers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(foos_bench_peers PUBLIC foos_engine foos_options PRIVATE fmt::fmt TBB::tbb)
find_package(mujoco QUIET)
if(mujoco_FOUND)
  target_link_libraries(foos_bench_peers PRIVATE mujoco::mujoco)
  target_compile_definitions(foos_bench_peers PRIVATE FOOS_HAVE_MUJOCO=1
                             FOOS_MUJOCO_MODEL="${CMAKE_CURRENT_SOURCE_DIR}/table.xml")
endif()
if(FOOS_BUILD_BENCH)
find_package(benchmark REQUIRED)
file(GLOB FOOS_MICRO_BENCH CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro_*.cpp)
if(FOOS_MICRO_BENCH)
  add_executable(foos_micro_bench ${FOOS_MICRO_BENCH})
  target_link_libraries(foos_micro_bench PRIVATE foos_engine foos_options benchmark::benchmark)
endif()
endif()
