cellar_library(cellar_audit
  SOURCES verify.cc
  DEPS cellar_schema)
