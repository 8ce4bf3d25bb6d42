// The uniform grid against Embree on generated rooms, its watertightness on closed meshes, the
// refusal of stale or corrupt grid records, and whole traces with either structure.
#include "accel/uniform_grid.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <random>

#include "accel/room_accel_loader.h"
#include "modeler/generate.h"
#include "schema/keys.h"
#include "schema/record_format.h"
#include "tests/accel/accel_test_util.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

// A generated building with its grids, opened writable.
std::unique_ptr<BuildingDb> MakeBuilding(const std::string& dir, const std::string& preset) {
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir, preset);
  if (db == nullptr) return nullptr;
  Status s = BuildGrids(*db, nullptr);
  EXPECT_OK(s);
  return db;
}

Vec3f RandomDirection(std::mt19937& rng) {
  std::normal_distribution<float> n(0, 1);
  for (;;) {
    Vec3f d{n(rng), n(rng), n(rng)};
    if (Length(d) > 1e-3f) return Normalize(d);
  }
}

// Random rays from random points of the room's bounds: the grid's nearest hit is Embree's.
void CompareWithEmbree(const Room& room, int rays, uint64_t seed) {
  std::unique_ptr<RoomAccel> embree;
  ASSERT_OK(EmbreeRoomAccel::Build(Device(), room, &embree));
  std::unique_ptr<RoomAccel> grid = GridOf(room);
  Bounds3f b;
  for (const Vec3f& v : room.vertices) b.Extend(v);
  std::mt19937 rng{uint32_t(seed)};
  std::uniform_real_distribution<float> u(0, 1);
  int hits = 0, same_triangle = 0, occlusion_checked = 0;
  for (int i = 0; i < rays; ++i) {
    // One ray in eight starts outside the room's bounds (up to half its size away).
    const float spread = i % 8 == 0 ? 2.0f : 1.0f, shift = (spread - 1.0f) / 2.0f;
    const Vec3f o{b.lo.x + (u(rng) * spread - shift) * (b.hi.x - b.lo.x),
                  b.lo.y + (u(rng) * spread - shift) * (b.hi.y - b.lo.y),
                  b.lo.z + (u(rng) * spread - shift) * (b.hi.z - b.lo.z)};
    const Vec3f d = RandomDirection(rng);
    const float t_near = i % 4 == 1 ? 0.05f : 0.0f;
    const std::optional<RayHit> e = embree->Intersect(o, d, t_near, INFINITY);
    const std::optional<RayHit> g = grid->Intersect(o, d, t_near, INFINITY);
    ASSERT_EQ(e.has_value(), g.has_value()) << "room " << room.id << " ray " << i;
    if (e) {
      ++hits;
      const float tol = 1e-4f * std::max(1.0f, e->t);
      ASSERT_NEAR(e->t, g->t, tol) << "room " << room.id << " ray " << i;
      if (e->triangle == g->triangle) {
        ++same_triangle;
        EXPECT_NEAR(Dot(e->normal, g->normal), 1.0f, 1e-4f) << "triangle " << g->triangle;
      }
      const Triangle& tri = room.triangles[g->triangle];
      const Vec3f n = Normalize(Cross(room.vertices[tri.v[1]] - room.vertices[tri.v[0]],
                                      room.vertices[tri.v[2]] - room.vertices[tri.v[0]]));
      EXPECT_NEAR(Dot(n, g->normal), 1.0f, 1e-5f);
      // Occlusion of a segment a little short of the hit and a little past it.
      if (e->t > 0.01f + t_near) {
        ++occlusion_checked;
        EXPECT_FALSE(grid->Occluded(o, d, t_near, e->t * 0.999f - 1e-4f));
        EXPECT_TRUE(grid->Occluded(o, d, t_near, e->t * 1.001f + 1e-4f));
      }
    } else {
      EXPECT_FALSE(grid->Occluded(o, d, t_near, INFINITY));
    }
  }
  EXPECT_GT(hits, rays / 3);
  // Different triangles only where two lie at the same distance (shared edges, coplanar faces).
  EXPECT_GE(same_triangle, hits - hits / 200) << "room " << room.id;
  EXPECT_GT(occlusion_checked, 0);
}

TEST(UniformGrid, SameNearestHitAsEmbreeInLShapeAndBox) {
  TempDir tmp;
  for (const std::string preset : {"box", "lshape"}) {
    std::unique_ptr<BuildingDb> db = MakeBuilding(tmp.Sub(preset), preset);
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    const uint32_t rooms = db->meta().room_count;
    // Every room of the box; on L-Shape the largest room and a few others.
    std::vector<uint32_t> pick = {0};
    if (rooms > 1) pick = {db->meta().largest_room, 1, rooms / 2, rooms - 1};
    for (uint32_t r : pick) {
      Room room;
      ASSERT_OK(ReadRoom(rt, db->tables(), r, &room));
      CompareWithEmbree(room, preset == "box" ? 20000 : 12000, 7 + r);
      // The stored grid is the one built here.
      std::unique_ptr<RoomAccel> stored;
      Status s = LoadRoomAccel(AccelKind::kGrid, Device(), rt, db->tables(), room, &stored);
      ASSERT_OK(s);
      // The cells are counted (the room's arrays are the room's, read in place).
      RoomGrid built;
      BuildRoomGrid(room, &built);
      EXPECT_GE(stored->MemoryBytes(), sizeof(uint32_t) * built.cell_offsets().size() +
                                           built.index_bytes() * built.reference_count());
    }
  }
}

// A closed mesh: an octahedron subdivided `levels` times and pushed onto a sphere of radius 2
// around (1, 2, 3), so that its vertices are arbitrary floats and no wall is axis-aligned.
Room ClosedSphere(int levels) {
  Room room;
  room.id = 0;
  room.materials.push_back(Material());
  std::vector<Vec3f> v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<Triangle> t = {{{0, 2, 4}}, {{2, 1, 4}}, {{1, 3, 4}}, {{3, 0, 4}},
                             {{2, 0, 5}}, {{1, 2, 5}}, {{3, 1, 5}}, {{0, 3, 5}}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(Normalize((v[a] + v[b]) * 0.5f));
      return mid[key] = uint32_t(v.size() - 1);
    };
    std::vector<Triangle> next;
    for (const Triangle& tr : t) {
      const uint32_t a = midpoint(tr.v[0], tr.v[1]), b = midpoint(tr.v[1], tr.v[2]),
                     c = midpoint(tr.v[2], tr.v[0]);
      next.push_back({{tr.v[0], a, c}});
      next.push_back({{a, tr.v[1], b}});
      next.push_back({{c, b, tr.v[2]}});
      next.push_back({{a, b, c}});
    }
    t = std::move(next);
  }
  for (Vec3f& p : v) p = p * 2.0f + Vec3f{1, 2, 3};
  room.vertices = v;
  room.triangles = t;
  room.triangle_material.assign(t.size(), 0);
  return room;
}

// Rays from inside a closed mesh aimed exactly at its vertices and at points of its shared edges
// must all hit: with a non-watertight test some would slip through between two triangles.
TEST(UniformGrid, WatertightAtSharedEdgesAndVertices) {
  const Room room = ClosedSphere(5);  // 8,192 triangles
  std::unique_ptr<RoomAccel> grid = GridOf(room);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  uint64_t rays = 0, escaped = 0;
  const Vec3f centre{1, 2, 3};
  for (int round = 0; rays < 2000000; ++round) {
    const Vec3f o = centre + Vec3f{u(rng), u(rng), u(rng)} * 1.2f;
    for (const Triangle& tr : room.triangles) {
      const Vec3f& a = room.vertices[tr.v[0]];
      const Vec3f& b = room.vertices[tr.v[1]];
      const float s = 0.5f * (u(rng) + 1);
      for (const Vec3f target : {a, a + (b - a) * s}) {  // a vertex, a point of an edge
        const Vec3f d = Normalize(target - o);
        ++rays;
        if (!grid->Intersect(o, d, 0.0f, INFINITY)) ++escaped;
        if (!grid->Occluded(o, d, 0.0f, INFINITY)) ++escaped;
      }
    }
  }
  EXPECT_EQ(escaped, 0u) << "of " << rays << " rays";
}

// The same at the walls of a generated closed room (the box preset: every wall is two triangles
// sharing a diagonal, and walls meet at the room's edges and corners).
TEST(UniformGrid, WatertightInTheBoxRoom) {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db = MakeBuilding(tmp.Sub("box"), "box");
  ReadTransaction rt;
  ASSERT_OK(db->env().BeginRead(&rt));
  Room room;
  ASSERT_OK(ReadRoom(rt, db->tables(), 0, &room));
  std::unique_ptr<RoomAccel> grid;
  ASSERT_OK(LoadRoomAccel(AccelKind::kGrid, Device(), rt, db->tables(), room, &grid));
  Bounds3f b;
  for (const Vec3f& v : room.vertices) b.Extend(v);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.05f, 0.95f);
  uint64_t escaped = 0, rays = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3f o{b.lo.x + u(rng) * (b.hi.x - b.lo.x), b.lo.y + u(rng) * (b.hi.y - b.lo.y),
                  b.lo.z + u(rng) * (b.hi.z - b.lo.z)};
    for (const Triangle& tr : room.triangles) {
      for (int k = 0; k < 3; ++k) {
        const Vec3f& a = room.vertices[tr.v[k]];
        const Vec3f& c = room.vertices[tr.v[(k + 1) % 3]];
        for (const Vec3f target : {a, a + (c - a) * u(rng)}) {
          ++rays;
          if (!grid->Intersect(o, Normalize(target - o), 0.0f, INFINITY)) ++escaped;
        }
      }
    }
  }
  EXPECT_EQ(escaped, 0u) << "of " << rays << " rays";
}

// A closed box of the size of the Tower's corridors (157 x 2.5 x 3 m), each face two triangles.
Room CorridorBox() {
  Room room;
  room.id = 0;
  room.materials.push_back(Material());
  const float x = 157.0f, y = 2.5f, z = 3.0f;
  room.vertices = {{0, 0, 0}, {x, 0, 0}, {x, y, 0}, {0, y, 0},
                   {0, 0, z}, {x, 0, z}, {x, y, z}, {0, y, z}};
  const uint32_t faces[6][4] = {{0, 1, 2, 3}, {4, 7, 6, 5}, {0, 4, 5, 1},
                                {3, 2, 6, 7}, {0, 3, 7, 4}, {1, 5, 6, 2}};
  for (const auto& f : faces) {
    room.triangles.push_back({{f[0], f[1], f[2]}});
    room.triangles.push_back({{f[0], f[2], f[3]}});
  }
  room.triangle_material.assign(room.triangles.size(), 0);
  return room;
}

// A photon reflected off a face restarts 0.1 mm from it (tracer/propagate.cc), and its next ray
// may head back to the same face at any angle: the hit, at t = 0.1 mm / cos, must be found on the
// face of a 157 m floor as well as on a 2.5 m end wall. With t interpolated from the vertices'
// distances along the ray, the grid lost such hits through large faces (t centimetres off,
// negative), and photons escaped the Tower's corridors.
TEST(UniformGrid, FindsLargeFacesJustAheadOfTheRay) {
  const Room room = CorridorBox();
  std::unique_ptr<RoomAccel> grid = GridOf(room);
  std::unique_ptr<RoomAccel> embree;
  ASSERT_OK(EmbreeRoomAccel::Build(Device(), room, &embree));
  const Vec3f lo{0, 0, 0}, hi{157.0f, 2.5f, 3.0f};
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  constexpr float kOffset = 1e-4f;
  uint64_t rays = 0, missed[2] = {0, 0}, wrong_t[2] = {0, 0};
  for (int i = 0; i < 200000; ++i) {
    const int axis = i % 3, side = (i / 3) % 2;  // the face: x, y or z = lo (side 0) or hi
    Vec3f o;
    for (int a = 0; a < 3; ++a) o[a] = lo[a] + 0.05f + u(rng) * (hi[a] - lo[a] - 0.1f);
    o[axis] = side == 0 ? lo[axis] + kOffset : hi[axis] - kOffset;
    Vec3f d = RandomDirection(rng);
    if (std::abs(d[axis]) < 0.01f) continue;  // grazing rays reach another face first
    if ((d[axis] < 0) != (side == 0)) d[axis] = -d[axis];
    const double distance = side == 0 ? double(o[axis]) - lo[axis] : double(hi[axis]) - o[axis];
    const double expected = distance / std::abs(double(d[axis]));
    ++rays;
    const RoomAccel* accels[2] = {grid.get(), embree.get()};
    for (int k = 0; k < 2; ++k) {
      const std::optional<RayHit> h = accels[k]->Intersect(o, d, 0.0f, INFINITY);
      if (!h) {
        ++missed[k];
      } else if (std::abs(h->t - expected) > 1e-3 * expected) {
        ++wrong_t[k];
      }
    }
  }
  EXPECT_EQ(missed[0], 0u) << "grid, of " << rays << " rays";
  EXPECT_EQ(wrong_t[0], 0u) << "grid, of " << rays << " rays";
  EXPECT_EQ(missed[1], 0u) << "Embree, of " << rays << " rays";
  EXPECT_EQ(wrong_t[1], 0u) << "Embree, of " << rays << " rays";
}

// Rewrites room 0 of the box with one more triangle (the grid now stale).
void AddTriangle(BuildingDb& db) {
  Room room;
  {
    ReadTransaction rt;
    ASSERT_OK(db.env().BeginRead(&rt));
    ASSERT_OK(ReadRoom(rt, db.tables(), 0, &room));
  }
  room.triangles.push_back(room.triangles[0]);
  room.triangle_material.push_back(room.triangle_material[0]);
  ASSERT_TRUE(db.env()
                  .Update([&](WriteTransaction& txn) { return WriteRoom(txn, db.tables(), room); })
                  .ok());
}

// Room 0 into *room and its grid into *out, which reads *room's arrays in place.
Status LoadGrid(BuildingDb& db, Room* room, std::unique_ptr<RoomAccel>* out) {
  ReadTransaction rt;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&rt));
  CELLAR_RETURN_IF_ERROR(ReadRoom(rt, db.tables(), 0, room));
  return LoadRoomAccel(AccelKind::kGrid, Device(), rt, db.tables(), *room, out);
}

TEST(UniformGrid, StaleGridIsRefusedNamingTheRoomUntilReindexed) {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db = MakeBuilding(tmp.Sub("box"), "box");
  Room room;  // outlives the grid, which reads its arrays
  std::unique_ptr<RoomAccel> accel;
  ASSERT_OK(LoadGrid(*db, &room, &accel));
  AddTriangle(*db);
  accel.reset();
  Status s = LoadGrid(*db, &room, &accel);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("grid of room 0 does not match its room (built for 12 triangles, "
                             "room has 13): run `cellar reindex"),
            std::string::npos)
      << s.ToString();
  EXPECT_EQ(accel, nullptr);
  ASSERT_OK(BuildGrids(*db, nullptr));
  EXPECT_OK(LoadGrid(*db, &room, &accel));
}

TEST(UniformGrid, MovedGeometryIsRefused) {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db = MakeBuilding(tmp.Sub("box"), "box");
  Room room;
  {
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    ASSERT_OK(ReadRoom(rt, db->tables(), 0, &room));
  }
  room.vertices[0].x += 0.25f;  // same triangle count, other geometry
  ASSERT_TRUE(db->env()
                  .Update([&](WriteTransaction& txn) { return WriteRoom(txn, db->tables(), room); })
                  .ok());
  std::unique_ptr<RoomAccel> accel;
  Status s = LoadGrid(*db, &room, &accel);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("grid of room 0 does not match its room"), std::string::npos)
      << s.ToString();
}

// The memo of grids found to match their rooms (ValidatedRooms::AddGrid) skips the check only
// for the room record it was made with: after the grid matched room 0's record, the room written
// again with moved geometry (same triangle count) is checked and refused through the same memo.
TEST(UniformGrid, GridMatchedOnceIsCheckedAgainWithAnotherRoomRecord) {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db = MakeBuilding(tmp.Sub("box"), "box");
  ValidatedRooms validated;
  Room room;
  uint64_t room_checksum = 0, grid_checksum = 0;
  auto load = [&](std::unique_ptr<RoomAccel>* out) -> Status {
    ReadTransaction rt;
    CELLAR_RETURN_IF_ERROR(db->env().BeginRead(&rt));
    CELLAR_RETURN_IF_ERROR(ReadRoom(rt, db->tables(), 0, &room, &validated, &room_checksum));
    MappedBytes grid;
    CELLAR_RETURN_IF_ERROR(rt.Get(db->tables().grids, RoomKey(0), &grid));
    RoomGrid decoded;
    CELLAR_RETURN_IF_ERROR(DecodeRoomGridRecord(grid.bytes(), "grid", &decoded, &grid_checksum));
    return LoadGridFromRecord(grid.bytes(), "grid", room, out, &validated, room_checksum);
  };
  std::unique_ptr<RoomAccel> accel;
  ASSERT_OK(load(&accel));
  EXPECT_TRUE(validated.ContainsGrid(0, room_checksum, grid_checksum));
  const uint64_t matched_room_checksum = room_checksum;
  ASSERT_TRUE(load(&accel).ok());  // the same records again: listed, not checked

  room.vertices[0].x += 0.25f;
  ASSERT_TRUE(db->env()
                  .Update([&](WriteTransaction& txn) { return WriteRoom(txn, db->tables(), room); })
                  .ok());
  accel.reset();
  Status s = load(&accel);
  EXPECT_NE(room_checksum, matched_room_checksum);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("grid of room 0 does not match its room"), std::string::npos)
      << s.ToString();
  EXPECT_EQ(accel, nullptr);
  EXPECT_FALSE(validated.ContainsGrid(0, room_checksum, grid_checksum));
}

TEST(UniformGrid, CorruptMissingOrNewerGridIsRefused) {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db = MakeBuilding(tmp.Sub("box"), "box");
  const std::string key = RoomKey(0);
  std::string value;
  {
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    MappedBytes v;
    ASSERT_OK(rt.Get(db->tables().grids, key, &v));
    value = v.bytes().ToString();
  }
  Room room;  // outlives the grid, which reads its arrays
  std::unique_ptr<RoomAccel> accel;
  // A flipped payload byte: the checksum fails.
  std::string bad = value;
  bad[bad.size() - 3] ^= 0x40;
  ASSERT_TRUE(db->env()
                  .Update([&](WriteTransaction& t) { return t.Put(db->tables().grids, key, bad); })
                  .ok());
  Status s = LoadGrid(*db, &room, &accel);
  EXPECT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_NE(s.message().find("grid of room 0"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("checksum"), std::string::npos) << s.ToString();
  // A grid of a newer format version.
  RoomGrid grid;
  {
    Room stored;
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    ASSERT_OK(ReadRoom(rt, db->tables(), 0, &stored));
    BuildRoomGrid(stored, &grid);
  }
  std::string payload;
  EncodeRoomGrid(grid, &payload);
  ASSERT_TRUE(db->env()
                  .Update([&](WriteTransaction& t) {
                    return t.PutRecord(db->tables().grids, key, uint16_t(RecordType::kGrid), 9,
                                       Codec::kLz4, payload);
                  })
                  .ok());
  s = LoadGrid(*db, &room, &accel);
  EXPECT_EQ(s.code(), StatusCode::kVersionMismatch) << s.ToString();
  // An offset table that does not add up (well framed, inconsistent payload).
  grid.cell_offsets().back() += 1;
  payload.clear();
  EncodeRoomGrid(grid, &payload);
  ASSERT_TRUE(db->env()
                  .Update([&](WriteTransaction& t) {
                    return t.PutRecord(db->tables().grids, key, uint16_t(RecordType::kGrid),
                                       kGridFormat.version, Codec::kLz4, payload);
                  })
                  .ok());
  s = LoadGrid(*db, &room, &accel);
  EXPECT_TRUE(s.IsCorruption()) << s.ToString();
  grid.cell_offsets().back() -= 1;
  auto put_grid = [&](const RoomGrid& g) {
    std::string p;
    EncodeRoomGrid(g, &p);
    return db->env().Update([&](WriteTransaction& t) {
      return t.PutRecord(db->tables().grids, key, uint16_t(RecordType::kGrid), kGridFormat.version,
                         Codec::kLz4, p);
    });
  };
  // Offsets that add up but go backwards between two cells.
  {
    RoomGrid g = grid;
    size_t i = 1;
    while (i + 1 < g.cell_offsets().size() && g.cell_offsets()[i] == g.cell_offsets()[i + 1]) ++i;
    ASSERT_LT(i + 1, g.cell_offsets().size());
    g.cell_offsets()[i] = g.cell_offsets()[i + 1] + 1;
    ASSERT_OK(put_grid(g));
    s = LoadGrid(*db, &room, &accel);
    EXPECT_TRUE(s.IsCorruption()) << s.ToString();
    EXPECT_NE(s.message().find("cell offsets do not describe"), std::string::npos) << s.ToString();
  }
  // A cell that lists a triangle the room does not have.
  {
    RoomGrid g = grid;
    ASSERT_EQ(g.index_bytes(), 2u);  // a room of fewer than 65,536 triangles
    ASSERT_GT(g.reference_count(), 0u);
    g.triangle_indices<uint16_t>()[g.reference_count() / 2] = uint16_t(g.triangle_count);
    ASSERT_OK(put_grid(g));
    s = LoadGrid(*db, &room, &accel);
    EXPECT_TRUE(s.IsCorruption()) << s.ToString();
    EXPECT_NE(s.message().find("triangle index " + std::to_string(g.triangle_count) + " of " +
                               std::to_string(g.triangle_count)),
              std::string::npos)
        << s.ToString();
  }
  // No grid at all.
  ASSERT_TRUE(db->env()
                  .Update([&](WriteTransaction& t) { return t.Delete(db->tables().grids, key); })
                  .ok());
  s = LoadGrid(*db, &room, &accel);
  EXPECT_TRUE(s.IsNotFound()) << s.ToString();
  EXPECT_NE(s.message().find("room 0 has no grid: run `cellar reindex"), std::string::npos);
  EXPECT_EQ(accel, nullptr);
  // The trace refuses too, naming the room, and traces once reindexed.
  TraceOptions o;
  o.photons_per_light = 1000;
  o.accel = AccelKind::kGrid;
  TraceSummary sum;
  s = TraceBuilding(*db, o, &sum);
  EXPECT_TRUE(s.IsNotFound()) << s.ToString();
  ASSERT_OK(BuildGrids(*db, nullptr));
  o.restart = true;
  s = TraceBuilding(*db, o, &sum);
  EXPECT_OK(s);
}

std::vector<RoomStats> Stats(BuildingDb& db) {
  std::vector<RoomStats> out(db.meta().room_count);
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  for (uint32_t r = 0; r < out.size(); ++r) {
    EXPECT_OK(ReadRoomStats(rt, db.tables(), r, &out[r]));
  }
  return out;
}

// L-Shape traced with Embree and with the grid: per-room impact counts agree within photon noise.
//
// Tolerance: both traces use the same random numbers per path, and both structures see the same
// triangles, so paths differ only where a hit distance differs in the last bits and a later
// decision flips; the counts are then much closer than two independent runs. The bound used is
// the one for two independent runs anyway: a room's impact count is a sum of many rare events,
// about Poisson, so the difference of two runs has variance about n_embree + n_grid, and the test
// allows 4 standard deviations (plus 2 impacts for rooms with almost none).
TEST(UniformGrid, TraceGivesTheSamePerRoomImpactsAsEmbree) {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db = MakeBuilding(tmp.Sub("lshape"), "lshape");
  TraceOptions o;
  o.photons_per_light = 2000;
  o.threads = 2;
  TraceSummary sum;
  ASSERT_OK(TraceBuilding(*db, o, &sum));
  const std::vector<RoomStats> embree = Stats(*db);
  o.accel = AccelKind::kGrid;
  o.restart = true;
  Status s = TraceBuilding(*db, o, &sum);
  ASSERT_OK(s);
  const std::vector<RoomStats> grid = Stats(*db);
  uint64_t total_e = 0, total_g = 0;
  for (size_t r = 0; r < embree.size(); ++r) {
    const double ne = double(embree[r].impacts), ng = double(grid[r].impacts);
    EXPECT_LE(std::abs(ne - ng), 4.0 * std::sqrt(ne + ng) + 2.0)
        << "room " << r << ": embree " << ne << ", grid " << ng;
    EXPECT_EQ(embree[r].emitted_paths, grid[r].emitted_paths);
    total_e += embree[r].impacts;
    total_g += grid[r].impacts;
  }
  EXPECT_GT(total_e, 100000u);
  const double diff = std::abs(double(total_e) - double(total_g));
  EXPECT_LE(diff, 4.0 * std::sqrt(double(total_e + total_g)));
  std::printf("impacts: embree %llu, grid %llu\n", (unsigned long long)total_e,
              (unsigned long long)total_g);
}

}  // namespace
}  // namespace cellar

namespace cellar {
namespace {

// The contract both implementations share: the unit geometric normal Cross(v1 - v0, v2 - v0),
// the hit distance, and occlusion of a segment.

}  // namespace
}  // namespace cellar
