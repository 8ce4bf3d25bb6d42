// The work plane of `cellar report` (render/work_plane.h): its grid over an L-shaped floor, and
// the EN 12464-1 figures on a synthetic case whose answer is known.
#include "render/work_plane.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tests/support/status_matchers.h"

namespace cellar {
namespace {

TEST(WorkPlane, UniformityIsMinOverMean) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const IlluminanceStats s = SummariseIlluminance({100, 300, nan, 200, 400});
  EXPECT_EQ(s.points, 4u);  // the NaN (a point inside furniture) left out
  EXPECT_DOUBLE_EQ(s.mean, 250);
  EXPECT_DOUBLE_EQ(s.min, 100);
  EXPECT_DOUBLE_EQ(s.max, 400);
  EXPECT_DOUBLE_EQ(s.uniformity, 0.4);
  const IlluminanceStats none = SummariseIlluminance({nan});
  EXPECT_EQ(none.points, 0u);
  EXPECT_EQ(none.uniformity, 0);
  EXPECT_DOUBLE_EQ(SummariseIlluminance({0, 0}).uniformity, 0);  // dark: no division by zero
}

// An L-shaped floor at z = 0 (local), a 4 x 4 m square less its 2 x 2 m north-east quarter, made
// of horizontal triangles facing up, in a frame at (10, 20, 5); a wall triangle and a ceiling
// triangle that must not count.
Room LShapedRoom() {
  Room r;
  r.id = 4;
  r.name = "L-shaped";
  r.origin = {10, 20, 5};
  r.vertices = {{0, 0, 0}, {4, 0, 0}, {4, 2, 0}, {2, 2, 0}, {2, 4, 0},
                {0, 4, 0}, {0, 0, 3}, {4, 0, 3}, {4, 2, 3}};
  // Floor: (0,0)-(4,0)-(4,2)-(0,2) and (0,2)-(2,2)-(2,4)-(0,4), counter-clockwise from above.
  r.vertices.push_back({0, 2, 0});  // 9
  r.triangles = {{{0, 1, 2}}, {{0, 2, 9}}, {{9, 3, 4}},
                 {{9, 4, 5}}, {{0, 6, 1}},  // a wall (vertical)
                 {{6, 8, 7}}};              // the ceiling, at 3 m
  r.triangle_material.assign(r.triangles.size(), 0);
  r.materials.resize(1);
  return r;
}

TEST(WorkPlane, GridCoversOnlyTheFloorAtTheGivenHeight) {
  WorkPlaneGrid g;
  ASSERT_OK(MakeWorkPlaneGrid(LShapedRoom(), WorkPlaneOptions{0.8, 0.5}, &g));
  ASSERT_TRUE(g.has_floor);
  EXPECT_NEAR(g.floor_area, 12.0, 1e-9);  // 16 less the missing 4 m^2
  EXPECT_EQ(g.nx, 8u);
  EXPECT_EQ(g.ny, 8u);
  EXPECT_DOUBLE_EQ(g.spacing_x, 0.5);
  EXPECT_DOUBLE_EQ(g.z, 5.8);
  // 64 cells less the 16 of the missing quarter.
  ASSERT_EQ(g.points.size(), 48u);
  for (const ProbePoint& p : g.points) {
    EXPECT_FALSE(p.position.x > 12 && p.position.y > 22) << p.position.x << " " << p.position.y;
    EXPECT_EQ(p.normal.z, 1.0f);
    EXPECT_DOUBLE_EQ(p.position.z, 5.8);
  }
  // Row by row from the south-west corner, as `cellar probe --plane` orders its points.
  EXPECT_DOUBLE_EQ(g.points[0].position.x, 10.25);
  EXPECT_DOUBLE_EQ(g.points[0].position.y, 20.25);
  EXPECT_DOUBLE_EQ(g.points[1].position.x, 10.75);
  // A spacing that does not divide the side: cells shrink to divide it evenly.
  ASSERT_OK(MakeWorkPlaneGrid(LShapedRoom(), WorkPlaneOptions{0.75, 0.6}, &g));
  EXPECT_EQ(g.nx, 7u);
  EXPECT_NEAR(g.spacing_x, 4.0 / 7, 1e-12);
}

// The floor is the largest horizontal level, not the lowest vertex's: a 0.2 x 0.2 m piece whose
// top faces up 3 cm below the floor (as an imported space solid or a furniture foot can be) must
// not become the floor.
TEST(WorkPlane, FloorIsTheLargestLevelNotTheLowestVertex) {
  Room r = LShapedRoom();
  const uint32_t base = uint32_t(r.vertices.size());
  for (Vec3f v : {Vec3f{1, 1, -0.03f}, Vec3f{1.2f, 1, -0.03f}, Vec3f{1.2f, 1.2f, -0.03f}}) {
    r.vertices.push_back(v);
  }
  r.triangles.push_back({{base, base + 1, base + 2}});
  r.triangle_material.push_back(0);
  const RoomFloor f = FloorOf(r);
  EXPECT_NEAR(f.area, 12.0, 1e-9);
  EXPECT_DOUBLE_EQ(f.z, 5.0);
  WorkPlaneGrid g;
  ASSERT_OK(MakeWorkPlaneGrid(r, WorkPlaneOptions{0.8, 0.5}, &g));
  EXPECT_EQ(g.points.size(), 48u);
  EXPECT_DOUBLE_EQ(g.z, 5.8);
}

// EN 12464-1's band along the walls: a 0.5 m band leaves out every cell centre nearer than 0.5 m
// to the L's six walls (the shared diagonal edges inside the floor are not walls): 20 of the 48,
// counted by hand from the outline (0,0) (4,0) (4,2) (2,2) (2,4) (0,4).
TEST(WorkPlane, WallBandLeavesOutPointsNearTheOutline) {
  WorkPlaneGrid g;
  ASSERT_OK(MakeWorkPlaneGrid(LShapedRoom(), WorkPlaneOptions{0.8, 0.5, 0.5}, &g));
  EXPECT_EQ(g.points.size(), 20u);
  // Brute force: each kept point's distance to the six walls.
  const double walls[6][4] = {{0, 0, 4, 0}, {4, 0, 4, 2}, {4, 2, 2, 2},
                              {2, 2, 2, 4}, {2, 4, 0, 4}, {0, 4, 0, 0}};
  for (const ProbePoint& p : g.points) {
    const double x = p.position.x - 10, y = p.position.y - 20;
    for (const auto& w : walls) {
      const double dx = w[2] - w[0], dy = w[3] - w[1];
      const double t =
          std::clamp(((x - w[0]) * dx + (y - w[1]) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
      EXPECT_GE(std::hypot(w[0] + t * dx - x, w[1] + t * dy - y), 0.5) << x << " " << y;
    }
  }
  EXPECT_FALSE(MakeWorkPlaneGrid(LShapedRoom(), WorkPlaneOptions{0.8, 0.5, -1}, &g).ok());
}

TEST(WorkPlane, RefusesImpossibleGrids) {
  WorkPlaneGrid g;
  const Status tiny = MakeWorkPlaneGrid(LShapedRoom(), WorkPlaneOptions{0.8, 1e-4}, &g);
  EXPECT_EQ(tiny.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(tiny.message().find("give a larger spacing"), std::string::npos) << tiny.message();
  EXPECT_FALSE(MakeWorkPlaneGrid(LShapedRoom(), WorkPlaneOptions{0.8, 0}, &g).ok());
  EXPECT_FALSE(MakeWorkPlaneGrid(LShapedRoom(), WorkPlaneOptions{-1, 0.5}, &g).ok());
  Room no_floor = LShapedRoom();
  no_floor.triangles.resize(0);
  no_floor.triangle_material.resize(0);
  ASSERT_OK(MakeWorkPlaneGrid(no_floor, WorkPlaneOptions(), &g));
  EXPECT_FALSE(g.has_floor);
  EXPECT_TRUE(g.points.empty());
}

}  // namespace
}  // namespace cellar
