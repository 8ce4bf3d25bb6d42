cellar_test(cli_test SOURCES cli_test.cc resume_test.cc DEPS cellar_schema)
# The tests run the real command.
add_dependencies(cli_test cellar)
target_compile_definitions(cli_test PRIVATE CELLAR_COMMAND="$<TARGET_FILE:cellar>")
