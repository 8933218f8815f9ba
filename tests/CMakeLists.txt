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

# The Python module's tests (tests/python/, pytest from Debian's python3-pytest), one ctest per
# file, with the module imported from the build tree and the foos command next to it.
if(FOOS_PYTHON_FOUND)
  file(GLOB FOOS_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest" RESULT_VARIABLE no_pytest
                  OUTPUT_QUIET ERROR_QUIET)
  foreach(t ${FOOS_PY_TESTS})
    get_filename_component(name ${t} NAME_WE)
    if(no_pytest)
      # fails loudly rather than hiding as skipped
      add_test(NAME python.${name} COMMAND ${CMAKE_COMMAND} -E echo
               "${Python_EXECUTABLE} has no pytest: install python3-pytest (scripts/setup)")
      set_tests_properties(python.${name} PROPERTIES WILL_FAIL ON LABELS python)
      continue()
    endif()
    add_test(NAME python.${name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
             WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
    set_tests_properties(python.${name} PROPERTIES LABELS python
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;FOOS_BIN=$<TARGET_FILE:foos>;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
