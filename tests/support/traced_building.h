// TracedBuilding: a generated preset, traced and mapped, as `cellar generate`, `trace` and `maps`
// leave it. Header-only, so that only the test programs that link cellar_tracer and cellar_render
// depend on it.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "render/map_builder.h"
#include "schema/building_db.h"
#include "tests/support/status_matchers.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {

// `preset` (default seed and floors) generated into `dir`, traced at `photons_per_light` and
// mapped; nullptr (and a failed test) when a step fails.
inline std::unique_ptr<BuildingDb> TracedBuilding(const std::string& dir, const std::string& preset,
                                                  uint32_t photons_per_light) {
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir, preset);
  if (db == nullptr) return nullptr;
  TraceOptions t;
  t.photons_per_light = photons_per_light;
  TraceSummary ts;
  EXPECT_OK(TraceBuilding(*db, t, &ts));
  MapBuildSummary ms;
  EXPECT_OK(BuildPhotonMaps(*db, MapBuildOptions(), &ms));
  return db;
}

}  // namespace cellar
