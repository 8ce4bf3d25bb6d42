add_executable(cellar main.cc errors.cc common_options.cc generate_command.cc info_command.cc
               plan_command.cc export_command.cc trace_command.cc maps_command.cc
               render_command.cc probe_command.cc stats_command.cc digest_command.cc
               verify_command.cc reindex_command.cc import_command.cc
               report_command.cc)
target_link_libraries(cellar PRIVATE cellar_modeler cellar_tracer cellar_render cellar_audit CLI11::CLI11
                      nlohmann_json::nlohmann_json cellar_warnings cellar_opt)
cellar_module_includes(cli)
target_include_directories(cellar PRIVATE ${CELLAR_INCLUDE_ROOT}/private/cli)
# `cellar --version` prints the project's version (project() in the top CMakeLists.txt).
target_compile_definitions(cellar PRIVATE CELLAR_VERSION="${PROJECT_VERSION}")
# The command lands at build/cellar.
set_target_properties(cellar PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
