cellar_test(photon_map_test SOURCES photon_map_test.cc map_builder_test.cc DEPS cellar_render)
cellar_test(renderer_test SOURCES renderer_test.cc effects_test.cc light_sampling_render_test.cc
            DEPS cellar_test_buildings cellar_render cellar_tracer cellar_modeler cellar_audit)
cellar_test(irradiance_test SOURCES irradiance_test.cc light_sampler_test.cc caustic_estimate_test.cc
            DEPS cellar_render)
cellar_test(probe_test SOURCES probe_test.cc direct_light_test.cc light_visibility_test.cc
            portal_seam_test.cc probe_gather_test.cc luminaire_test.cc
            DEPS cellar_test_buildings cellar_render cellar_tracer cellar_modeler cellar_audit)
cellar_test(sphere_test SOURCES sphere_test.cc DEPS cellar_test_buildings cellar_render cellar_tracer
            cellar_modeler)
cellar_test(render_output_test SOURCES exr_image_test.cc false_colour_test.cc camera_test.cc
            work_plane_test.cc storey_plan_test.cc DEPS cellar_test_buildings cellar_render
            cellar_modeler)
