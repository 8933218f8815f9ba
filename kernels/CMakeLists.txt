# Header-only SIMD kernels and their scalar references (instantiated with float).
add_library(foos_kernels INTERFACE)
target_include_directories(foos_kernels INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(foos_kernels INTERFACE foos_options Eigen3::Eigen)
target_include_directories(foos_kernels SYSTEM INTERFACE ${RANDOM123_INCLUDE_DIR})
