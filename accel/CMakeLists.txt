cellar_library(cellar_accel
  SOURCES room_accel.cc uniform_grid.cc room_accel_loader.cc room_cache.cc portal_entry.cc
  DEPS cellar_schema embree TBB::tbb)
