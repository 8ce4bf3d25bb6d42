// The preset generators behind Generate(). Internal to the modeler.
//
// Each writes its rooms through `writer` in id order (telling it the room count first) and
// returns the number of floors and its views; Generate() writes the meta and the views.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/status.h"
#include "modeler/building_writer.h"
#include "modeler/floor_plan.h"
#include "schema/meta_records.h"

namespace cellar {

struct PresetResult {
  uint32_t floors = 1;
  std::vector<View> views;
};

Status GenerateBox(BuildingWriter* writer, PresetResult* result);
// The integrating sphere (preset_sphere.cc): radius kSphereRadius, an octahedron cut into
// kSphereSubdivision^2 triangles per face, albedo `albedo`, a kSpherePower W point light
// `light_offset` metres from the centre along +x. InvalidArgument for values outside the limits.
Status GenerateSphere(float albedo, double light_offset, BuildingWriter* writer,
                      PresetResult* result);
inline constexpr double kSphereRadius = 1.0;
inline constexpr int kSphereSubdivision = 64;
inline constexpr float kSpherePower = 100.0f;
inline constexpr float kSphereDefaultAlbedo = 0.5f;
inline constexpr float kSphereMaxAlbedo = 0.99f;
inline constexpr double kSphereMaxLightOffset = 0.9 * kSphereRadius;
// merged: one room with the door left open instead of two rooms and a portal.
Status GenerateTwoRooms(bool merged, BuildingWriter* writer, PresetResult* result);
// REQUIRES: 1 <= floors <= kLShapeMaxFloors.
Status GenerateLShape(uint64_t seed, uint32_t floors, BuildingWriter* writer, PresetResult* result);
inline constexpr uint32_t kLShapeDefaultFloors = 2;
inline constexpr uint32_t kLShapeMaxFloors = 100;
// For the disk check: the database bytes one lshape triangle takes (LZ4 records and LMDB pages) and
// the triangles each floor beyond the first two adds, measured on 2, 3 and 20 floors.
inline constexpr double kLShapeBytesPerTriangle = 2.98;
inline constexpr uint64_t kLShapeTrianglesPerUpperFloor = 146'000;

// The stacked presets: each makes its plan for `floors` floors, triangle budgets included, and
// checks it. REQUIRES: 1 <= floors <= the preset's maximum.
Status MakeZBuildingPlan(uint32_t floors, StackedPlan* plan);
inline constexpr uint32_t kZBuildingDefaultFloors = 1;
inline constexpr uint32_t kZBuildingMaxFloors = 1000;
Status MakeOctagonPlan(uint32_t floors, StackedPlan* plan);
inline constexpr uint32_t kOctagonDefaultFloors = 3;
inline constexpr uint32_t kOctagonMaxFloors = 100;
Status MakeTowerPlan(uint32_t floors, StackedPlan* plan);
inline constexpr uint32_t kTowerDefaultFloors = 100;
inline constexpr uint32_t kTowerMaxFloors = 10'000;

// Writes every room of `plan`, built on `threads` threads (see BuildingWriter::WriteRooms).
Status GenerateStacked(const StackedPlan& plan, uint64_t seed, int threads, BuildingWriter* writer,
                       PresetResult* result);

}  // namespace cellar
