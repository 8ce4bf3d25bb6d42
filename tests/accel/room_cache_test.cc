// RoomCache: byte accounting and least-recently-used eviction; traces with and without it.
#include "accel/room_cache.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>

#include "accel/room_accel_loader.h"
#include "modeler/generate.h"
#include "schema/digest.h"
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
  EXPECT_TRUE(ComputeDigest(db, &d).ok());
  return d.ToString();
}

// L-Shape traced with and without a cache: identical results, fewer loads from disk, and the
// visits counted the same.
TEST(RoomCache, TraceIsIdenticalWithAndWithoutTheCache) {
  char tmpl[] = "/tmp/cellar-cache-test-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  std::unique_ptr<BuildingDb> db;
  ASSERT_TRUE(BuildingDb::Create(dir + "/db", BuildingOpenOptions(), &db).ok());
  GenerateOptions g;
  g.preset = "lshape";
  ASSERT_TRUE(Generate(g, db.get()).ok());
  db.reset();
  ASSERT_TRUE(BuildingDb::Open(dir + "/db", BuildingOpenOptions(), &db).ok());
  ASSERT_TRUE(BuildGrids(*db, nullptr).ok());

  TraceOptions o;
  o.photons_per_light = 3000;
  o.threads = 2;
  o.max_photons_per_visit = 20000;  // several visits per lit room, so the cache has work
  TraceSummary without;
  ASSERT_TRUE(TraceBuilding(*db, o, &without).ok());
  const std::string digest = Digest(*db);
  EXPECT_EQ(without.room_loads, without.room_visits);

  for (AccelKind kind : {AccelKind::kEmbree, AccelKind::kGrid}) {
    o.restart = true;
    o.accel = kind;
    o.cache_bytes = uint64_t(256) << 20;
    TraceSummary with;
    ASSERT_TRUE(TraceBuilding(*db, o, &with).ok());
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
    ASSERT_TRUE(db->env().BeginRead(&rt).ok());
    for (uint32_t r = 0; r < db->meta().room_count; ++r) {
      RoomStats s;
      ASSERT_TRUE(ReadRoomStats(rt, db->tables(), r, &s).ok());
      EXPECT_LE(s.disk_loads, 1u) << "room " << r;
      disk += s.disk_loads;
      visits += s.loads;
    }
    EXPECT_EQ(disk, with.room_loads);
    EXPECT_EQ(visits, with.room_visits);
  }
  db.reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cellar
