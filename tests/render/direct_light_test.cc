// DirectLightTracer (render/direct_light.h) on a hand-built building: shadow rays that cross a
// portal within a fraction of a millimetre of its edge.
#include "render/direct_light.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

using test_building::kDoorY0;
using test_building::kDoorY1;

// Points of room 0's back wall whose shadow rays to the light under room 1's floor
// (test_building::TwoRoomsOverALight) cross the door between 0.1 mm below and 0.2 mm above its
// threshold, across its width and at its corners with the jambs: room 0's floor or room 1's
// blocks every one, however close to the door, so none gets any irradiance.
TEST(DirectLight, ShadowRaysCrossingADoorJustAboveItsThresholdMeetTheFloor) {
  TempDir dir;
  auto db = test_building::TwoRoomsOverALight(dir.Sub("two"));
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  DirectLightTracer tracer(txn, db->tables(), AccelKind::kEmbree, 1);
  constexpr int kHeights = 60, kAcross = 40;
  int lit = 0, points = 0;
  uint64_t rays = 0;
  for (int j = 0; j < kAcross; ++j) {
    // The crossing's y: 20 across the door, then 10 within 0.1 mm of each jamb.
    const double jamb = (j % 2) ? kDoorY1 : kDoorY0;
    const double yc =
        j < 20 ? kDoorY0 + (kDoorY1 - kDoorY0) * (j + 0.5) / 20 : jamb + (j - 30) * 1e-5;
    for (int i = 0; i < kHeights; ++i) {
      const double h = -1e-4 + 3e-4 * i / kHeights;  // the crossing's height over the threshold
      const Vec3d p{0, 3 * yc - 4, 2 + 3 * h};
      Vec3f e;
      ASSERT_OK(tracer.Irradiance(0, p, {1, 0, 0}, &e, &rays));
      lit += e.x > 0 || e.y > 0 || e.z > 0;
      ++points;
    }
  }
  std::printf("%d of %d points lit through the floor, %llu shadow ray segments\n", lit, points,
              (unsigned long long)rays);
  EXPECT_EQ(lit, 0);
  EXPECT_GT(rays, uint64_t(points)) << "shadow rays crossed the door";
}

}  // namespace
}  // namespace cellar
