#include "tests/modeler/building_test_util.h"
#include "tests/support/status_matchers.h"

#include <gtest/gtest.h>
#include <xxhash.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <tuple>

namespace cellar::testing {

GenerateOptions Preset(const std::string& name, uint64_t seed, uint32_t floors) {
  GenerateOptions o;
  o.preset = name;
  o.seed = seed;
  o.floors = floors;
  return o;
}

std::vector<Room> ReadRooms(BuildingDb& db) {
  std::vector<Room> rooms;
  ReadTransaction txn;
  EXPECT_OK(db.env().BeginRead(&txn));
  const BuildingMeta meta = [&] {
    BuildingMeta m;
    Status s = ReadBuildingMeta(txn, db.tables(), &m);
    EXPECT_OK(s);
    return m;
  }();
  uint64_t entries = 0;
  EXPECT_OK(txn.Count(db.tables().rooms, &entries));
  EXPECT_EQ(entries, 2 * uint64_t(meta.room_count));  // each room's record and its facts
  for (uint32_t id = 0; id < meta.room_count; ++id) {
    Room r;
    Status s = ReadRoom(txn, db.tables(), id, &r);
    EXPECT_OK(s);
    rooms.push_back(std::move(r));
  }
  return rooms;
}

void ForEachRoom(BuildingDb& db, const std::function<void(const Room&)>& fn) {
  ReadTransaction txn;
  ASSERT_OK(db.env().BeginRead(&txn));
  BuildingMeta meta;
  ASSERT_OK(ReadBuildingMeta(txn, db.tables(), &meta));
  for (uint32_t id = 0; id < meta.room_count; ++id) {
    Room r;
    Status s = ReadRoom(txn, db.tables(), id, &r);
    ASSERT_OK(s);
    fn(r);
  }
}

uint64_t FileDigest(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return 0;
  XXH3_state_t* state = XXH3_createState();
  XXH3_64bits_reset(state);
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    XXH3_64bits_update(state, buf.data(), size_t(in.gcount()));
  }
  const uint64_t digest = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  return digest;
}

BuildingMeta ReadMeta(BuildingDb& db) {
  ReadTransaction txn;
  EXPECT_OK(db.env().BeginRead(&txn));
  BuildingMeta m;
  Status s = ReadBuildingMeta(txn, db.tables(), &m);
  EXPECT_OK(s);
  return m;
}

Vec3d WorldVertex(const Room& r, uint32_t t, int i) {
  return r.origin + Vec3d(r.vertices[r.triangles[t].v[i]]);
}

namespace {
auto Tie(const Vec3d& p) { return std::make_tuple(p.x, p.y, p.z); }
}  // namespace

bool WorldTriangle::operator<(const WorldTriangle& o) const {
  for (int i = 0; i < 3; ++i) {
    if (Tie(v[i]) != Tie(o.v[i])) return Tie(v[i]) < Tie(o.v[i]);
  }
  return false;
}

WorldTriangle CanonicalTriangle(const Room& r, uint32_t t, bool keep_winding) {
  WorldTriangle w;
  for (int i = 0; i < 3; ++i) w.v[i] = WorldVertex(r, t, i);
  // Coordinates are rounded to 1e-6 m so that float noise of different origins cannot change
  // which vertex sorts first.
  auto key = [](const Vec3d& p) {
    return std::make_tuple(std::llround(p.x * 1e6), std::llround(p.y * 1e6),
                           std::llround(p.z * 1e6));
  };
  if (keep_winding) {
    int first = 0;
    for (int i = 1; i < 3; ++i) {
      if (key(w.v[i]) < key(w.v[first])) first = i;
    }
    std::rotate(w.v.begin(), w.v.begin() + first, w.v.end());
  } else {
    std::sort(w.v.begin(), w.v.end(),
              [&](const Vec3d& a, const Vec3d& b) { return key(a) < key(b); });
  }
  for (Vec3d& p : w.v)
    p = {std::llround(p.x * 1e6) * 1e-6, std::llround(p.y * 1e6) * 1e-6,
         std::llround(p.z * 1e6) * 1e-6};
  const uint16_t m = r.triangle_material[t];
  w.albedo = m == kPortalMaterial ? Vec3f{-1, -1, -1} : r.materials[m].albedo;
  return w;
}

bool SameTriangle(const WorldTriangle& a, const WorldTriangle& b, double tolerance) {
  for (int i = 0; i < 3; ++i) {
    if (std::abs(a.v[i].x - b.v[i].x) > tolerance || std::abs(a.v[i].y - b.v[i].y) > tolerance ||
        std::abs(a.v[i].z - b.v[i].z) > tolerance) {
      return false;
    }
  }
  return true;
}

int UnmatchedEdges(const Room& r, const std::vector<uint32_t>& triangles) {
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (uint32_t t : triangles) {
    for (int i = 0; i < 3; ++i) ++edges[{r.triangles[t].v[i], r.triangles[t].v[(i + 1) % 3]}];
  }
  int unmatched = 0;
  for (const auto& [e, n] : edges) {
    auto twin = edges.find({e.second, e.first});
    unmatched += n != 1 || twin == edges.end() || twin->second != 1;
  }
  return unmatched;
}

void RoomBounds(const Room& r, Vec3d* lo, Vec3d* hi) {
  *lo = {INFINITY, INFINITY, INFINITY};
  *hi = {-INFINITY, -INFINITY, -INFINITY};
  for (const Vec3f& v : r.vertices) {
    const Vec3d p = r.origin + Vec3d(v);
    *lo = Min(*lo, p);
    *hi = Max(*hi, p);
  }
}

RoomStats TotalStats(BuildingDb& db) {
  RoomStats total;
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  for (uint32_t r = 0; r < db.meta().room_count; ++r) {
    RoomStats st;
    EXPECT_OK(ReadRoomStats(rt, db.tables(), r, &st));
    total.Add(st);
  }
  return total;
}

}  // namespace cellar::testing
