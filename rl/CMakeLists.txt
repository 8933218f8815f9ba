# PPO, rollouts, policies (sees the engine only through engine/env.h).
# One folder per concern (README's layout table), each using only the ones listed before
# it: nets, files, distributed, config, agents, search, train, league, experiments, sim2real.
file(GLOB FOOS_RL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
add_library(foos_rl STATIC ${FOOS_RL_SOURCES})
target_include_directories(foos_rl PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(foos_rl PUBLIC foos_engine foos_options fmt::fmt)
# OpenSSL's libcrypto: SHA-256 of checkpoint files (rl/files/file_io.cpp)
find_package(OpenSSL REQUIRED)
target_link_libraries(foos_rl PUBLIC foos_schemas Eigen3::Eigen TBB::tbb
                      nlohmann_json::nlohmann_json OpenSSL::Crypto)
# the distributed league (rl/distributed/mpi_world.cpp); FOOS_HAVE_MPI is public so that the tests
# know whether mpirun can drive this build
if(MPI_CXX_FOUND)
  target_link_libraries(foos_rl PRIVATE MPI::MPI_CXX)
  target_compile_definitions(foos_rl PUBLIC FOOS_HAVE_MPI=1)
endif()
