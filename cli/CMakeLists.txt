# The foos command: main.cpp plus one cmd_*.cpp per subcommand, each registering itself.
file(GLOB FOOS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(foos ${FOOS_CLI_SOURCES})
target_link_libraries(foos PRIVATE foos_engine foos_rl foos_schemas foos_options CLI11::CLI11
                      nlohmann_json::nlohmann_json fmt::fmt TBB::tbb)
if(TARGET foos_bench_peers)
  target_link_libraries(foos PRIVATE foos_bench_peers)
endif()
if(TARGET foos_view)
  target_link_libraries(foos PRIVATE foos_view)
  target_compile_definitions(foos PRIVATE FOOS_HAVE_VIEW=1)
endif()
