cellar_test(engine_test
  SOURCES env_test.cc space_test.cc record_test.cc coding_test.cc process_memory_test.cc
          hash_test.cc output_file_test.cc read_ahead_test.cc
  DEPS cellar_engine)
