cellar_library(cellar_tracer
  SOURCES trace.cc
  DEPS cellar_accel cellar_schema TBB::tbb)
