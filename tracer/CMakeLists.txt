cellar_library(cellar_tracer
  SOURCES trace.cc propagate.cc portal_queue.cc plan.cc
  DEPS cellar_accel cellar_schema TBB::tbb)
