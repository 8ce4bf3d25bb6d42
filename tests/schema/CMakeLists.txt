cellar_test(schema_test
  SOURCES records_test.cc building_db_test.cc keys_test.cc
  DEPS cellar_schema)
# verify needs a traced database, and runs the real command on damaged copies of one.
cellar_test(verify_test SOURCES verify_test.cc
            DEPS cellar_schema cellar_tracer cellar_modeler cellar_render)
add_dependencies(verify_test cellar)
target_compile_definitions(verify_test PRIVATE CELLAR_COMMAND="$<TARGET_FILE:cellar>")
# Impact layouts: round trips, and traces in each layout read by maps, verify and digest.
cellar_test(impact_layouts_test SOURCES impact_layouts_test.cc
            DEPS cellar_schema cellar_tracer cellar_modeler cellar_render)
