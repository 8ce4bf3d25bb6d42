cellar_test(modeler_test
  SOURCES building_test_util.cc generate_test.cc large_presets_test.cc obj_export_test.cc room_builder_test.cc room_furnisher_test.cc luminaires_test.cc
  DEPS cellar_test_buildings cellar_modeler cellar_accel nlohmann_json::nlohmann_json)

cellar_test(import_model_test
  SOURCES building_test_util.cc traced_building_util.cc import_model_test.cc find_rooms_test.cc
  DEPS cellar_test_buildings cellar_modeler cellar_tracer cellar_audit nlohmann_json::nlohmann_json)
add_dependencies(import_model_test cellar)
