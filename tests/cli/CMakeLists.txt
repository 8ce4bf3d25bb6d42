cellar_test(cli_test SOURCES cli_test.cc resume_test.cc storage_bound_test.cc plan_command_test.cc
            resource_errors_test.cc command_line_test.cc luminaires_cli_test.cc DEPS cellar_schema)
# The tests run the real command; `cellar --version` prints the project's version.
add_dependencies(cli_test cellar)
target_compile_definitions(cli_test PRIVATE CELLAR_VERSION="${PROJECT_VERSION}")
cellar_test(probe_cli_test SOURCES probe_test.cc DEPS nlohmann_json::nlohmann_json)
add_dependencies(probe_cli_test cellar)
# The command on databases whose map grows while it runs, under a watchdog.
cellar_test(growth_cli_test SOURCES growth_test.cc DEPS cellar_engine nlohmann_json::nlohmann_json)
add_dependencies(growth_cli_test cellar)
# Results never come from, or outlive, an unfinished stage.
cellar_test(stages_cli_test SOURCES stages_test.cc DEPS cellar_engine)
add_dependencies(stages_cli_test cellar)
# `cellar report`, render's EXR, false-colour and plan outputs, rooms by name.
cellar_test(report_cli_test SOURCES report_test.cc DEPS nlohmann_json::nlohmann_json)
cellar_test(room_args_test SOURCES room_args_test.cc DEPS cellar_schema)
add_dependencies(report_cli_test cellar)
