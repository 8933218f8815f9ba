add_library(foos_engine STATIC
  table.cpp
  batch_state.cpp
  env.cpp
  env_state.cpp
  randomize.cpp
  sensors.cpp
  scripted_policy.cpp
)
target_include_directories(foos_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(foos_engine PUBLIC foos_kernels foos_options Eigen3::Eigen TBB::tbb
                      PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
