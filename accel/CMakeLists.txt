cellar_library(cellar_accel
  SOURCES room_accel.cc
  DEPS cellar_schema embree)
