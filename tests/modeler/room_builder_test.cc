#include "modeler/room_builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "tests/modeler/building_test_util.h"
#include "tests/support/status_matchers.h"

namespace cellar {
namespace {

int UnmatchedEdges(const Room& r, uint32_t first, uint32_t last) {
  std::vector<uint32_t> triangles;
  for (uint32_t t = first; t < last; ++t) triangles.push_back(t);
  return testing::UnmatchedEdges(r, triangles);
}

double Area(const Room& r, uint32_t first, uint32_t last) {
  double area = 0;
  for (uint32_t t = first; t < last; ++t) {
    const Vec3f a = r.vertices[r.triangles[t].v[0]], b = r.vertices[r.triangles[t].v[1]],
                c = r.vertices[r.triangles[t].v[2]];
    area += 0.5 * Length(Cross(b - a, c - a));
  }
  return area;
}

Material Grey() {
  Material m;
  m.name = "grey";
  return m;
}

TEST(Modeler, ShellWithOpeningsIsWatertight) {
  RoomBuilder b(0, "test", 0, {10, 20, 30});
  const uint16_t m = b.AddMaterial(Grey());
  const Vec3d lo{10, 20, 30}, hi{16, 25, 33};
  std::vector<ShellOpening> holes = {
      {ShellFace::kSouth, {11, 12, 30, 32.1, 1u}},    // a door
      {ShellFace::kSouth, {14, 15.5, 31, 32.5, 2u}},  // a window beside it
      {ShellFace::kEast, {21, 22.2, 30, 32.4, 3u}},   // a door in the next wall
      {ShellFace::kCeiling, {11, 13, 21, 23.5, 4u}},  // a stairwell
      {ShellFace::kFloor, {14, 15, 22, 24, 5u}},      // and one below
  };
  ASSERT_OK(b.AddShell(lo, hi, {m, m, m, m, m, m}, holes));
  const Room r = b.Finish();
  ASSERT_OK(r.Validate());
  ASSERT_EQ(r.portals.size(), holes.size());
  for (const Portal& p : r.portals) EXPECT_EQ(p.triangle_count, 2u);
  // Walls and portals together close the box exactly.
  EXPECT_EQ(UnmatchedEdges(r, 0, r.triangles.size()), 0);
  EXPECT_NEAR(Area(r, 0, r.triangles.size()), 2 * (6 * 5 + 6 * 3 + 5 * 3), 1e-4);
  const uint32_t first_portal = r.portals[0].first_triangle;
  EXPECT_NEAR(Area(r, first_portal, r.triangles.size()),
              1 * 2.1 + 1.5 * 1.5 + 1.2 * 2.4 + 2 * 2.5 + 1 * 2, 1e-4);
}

TEST(Modeler, ShellWithAnOpenHoleLeavesItsEdgeOpen) {
  RoomBuilder b(0, "test", 0, {0, 0, 0});
  const uint16_t m = b.AddMaterial(Grey());
  ASSERT_TRUE(
      b.AddShell({0, 0, 0}, {4, 4, 3}, {m, m, m, m, m, m}, {{ShellFace::kEast, {1.5, 2.5, 0, 2.1}}})
          .ok());
  const Room r = b.Finish();
  EXPECT_TRUE(r.portals.empty());
  // The hole's rim: its three edges above the floor have no twin (the floor edge under the
  // door has the floor's triangle on one side only, too).
  EXPECT_EQ(UnmatchedEdges(r, 0, r.triangles.size()), 3 + 1);
}

TEST(Modeler, WallRefusesOverlappingOpenings) {
  RoomBuilder b(0, "test", 0, {0, 0, 0});
  Wall w;
  w.normal_axis = 1;
  w.a0 = 0;
  w.a1 = 5;
  w.b0 = 0;
  w.b1 = 3;
  w.openings = {{1, 2, 0, 2}, {1.5, 3, 1, 2}};
  EXPECT_EQ(b.AddWallWithOpenings(w).code(), StatusCode::kInvalidArgument);
  w.openings = {{4, 6, 0, 2}};
  EXPECT_EQ(b.AddWallWithOpenings(w).code(), StatusCode::kInvalidArgument);
}

TEST(Modeler, WallRefusesAVertexSplittingAPortalEdge) {
  RoomBuilder b(0, "test", 0, {0, 0, 0});
  Wall w;
  w.normal_axis = 1;
  w.a0 = 0;
  w.a1 = 5;
  w.b0 = 0;
  w.b1 = 3;
  w.openings = {{1, 2, 0, 2, 7u}};
  // A face meeting this wall at its floor edge has a vertex under the door.
  Status s = b.AddWallWithOpenings(w, {Vec3d{1.5, 0, 0}});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_OK(b.AddWallWithOpenings(w, {Vec3d{2.5, 0, 0}}));
}

TEST(Modeler, PrimitivesAreClosedAndFaceOutward) {
  RoomBuilder b(0, "test", 0, {0, 0, 0});
  const uint16_t m = b.AddMaterial(Grey());
  const Frame f = Frame::At({5, 5, 1}, 1).Turned(0.3);
  struct Case {
    const char* name;
    Vec3d centre;  // a point inside
    size_t triangles;
  };
  std::vector<Case> cases;
  size_t before = 0;
  auto done = [&](const char* name, Vec3d centre_local, size_t expected) {
    cases.push_back({name, f.Point(centre_local), expected});
    EXPECT_EQ(b.surface_triangles() - before, expected) << name;
    before = b.surface_triangles();
  };
  b.AddBox(f, {0, 0, 0}, {1, 2, 3}, m);
  done("box", {0.5, 1, 1.5}, 12);
  b.AddCylinder(f, {3, 0, 0}, 0.4, 1.0, 16, m);
  done("cylinder", {3, 0, 0.5}, 64);
  b.AddFrustum(f, {6, 0, 0}, {7, 1, 1}, 0.2, 0.1, 12, m);
  done("frustum", {6.5, 0.5, 0.5}, 48);
  b.AddFrustum(f, {9, 0, 0}, {9, 0, 1}, 0.3, 0, 12, m);
  done("cone", {9, 0, 0.3}, 24);
  b.AddSphere(f, {12, 0, 1}, {0.5, 0.3, 0.2}, 10, 6, m);
  done("sphere", {12, 0, 1}, 2 * 10 * 5);
  EXPECT_EQ(b.dropped_triangles(), 0u);
  const Room r = b.Finish();
  uint32_t first = 0;
  for (const Case& c : cases) {
    const uint32_t last = first + uint32_t(c.triangles);
    EXPECT_EQ(UnmatchedEdges(r, first, last), 0) << c.name;
    for (uint32_t t = first; t < last; ++t) {
      const Vec3d a = testing::WorldVertex(r, t, 0), p1 = testing::WorldVertex(r, t, 1),
                  p2 = testing::WorldVertex(r, t, 2);
      const Vec3f n = Cross((p1 - a).ToFloat(), (p2 - a).ToFloat());
      const Vec3d centroid{(a.x + p1.x + p2.x) / 3, (a.y + p1.y + p2.y) / 3,
                           (a.z + p1.z + p2.z) / 3};
      EXPECT_GT(Dot(n, (centroid - c.centre).ToFloat()), 0) << c.name << " triangle " << t;
    }
    first = last;
  }
}

TEST(Modeler, QuarterTurnsAreExact) {
  const Frame f = Frame::At({1, 2, 3}, 3);
  const Vec3d p = f.Point({0.1, 0.7, 0.5});
  EXPECT_EQ(p, (Vec3d{1 + 0.7, 2 - 0.1, 3.5}));
  const Frame g = f.Child({1, 0, 0}, 2);
  // g sits at f's local (1, 0, 0) = world (1, 1, 3), turned 3 + 2 = 1 quarter turn: its local y
  // is world -x.
  EXPECT_EQ(g.Point({0, 1, 0}), (Vec3d{0, 1, 3}));
}

TEST(Modeler, RectLightHasItsPanel) {
  RoomBuilder b(3, "test", 0, {0, 0, 0});
  b.AddRectLight(7, {1, 1, 2.99}, {0, 0.6, 0}, {1.2, 0, 0}, {110, 100, 85});
  const Room r = b.Finish();
  ASSERT_EQ(r.lights.size(), 1u);
  EXPECT_EQ(r.lights[0].id, 7u);
  EXPECT_EQ(r.lights[0].kind, LightKind::kRect);
  EXPECT_LT(Cross(r.lights[0].edge_u, r.lights[0].edge_v).z, 0);
  ASSERT_EQ(r.triangles.size(), 2u);
  const Material& panel = r.materials[r.triangle_material[0]];
  EXPECT_EQ(panel.albedo, (Vec3f{0, 0, 0}));
  EXPECT_NEAR(panel.emission.x, 110 / (M_PI * 0.72), 1e-3);
  EXPECT_NEAR(panel.emission.z, 85 / (M_PI * 0.72), 1e-3);
  for (uint32_t t = 0; t < 2; ++t) {
    const Vec3f a = r.vertices[r.triangles[t].v[0]], p1 = r.vertices[r.triangles[t].v[1]],
                p2 = r.vertices[r.triangles[t].v[2]];
    EXPECT_LT(Cross(p1 - a, p2 - a).z, 0) << "the panel faces down, like the light";
  }
}

}  // namespace
}  // namespace cellar
