# libFuzzer targets for the checkpoint loaders, built only with clang. Run:
#   <build>/fuzz/foos_fuzz_checkpoint -max_total_time=60 <corpus dir>
# (seed the corpus with <build>/fuzz/foos_fuzz_seeds <corpus dir>).
# The loader is compiled into the target itself so that libFuzzer's coverage instruments it.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  find_package(OpenSSL REQUIRED)
  add_executable(foos_fuzz_checkpoint fuzz_checkpoint.cpp ${PROJECT_SOURCE_DIR}/rl/files/checkpoint_io.cpp
                 ${PROJECT_SOURCE_DIR}/rl/files/league_checkpoint_io.cpp
                 ${PROJECT_SOURCE_DIR}/rl/files/file_io.cpp)
  target_include_directories(foos_fuzz_checkpoint PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(foos_fuzz_checkpoint PRIVATE -Wall -Wextra -g
                         -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(foos_fuzz_checkpoint PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(foos_fuzz_checkpoint PRIVATE foos_schemas OpenSSL::Crypto
                        nlohmann_json::nlohmann_json fmt::fmt)
  add_executable(foos_fuzz_seeds fuzz_seeds.cpp)
  target_include_directories(foos_fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(foos_fuzz_seeds PRIVATE foos_rl fmt::fmt)
endif()
