// RoomCache: byte accounting and least-recently-used eviction; traces with and without it.
#include "accel/room_cache.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>

#include "accel/room_accel_loader.h"
#include "modeler/generate.h"
#include "render/map_builder.h"
#include "render/renderer.h"
#include "schema/digest.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

std::shared_ptr<const LoadedRoomGeometry> RoomOf(uint32_t id, size_t vertices) {
  auto g = std::make_shared<LoadedRoomGeometry>();
  g->room.id = id;
  g->room.vertices.resize(vertices);
  return g;
}

TEST(RoomCache, EvictsLeastRecentlyUsedUnderTheBudget) {
  const uint64_t one = RoomOf(0, 1000)->Bytes();
  RoomCache cache(3 * one);
  cache.Put(0, RoomOf(0, 1000));
  cache.Put(1, RoomOf(1, 1000));
  cache.Put(2, RoomOf(2, 1000));
  EXPECT_EQ(cache.size(), 3u);
  EXPECT_EQ(cache.bytes(), 3 * one);
  ASSERT_NE(cache.Get(0), nullptr);  // 0 is now the most recently used; 1 the least
  cache.Put(3, RoomOf(3, 1000));
  EXPECT_EQ(cache.Get(1), nullptr);
  EXPECT_NE(cache.Get(0), nullptr);
  EXPECT_NE(cache.Get(2), nullptr);
  EXPECT_NE(cache.Get(3), nullptr);
  EXPECT_EQ(cache.evictions(), 1u);
  EXPECT_LE(cache.bytes(), cache.budget());
  // A room larger than the whole budget is not kept, and evicts nothing.
  cache.Put(9, RoomOf(9, 100000));
  EXPECT_EQ(cache.Get(9), nullptr);
  EXPECT_EQ(cache.size(), 3u);
}

TEST(RoomCache, ZeroBudgetKeepsNothingAndEvictedRoomsStayAliveWhileUsed) {
  RoomCache none(0);
  none.Put(0, RoomOf(0, 10));
  EXPECT_EQ(none.Get(0), nullptr);
  EXPECT_EQ(none.bytes(), 0u);

  const uint64_t one = RoomOf(0, 1000)->Bytes();
  RoomCache cache(one);
  cache.Put(0, RoomOf(0, 1000));
  std::shared_ptr<const LoadedRoomGeometry> in_use = cache.Get(0);
  cache.Put(1, RoomOf(1, 1000));  // evicts 0
  EXPECT_EQ(cache.Get(0), nullptr);
  EXPECT_EQ(in_use->room.vertices.size(), 1000u);
  // Putting a room again replaces its entry, counted once.
  cache.Put(1, RoomOf(1, 1000));
  EXPECT_EQ(cache.bytes(), one);
}

TEST(RoomCache, BytesCountTheRoomAndItsAccel) {
  auto g = std::make_shared<LoadedRoomGeometry>();
  g->room.vertices.resize(100);
  g->room.triangles.resize(50);
  g->room.triangle_material.resize(50);
  const uint64_t bare = g->Bytes();
  EXPECT_GE(bare, 100 * sizeof(Vec3f) + 50 * sizeof(Triangle) + 50 * 2);
}

std::string Digest(BuildingDb& db) {
  BuildingDigest d;
  EXPECT_OK(ComputeDigest(db, &d));
  return d.ToString();
}

// L-Shape traced with and without a cache: identical results, fewer loads from disk, and the
// visits counted the same.
TEST(RoomCache, TraceIsIdenticalWithAndWithoutTheCache) {
  TempDir tmp;
  const std::string& dir = tmp.path();
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir + "/db", "lshape");
  ASSERT_NE(db, nullptr);
  ASSERT_OK(BuildGrids(*db, nullptr));

  TraceOptions o;
  o.photons_per_light = 3000;
  o.threads = 2;
  o.max_photons_per_visit = 20000;  // several visits per lit room, so the cache has work
  TraceSummary without;
  ASSERT_OK(TraceBuilding(*db, o, &without));
  const std::string digest = Digest(*db);
  EXPECT_EQ(without.room_loads, without.room_visits);

  for (AccelKind kind : {AccelKind::kEmbree, AccelKind::kGrid}) {
    o.restart = true;
    o.accel = kind;
    o.cache_bytes = uint64_t(256) << 20;
    TraceSummary with;
    ASSERT_OK(TraceBuilding(*db, o, &with));
    // The grid's hit distances differ from Embree's in the last bits, so its trace (and the
    // scheduler's order) may differ slightly; with Embree it is the same trace.
    if (kind == AccelKind::kEmbree) {
      EXPECT_EQ(with.room_visits, without.room_visits);
    }
    EXPECT_LT(with.room_loads, without.room_loads);
    EXPECT_LE(with.room_loads, db->meta().room_count);
    if (kind == AccelKind::kEmbree) {
      EXPECT_EQ(Digest(*db), digest);
    }
    uint64_t disk = 0, visits = 0;
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    for (uint32_t r = 0; r < db->meta().room_count; ++r) {
      RoomStats s;
      ASSERT_OK(ReadRoomStats(rt, db->tables(), r, &s));
      EXPECT_LE(s.disk_loads, 1u) << "room " << r;
      disk += s.disk_loads;
      visits += s.loads;
    }
    EXPECT_EQ(disk, with.room_loads);
    EXPECT_EQ(visits, with.room_visits);
  }
  db.reset();
}

}  // namespace
}  // namespace cellar

namespace cellar {
namespace {

TEST(RoomCache, StatisticsOfVersion2ReadDiskLoadsAsLoads) {
  RoomStats s;
  s.loads = 7;
  s.disk_loads = 3;
  s.exited_paths = 5;
  std::string v4;
  EncodeRoomStats(s, &v4);
  RoomStats back;
  ASSERT_OK(DecodeRoomStats(v4, &back, 4));
  EXPECT_EQ(back.disk_loads, 3u);
  EXPECT_EQ(back.exited_paths, 5u);
  // Version 3 is version 4 without the trailing exited_paths: no path left through a window.
  const std::string v3 = v4.substr(0, v4.size() - 8);
  ASSERT_OK(DecodeRoomStats(v3, &back, 3));
  EXPECT_EQ(back.disk_loads, 3u);
  EXPECT_EQ(back.exited_paths, 0u);
  // Version 2 is version 3 without the trailing disk_loads: every visit was a load.
  const std::string v2 = v3.substr(0, v3.size() - 8);
  ASSERT_OK(DecodeRoomStats(v2, &back, 2));
  EXPECT_EQ(back.loads, 7u);
  EXPECT_EQ(back.disk_loads, 7u);
  EXPECT_FALSE(DecodeRoomStats(v2, &back, 3).ok());
}

// Rendering two-rooms through the portal with either accel, with and without the cache: the
// cache changes nothing, and the grid's image is Embree's up to the last bits of a few hits.
TEST(RoomCache, RenderIsIdenticalWithTheCacheAndCloseWithTheGrid) {
  TempDir tmp;
  const std::string& dir = tmp.path();
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir + "/db", "two-rooms");
  ASSERT_NE(db, nullptr);
  ASSERT_OK(BuildGrids(*db, nullptr));
  TraceOptions t;
  t.photons_per_light = 20000;
  TraceSummary ts;
  ASSERT_OK(TraceBuilding(*db, t, &ts));
  MapBuildSummary ms;
  ASSERT_OK(BuildPhotonMaps(*db, MapBuildOptions(), &ms));

  RenderOptions o;
  ASSERT_OK(CameraFromView(*db, "default", &o.camera));
  o.width = 64;
  o.height = 48;
  o.spp = 2;
  Image embree, embree_cached, grid, grid_cached;
  RenderSummary rs;
  ASSERT_OK(RenderImage(*db, o, &embree, &rs));
  EXPECT_EQ(rs.room_loads, rs.room_visits);
  o.cache_bytes = uint64_t(64) << 20;
  ASSERT_OK(RenderImage(*db, o, &embree_cached, &rs));
  EXPECT_LE(rs.room_loads, rs.rooms_touched);
  o.accel = AccelKind::kGrid;
  ASSERT_OK(RenderImage(*db, o, &grid_cached, &rs));
  o.cache_bytes = 0;
  Status s = RenderImage(*db, o, &grid, &rs);
  ASSERT_OK(s);
  EXPECT_EQ(embree.rgb, embree_cached.rgb);
  EXPECT_EQ(grid.rgb, grid_cached.rgb);
  double sum = 0, diff = 0;
  for (size_t i = 0; i < embree.rgb.size(); ++i) {
    sum += embree.rgb[i];
    diff += std::abs(double(embree.rgb[i]) - double(grid.rgb[i]));
  }
  ASSERT_GT(sum, 0);
  EXPECT_LT(diff / sum, 0.01) << "mean relative difference of the grid's image";
  db.reset();
}

}  // namespace
}  // namespace cellar
