cellar_library(cellar_modeler
  SOURCES
    building_writer.cc
    floor_space.cc
    furniture.cc
    generate.cc
    obj_export.cc
    palette.cc
    preset_box.cc
    preset_lshape.cc
    preset_two_rooms.cc
    room_builder.cc
    room_furnisher.cc
    stairwell.cc
  DEPS cellar_schema nlohmann_json::nlohmann_json)
