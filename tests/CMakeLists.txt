# One GoogleTest executable per folder of tests/ (engine, rl, io, ...). Tests that drive the
# foos command find it through FOOS_BIN; data files through FOOS_SOURCE_DIR.
find_package(GTest REQUIRED)
include(GoogleTest)
# tests/test_main.cpp: the exit status says failed (1), skipped on purpose (77) or passed.
add_library(foos_test_main STATIC test_main.cpp)
target_link_libraries(foos_test_main PUBLIC GTest::gtest)
file(GLOB FOOS_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${FOOS_TEST_DIRS})
  get_filename_component(area ${dir} NAME)
  if(FOOS_ENGINE_ONLY AND NOT area MATCHES "^engine")
    continue()
  endif()
  if(IS_DIRECTORY ${dir})
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(srcs)
      set(exe foos_${area}_tests)
      add_executable(${exe} ${srcs})
      target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR})
      target_link_libraries(${exe} PRIVATE foos_engine foos_rl foos_schemas foos_options
                            foos_test_main GTest::gmock nlohmann_json::nlohmann_json fmt::fmt TBB::tbb)
      target_compile_definitions(${exe} PRIVATE FOOS_BIN="$<TARGET_FILE:foos>"
                                 FOOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
      if(FOOS_SANITIZE)
        target_compile_definitions(${exe} PRIVATE FOOS_SANITIZE_BUILD=1)
      endif()
      add_dependencies(${exe} foos)
      if(TARGET foos_view)
        target_link_libraries(${exe} PRIVATE foos_view)
      endif()
      # Labels: the folder name; folders named *_heavy also get "heavy" (skipped under the
      # sanitizers), tests/browser gets "browser" (run by scripts/test --browser only).
      set(labels ${area})
      if(area MATCHES "_heavy$")
        list(APPEND labels heavy)
      endif()
      # A test is skipped only when its process says so (exit 77, test_main.cpp), never
      # because "[  SKIPPED ]" shows in its output: GoogleTest prints that for the tests of
      # a suite whose set-up failed, and the discovery's default rule counted those skipped.
      gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 60
                           PROPERTIES LABELS "${labels}" SKIP_RETURN_CODE 77
                                      SKIP_REGULAR_EXPRESSION "foos-tests: SKIPPED")
    endif()
  endif()
endforeach()
