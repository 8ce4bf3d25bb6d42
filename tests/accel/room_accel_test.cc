// EmbreeRoomAccel (accel/room_accel.h): hits, normals and occlusion against the grid on a lone
// triangle, and the quads the BVH is built over naming the triangle hit.
#include "accel/room_accel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <optional>
#include <random>

#include "tests/accel/accel_test_util.h"

namespace cellar {
namespace {

TEST(EmbreeRoomAccel, ReportsTheGeometricNormalAndOccludesLikeTheGrid) {
  Room room;
  room.materials.push_back(Material());
  room.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  room.triangles = {{{0, 1, 2}}};
  room.triangle_material = {0};
  std::unique_ptr<RoomAccel> embree;
  ASSERT_TRUE(EmbreeRoomAccel::Build(Device(), room, &embree).ok());
  std::unique_ptr<RoomAccel> grid = GridOf(room);
  for (const RoomAccel* a : {embree.get(), grid.get()}) {
    const std::optional<RayHit> down = a->Intersect({0.25f, 0.25f, 2}, {0, 0, -1}, 0, INFINITY);
    ASSERT_TRUE(down.has_value());
    EXPECT_FLOAT_EQ(down->t, 2.0f);
    EXPECT_EQ(down->triangle, 0u);
    EXPECT_FLOAT_EQ(down->normal.z, 1.0f);  // Cross((1,0,0), (0,1,0)) = +z, whichever side
    const std::optional<RayHit> up = a->Intersect({0.25f, 0.25f, -1}, {0, 0, 1}, 0, INFINITY);
    ASSERT_TRUE(up.has_value());
    EXPECT_FLOAT_EQ(up->normal.z, 1.0f);
    EXPECT_FALSE(a->Intersect({0.25f, 0.25f, 2}, {0, 0, -1}, 0, 1.5f).has_value());
    EXPECT_FALSE(a->Intersect({0.75f, 0.75f, 2}, {0, 0, -1}, 0, INFINITY).has_value());
    EXPECT_TRUE(a->Occluded({0.25f, 0.25f, 2}, {0, 0, -1}, 0, 3));
    EXPECT_FALSE(a->Occluded({0.25f, 0.25f, 2}, {0, 0, -1}, 0, 1.9f));
    EXPECT_FALSE(a->Occluded({0.25f, 0.25f, 2}, {0, 0, 1}, 0, INFINITY));
  }
}

// The BVH is built over quads of two consecutive triangles (room_accel.cc, PairTriangles). A hit
// in either half names the triangle it lies in and that triangle's normal; triangles that must
// stay alone (another material, a portal, the other winding) are hit as themselves.
TEST(EmbreeRoomAccel, QuadsOfTwoTrianglesNameTheTriangleHit) {
  Room room;
  room.materials = {Material(), Material()};
  // The unit square at z = 0 as (0, 1, 2) + (2, 1, 3): a pair. The square at z = 1 as two
  // triangles of different materials; at z = 2 with the second triangle wound the other way; at
  // z = 3 as two portal triangles.
  for (int z = 0; z < 4; ++z) {
    const uint32_t b = uint32_t(room.vertices.size());
    const float h = float(z);
    room.vertices.insert(room.vertices.end(), {{0, 0, h}, {1, 0, h}, {0, 1, h}, {1, 1, h}});
    room.triangles.push_back({{b, b + 1, b + 2}});
    room.triangles.push_back(z == 2 ? Triangle{{b + 2, b + 3, b + 1}}
                                    : Triangle{{b + 2, b + 1, b + 3}});
  }
  room.triangle_material = {0, 0, 0, 1, 0, 0, kPortalMaterial, kPortalMaterial};
  room.portals.push_back(Portal{.neighbour = 1, .first_triangle = 6, .triangle_count = 2});
  for (bool share : {false, true}) {
    std::unique_ptr<RoomAccel> a;
    Room copy = room;
    ASSERT_TRUE((share ? EmbreeRoomAccel::BuildSharing(Device(), &copy, &a)
                       : EmbreeRoomAccel::Build(Device(), room, &a))
                    .ok());
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u01(0.01f, 0.99f);
    for (int z = 0; z < 4; ++z) {
      for (int i = 0; i < 400; ++i) {
        const float x = u01(rng), y = u01(rng);
        if (std::abs(x + y - 1) < 1e-3f) continue;  // on the diagonal both triangles hold it
        // From below the square, upwards: the nearest hit is the square at height z.
        const std::optional<RayHit> hit = a->Intersect({x, y, z - 0.5f}, {0, 0, 1}, 0, INFINITY);
        ASSERT_TRUE(hit.has_value());
        EXPECT_NEAR(hit->t, 0.5f, 1e-5f);
        const uint32_t want = 2 * uint32_t(z) + (x + y > 1 ? 1 : 0);
        EXPECT_EQ(hit->triangle, want) << "square " << z << " at " << x << " " << y;
        const Triangle& t = room.triangles[want];
        const Vec3f n = Normalize(Cross(room.vertices[t.v[1]] - room.vertices[t.v[0]],
                                        room.vertices[t.v[2]] - room.vertices[t.v[0]]));
        EXPECT_NEAR(Dot(n, hit->normal), 1.0f, 1e-6f) << "square " << z;
      }
    }
  }
}

}  // namespace
}  // namespace cellar
