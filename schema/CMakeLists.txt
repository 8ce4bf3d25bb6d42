cellar_library(cellar_schema
  SOURCES records.cc building_db.cc digest.cc verify.cc
  DEPS cellar_engine)
