cellar_test(accel_test SOURCES uniform_grid_test.cc room_accel_test.cc room_cache_test.cc
            DEPS cellar_test_buildings cellar_accel cellar_tracer cellar_render cellar_modeler)
