cellar_library(cellar_schema
  SOURCES records.cc impact_layouts.cc building_db.cc room_work.cc digest.cc verify.cc
  DEPS cellar_engine)
