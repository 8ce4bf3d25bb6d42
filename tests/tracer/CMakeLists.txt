cellar_test(tracer_test SOURCES portal_queue_test.cc random_test.cc trace_test.cc
            DEPS cellar_tracer cellar_modeler)
