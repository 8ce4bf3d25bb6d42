add_executable(cellar main.cc probe_command.cc plan_command.cc)
target_link_libraries(cellar PRIVATE cellar_modeler cellar_tracer cellar_render CLI11::CLI11
                      nlohmann_json::nlohmann_json cellar_warnings cellar_opt)
# The command lands at build/cellar.
set_target_properties(cellar PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
