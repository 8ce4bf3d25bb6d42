# verify needs a traced database, and runs the real command on damaged copies of one.
cellar_test(verify_test SOURCES verify_test.cc
            DEPS cellar_test_buildings cellar_audit cellar_tracer cellar_modeler cellar_render)
add_dependencies(verify_test cellar)
