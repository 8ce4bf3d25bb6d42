// The preset generators behind Generate(). Internal to the modeler.
//
// Each writes its rooms through `writer` in id order (telling it the room count first) and
// returns the number of floors and its views; Generate() writes the meta and the views.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/status.h"
#include "modeler/building_writer.h"
#include "schema/records.h"

namespace cellar {

struct PresetResult {
  uint32_t floors = 1;
  std::vector<View> views;
};

Status GenerateBox(BuildingWriter* writer, PresetResult* result);
// merged: one room with the door left open instead of two rooms and a portal.
Status GenerateTwoRooms(bool merged, BuildingWriter* writer, PresetResult* result);
// REQUIRES: 1 <= floors <= kLShapeMaxFloors.
Status GenerateLShape(uint64_t seed, uint32_t floors, BuildingWriter* writer, PresetResult* result);
inline constexpr uint32_t kLShapeDefaultFloors = 2;
inline constexpr uint32_t kLShapeMaxFloors = 100;

}  // namespace cellar
