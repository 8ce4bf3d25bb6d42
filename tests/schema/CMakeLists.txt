cellar_test(schema_test
  SOURCES records_test.cc building_db_test.cc keys_test.cc intensity_table_test.cc
  DEPS cellar_schema)
# Impact layouts: round trips, and traces in each layout read by maps, verify and digest.
cellar_test(impact_layouts_test SOURCES impact_layouts_test.cc
            DEPS cellar_test_buildings cellar_schema cellar_tracer cellar_modeler cellar_render cellar_audit)
