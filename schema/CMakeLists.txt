cellar_library(cellar_schema
  SOURCES records.cc building_db.cc digest.cc
  DEPS cellar_engine)
