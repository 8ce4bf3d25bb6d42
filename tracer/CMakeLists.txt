cellar_library(cellar_tracer
  SOURCES trace.cc visit_scheduler.cc visit_accel.cc visit_records.cc room_prefetch.cc
          commit_thread.cc propagate.cc portal_queue.cc plan.cc light_visibility.cc
  DEPS cellar_accel cellar_schema TBB::tbb)
