# The helpers every test shares (tests/support/*.h, one concept a header): temp_dir.h,
# files.h, status_matchers.h, sanitizers.h, watchdog.h, cellar_command.h (the built `cellar`
# binary, run as a user runs it), expect_verifies.h (header-only: needs cellar_audit), and
# test_buildings.h (hand-written and generated buildings).
#
# Two libraries, so that a module's tests link no layer above the one they test:
# cellar_test_support needs engine/ (Status) only and every cellar_test links it;
# cellar_test_buildings writes buildings (schema/, modeler/) and is a DEP of the tests that use it.
add_library(cellar_test_support STATIC temp_dir.cc cellar_command.cc)
target_link_libraries(cellar_test_support PUBLIC cellar_engine GTest::gtest
                      PRIVATE cellar_warnings cellar_opt)
# tests/ helpers are included root-relative: #include "tests/support/temp_dir.h".
target_include_directories(cellar_test_support PUBLIC ${CELLAR_INCLUDE_ROOT}/tests)
# The binary RunCellar* runs; the programs that run it add_dependencies(<test> cellar).
target_compile_definitions(cellar_test_support PRIVATE CELLAR_COMMAND="$<TARGET_FILE:cellar>")

add_library(cellar_test_buildings STATIC test_buildings.cc)
target_link_libraries(cellar_test_buildings PUBLIC cellar_test_support cellar_schema cellar_modeler
                      PRIVATE cellar_warnings cellar_opt)
