cellar_library(cellar_audit
  SOURCES verify.cc
  DEPS cellar_schema TBB::tbb
  FRIEND_OF schema)  # verify reads stored keys and record headers
