#include "tracer/visit_accel.h"

#include <gtest/gtest.h>

namespace cellar {
namespace {

// With the presets' constants: 3 impacts a photon, the grid under 0.1 and the Morton builder
// under 0.5 impacts a triangle.
static_assert(kImpactsPerPhoton == 3.0 && kGridImpactsPerTriangle == 0.1 &&
              kFastBuildImpactsPerTriangle == 0.5);

constexpr VisitAccel kGrid{AccelKind::kGrid, BvhBuild::kFastTraversal};
constexpr VisitAccel kMorton{AccelKind::kEmbree, BvhBuild::kFastBuild};
constexpr VisitAccel kSah{AccelKind::kEmbree, BvhBuild::kFastTraversal};

TEST(VisitAccel, BvhBuilderByImpactsPerTriangle) {
  // 6,000 triangles: the Morton builder below 1,000 photons (3,000 impacts, 0.5 a triangle).
  EXPECT_EQ(ChooseBvhBuild(1, 6000), BvhBuild::kFastBuild);
  EXPECT_EQ(ChooseBvhBuild(999, 6000), BvhBuild::kFastBuild);
  EXPECT_EQ(ChooseBvhBuild(1000, 6000), BvhBuild::kFastTraversal);
  EXPECT_EQ(ChooseBvhBuild(1'000'000, 6000), BvhBuild::kFastTraversal);
  EXPECT_EQ(ChooseBvhBuild(0, 0), BvhBuild::kFastTraversal);
}

TEST(VisitAccel, EmbreeReadsTheGridForVeryFewPhotons) {
  // 3,000 triangles: the grid below 100 photons (300 impacts, 0.1 a triangle), then the Morton
  // builder below 500, then the SAH builder.
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kEmbree, true, 1, 3000), kGrid);
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kEmbree, true, 99, 3000), kGrid);
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kEmbree, true, 100, 3000), kMorton);
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kEmbree, true, 499, 3000), kMorton);
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kEmbree, true, 500, 3000), kSah);
}

TEST(VisitAccel, NoGridNoGridRead) {
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kEmbree, false, 1, 3000), kMorton);
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kEmbree, false, 5000, 3000), kSah);
}

TEST(VisitAccel, GridOptionAlwaysReadsTheGrid) {
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kGrid, true, 1, 3000), kGrid);
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kGrid, true, 1'000'000, 3000), kGrid);
  EXPECT_EQ(ChooseVisitAccel(AccelKind::kGrid, false, 1'000'000, 3000), kGrid);
}

}  // namespace
}  // namespace cellar
