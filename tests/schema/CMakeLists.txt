cellar_test(schema_test
  SOURCES records_test.cc building_db_test.cc keys_test.cc
  DEPS cellar_schema)
