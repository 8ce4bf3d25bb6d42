cellar_library(cellar_render
  SOURCES photon_map.cc map_builder.cc renderer.cc png_image.cc irradiance.cc probe.cc direct_light.cc
          portal_gather.cc
          room_lights.cc light_sampler.cc camera.cc exr_image.cc false_colour.cc
          work_plane.cc storey_plan.cc
  DEPS cellar_accel cellar_schema TBB::tbb PkgConfig::PNG PkgConfig::OPENEXR)
