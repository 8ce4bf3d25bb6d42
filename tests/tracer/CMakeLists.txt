cellar_test(tracer_test SOURCES portal_queue_test.cc random_test.cc trace_test.cc plan_test.cc
                              light_visibility_test.cc
                              sampling_test.cc visit_scheduler_test.cc visit_accel_test.cc
            DEPS cellar_test_buildings cellar_tracer cellar_modeler cellar_audit)
# Hard cases on hand-built buildings; also runs the real command on rooms it must refuse.
cellar_test(hard_cases_test SOURCES hard_cases_test.cc DEPS cellar_test_buildings cellar_tracer cellar_audit)
add_dependencies(hard_cases_test cellar)
# Photons at the edges of the tower's rooms, traced with EmitAndPropagate and PropagatePending.
cellar_test(propagate_test SOURCES propagate_test.cc DEPS cellar_tracer cellar_modeler cellar_accel)
