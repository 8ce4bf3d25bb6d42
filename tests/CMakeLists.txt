find_package(GTest REQUIRED)
include(GoogleTest)

# cellar_test(NAME SOURCES ... DEPS ...): one GoogleTest program, each TEST registered in ctest.
function(cellar_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} cellar_test_support GTest::gtest
                        GTest::gtest_main cellar_warnings cellar_opt)
  # The tests of module M (tests/M/) see M's private headers, the helpers under tests/
  # (#include "tests/support/temp_dir.h"), and the few private headers any test may include;
  # the tests of a friend module share its grants (scripts/check-includes: TEST_VISIBLE, FRIENDS).
  get_filename_component(module ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  target_include_directories(${name} PRIVATE ${CELLAR_INCLUDE_ROOT}/private/${module}
                             ${CELLAR_INCLUDE_ROOT}/tests ${CELLAR_INCLUDE_ROOT}/test-visible)
  foreach(friend IN LISTS CELLAR_FRIENDS_OF_${module})
    target_include_directories(${name} PRIVATE ${CELLAR_INCLUDE_ROOT}/private/${friend})
  endforeach()
  target_compile_definitions(${name} PRIVATE CELLAR_BINARY_DIR="${PROJECT_BINARY_DIR}"
                             CELLAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

file(MAKE_DIRECTORY ${CELLAR_INCLUDE_ROOT}/tests ${CELLAR_INCLUDE_ROOT}/test-visible/schema)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/tests ${CELLAR_INCLUDE_ROOT}/tests/tests SYMBOLIC)
foreach(header keys.h record_format.h)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/schema/${header}
       ${CELLAR_INCLUDE_ROOT}/test-visible/schema/${header} SYMBOLIC)
endforeach()
set(CELLAR_FRIENDS_OF_audit schema)

# The helpers every test shares (tests/support/): cellar_test_support, linked by every test
# above, and cellar_test_buildings for the tests that write buildings.
add_subdirectory(support)

foreach(dir base engine schema modeler accel tracer render audit cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The crash-and-stress harness (tests/stress/run, docs/stress.md): the first 15 rounds of seed 1,
# under a time budget of 1.5 minutes. The Release build runs them all on an idle machine; the
# 5-10x slower ASan+UBSan build, whose watchdogs the harness scales from its own
# reference runs, stops at the budget: the round still running then is cut, not failed. TIMEOUT
# leaves room for the calibration, the cut and a hang's stack dump.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME Stress.ShortFixedSeed
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/stress/run
                   --cellar $<TARGET_FILE:cellar> --seed 1 --rounds 15 --minutes 1.5)
  set_tests_properties(Stress.ShortFixedSeed PROPERTIES TIMEOUT 300)
  # Module boundaries: layer order and private headers (scripts/check-includes).
  add_test(NAME IncludeOrder
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-includes)
endif()
