// EmbreeRoomAccel (accel/room_accel.h): hits, normals and occlusion against the grid on a lone
// triangle, the quads the BVH is built over naming the triangle hit, and rays cast in lanes
// (IntersectLanes) finding exactly what each finds alone.
#include "accel/room_accel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <optional>
#include <random>

#include "tests/accel/accel_test_util.h"
#include "tests/support/status_matchers.h"

namespace cellar {
namespace {

TEST(EmbreeRoomAccel, ReportsTheGeometricNormalAndOccludesLikeTheGrid) {
  Room room;
  room.materials.push_back(Material());
  room.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  room.triangles = {{{0, 1, 2}}};
  room.triangle_material = {0};
  std::unique_ptr<RoomAccel> embree;
  ASSERT_OK(EmbreeRoomAccel::Build(Device(), room, &embree));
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

// The tracer casts its rays kRayLanes at a time (tracer/propagate.cc); a lane must find, bit for
// bit, what its ray finds cast alone (the trace's digest does not depend on the lanes), whatever
// the other lanes hold, and a lane left out must keep its hit untouched.
TEST(RoomAccel, LanesFindWhatEachRayFindsAlone) {
  // A box of 10 x 6 x 3 m around 2,000 random triangles: rays from inside hit the box or a
  // triangle, rays from outside heading away miss.
  Room room;
  room.materials.push_back(Material());
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> ux(0, 10), uy(0, 6), uz(0, 3), small(-0.5f, 0.5f);
  const Vec3f box[8] = {{0, 0, 0}, {10, 0, 0}, {0, 6, 0}, {10, 6, 0},
                        {0, 0, 3}, {10, 0, 3}, {0, 6, 3}, {10, 6, 3}};
  room.vertices.assign(box, box + 8);
  const uint32_t faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& f : faces) room.triangles.push_back({{f[0], f[1], f[2]}});
  for (int i = 0; i < 2000; ++i) {
    const Vec3f c{ux(rng), uy(rng), uz(rng)};
    const uint32_t b = uint32_t(room.vertices.size());
    for (int k = 0; k < 3; ++k)
      room.vertices.push_back(c + Vec3f{small(rng), small(rng), small(rng)});
    room.triangles.push_back({{b, b + 1, b + 2}});
  }
  room.triangle_material.assign(room.triangles.size(), 0);
  std::unique_ptr<RoomAccel> fast_traversal, fast_build;
  ASSERT_OK(EmbreeRoomAccel::Build(Device(), room, &fast_traversal));
  ASSERT_OK(EmbreeRoomAccel::Build(Device(), room, &fast_build, BvhBuild::kFastBuild));
  std::unique_ptr<RoomAccel> grid = GridOf(room);
  std::uniform_real_distribution<float> u01(0, 1);
  for (const RoomAccel* a : {fast_traversal.get(), fast_build.get(), grid.get()}) {
    int hits = 0, misses = 0;
    for (int round = 0; round < 2000; ++round) {
      RayLanes rays;
      std::optional<RayHit> got[kRayLanes];
      for (int k = 0; k < kRayLanes; ++k) {
        // Every fifth lane left out; a quarter of the rays start outside the box.
        rays.valid[k] = (round + k) % 5 == 0 ? 0 : -1;
        const bool outside = (round + 3 * k) % 4 == 0;
        const Vec3f o = outside ? Vec3f{-1, uy(rng), uz(rng)} : Vec3f{ux(rng), uy(rng), uz(rng)};
        const float z = 2 * u01(rng) - 1, phi = 6.2831853f * u01(rng);
        const float r = std::sqrt(std::max(0.0f, 1 - z * z));
        const Vec3f d = outside ? Vec3f{-1, 0, 0} : Vec3f{r * std::cos(phi), r * std::sin(phi), z};
        rays.org_x[k] = o.x, rays.org_y[k] = o.y, rays.org_z[k] = o.z;
        rays.dir_x[k] = d.x, rays.dir_y[k] = d.y, rays.dir_z[k] = d.z;
        rays.t_near[k] = (round % 3) * 0.25f;
        rays.t_far[k] = round % 7 == 0 ? 2.0f : INFINITY;
        got[k] = RayHit{-7.0f, 12345u, {0, 0, 0}};  // what a left-out lane must keep
      }
      a->IntersectLanes(rays, got);
      for (int k = 0; k < kRayLanes; ++k) {
        if (!rays.valid[k]) {
          ASSERT_TRUE(got[k].has_value());
          EXPECT_EQ(got[k]->t, -7.0f);
          EXPECT_EQ(got[k]->triangle, 12345u);
          continue;
        }
        const std::optional<RayHit> alone = a->Intersect(
            {rays.org_x[k], rays.org_y[k], rays.org_z[k]},
            {rays.dir_x[k], rays.dir_y[k], rays.dir_z[k]}, rays.t_near[k], rays.t_far[k]);
        ASSERT_EQ(got[k].has_value(), alone.has_value()) << "round " << round << " lane " << k;
        if (!alone) {
          ++misses;
          continue;
        }
        ++hits;
        EXPECT_EQ(got[k]->t, alone->t);
        EXPECT_EQ(got[k]->triangle, alone->triangle);
        EXPECT_EQ(got[k]->normal.x, alone->normal.x);
        EXPECT_EQ(got[k]->normal.y, alone->normal.y);
        EXPECT_EQ(got[k]->normal.z, alone->normal.z);
      }
    }
    // Both kinds of answer were exercised.
    EXPECT_GT(hits, 5000);
    EXPECT_GT(misses, 1000);
  }
}

}  // namespace
}  // namespace cellar
