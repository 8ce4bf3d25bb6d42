#include "modeler/generate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "accel/room_accel.h"
#include "base/split_mix64.h"
#include "tests/modeler/building_test_util.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

using testing::CanonicalTriangle;
using testing::Preset;
using testing::ReadMeta;
using testing::ReadRooms;
using testing::RoomBounds;
using testing::SameTriangle;
using testing::WorldTriangle;
using testing::WorldVertex;

// The presets small enough to generate whole in every test; the paper's large buildings
// (zbuilding, octagon, tower) are tested on a few floors in large_presets_test.cc.
const std::vector<std::string> kPresets = {"lshape", "box", "two-rooms", "two-rooms-merged"};

Vec3d Sub(Vec3d a, Vec3d b) { return a - b; }
Vec3d CrossD(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double DotD(Vec3d a, Vec3d b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double LengthD(Vec3d a) { return std::sqrt(DotD(a, a)); }
double Coord(const Vec3d& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }

Vec3d Normal(const Room& r, uint32_t t) {
  return CrossD(Sub(WorldVertex(r, t, 1), WorldVertex(r, t, 0)),
                Sub(WorldVertex(r, t, 2), WorldVertex(r, t, 0)));
}

// The face of the room's box that triangle t lies in (all three vertices on it), or -1.
// Faces: 2 * axis + (0 at the min side, 1 at the max side).
int ShellFaceOf(const Room& r, uint32_t t, const Vec3d& lo, const Vec3d& hi) {
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const double plane = Coord(side ? hi : lo, axis);
      bool on = true;
      for (int i = 0; i < 3; ++i) on &= std::abs(Coord(WorldVertex(r, t, i), axis) - plane) < 1e-5;
      if (on) return 2 * axis + side;
    }
  }
  return -1;
}

TEST(Modeler, PresetNamesListEveryPreset) {
  std::vector<std::string> all = kPresets;
  for (const char* large : {"zbuilding", "octagon", "tower"}) all.push_back(large);
  all.push_back("sphere");  // tested in tests/render/sphere_test.cc
  EXPECT_EQ(PresetNames(), all);
}

TEST(Modeler, UnknownPresetIsInvalidArgument) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("db"), {}, &db));
  Status s = Generate(Preset("castle"), db.get());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "unknown preset 'castle' (known: lshape, box, two-rooms, two-rooms-merged, zbuilding, "
            "octagon, tower, sphere)");
  // Nothing was written.
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  uint64_t rooms = 1;
  ASSERT_OK(txn.Count(db->tables().rooms, &rooms));
  EXPECT_EQ(rooms, 0u);
}

TEST(Modeler, RefusesADatabaseThatHoldsABuilding) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("box"));
  ASSERT_NE(db, nullptr);
  Status s = Generate(Preset("box"), db.get());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
}

TEST(Modeler, EveryPresetGeneratesValidRooms) {
  for (const std::string& preset : kPresets) {
    SCOPED_TRACE(preset);
    TempDir dir;
    std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset(preset));
    ASSERT_NE(db, nullptr);
    const std::vector<Room> rooms = ReadRooms(*db);
    ASSERT_FALSE(rooms.empty());
    for (uint32_t id = 0; id < rooms.size(); ++id) {
      const Room& r = rooms[id];
      SCOPED_TRACE(r.name);
      EXPECT_EQ(r.id, id);
      EXPECT_TRUE(r.Validate().ok()) << r.Validate().ToString();
      // The origin is the room's min corner: its local vertices start at 0.
      Vec3d lo, hi;
      RoomBounds(r, &lo, &hi);
      EXPECT_NEAR(lo.x, r.origin.x, 1e-6);
      EXPECT_NEAR(lo.y, r.origin.y, 1e-6);
      EXPECT_NEAR(lo.z, r.origin.z, 1e-6);
      for (const Vec3f& v : r.vertices) {
        ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z));
      }
      for (uint32_t t = 0; t < r.triangles.size(); ++t) {
        ASSERT_GT(LengthD(Normal(r, t)), 1e-10) << "degenerate triangle " << t;
      }
      for (const Material& m : r.materials) {
        for (int c = 0; c < 3; ++c) {
          EXPECT_GE(m.albedo[c], 0.0f) << m.name;
          EXPECT_LT(m.albedo[c], 1.0f) << m.name;
          EXPECT_GE(m.emission[c], 0.0f) << m.name;
        }
      }
      for (const Portal& p : r.portals) {
        EXPECT_LT(p.neighbour, rooms.size());
        EXPECT_NE(p.neighbour, id);
        EXPECT_GT(p.triangle_count, 0u);
      }
    }
  }
}

TEST(Modeler, MetaCountsMatchTheRooms) {
  for (const std::string& preset : kPresets) {
    SCOPED_TRACE(preset);
    TempDir dir;
    std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset(preset, 5));
    ASSERT_NE(db, nullptr);
    const BuildingMeta meta = ReadMeta(*db);
    const std::vector<Room> rooms = ReadRooms(*db);

    uint64_t triangles = 0, largest = 0;
    uint32_t largest_room = 0, lights = 0;
    std::set<uint32_t> floors;
    Vec3d lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (const Room& r : rooms) {
      const uint64_t n = r.SurfaceTriangleCount();
      triangles += n;
      if (n > largest) {
        largest = n;
        largest_room = r.id;
      }
      for (const Light& l : r.lights) EXPECT_EQ(l.id, lights++) << "light ids run in room order";
      floors.insert(r.floor);
      Vec3d rlo, rhi;
      RoomBounds(r, &rlo, &rhi);
      lo = Min(lo, rlo);
      hi = Max(hi, rhi);
    }
    EXPECT_EQ(meta.room_count, rooms.size());
    EXPECT_EQ(meta.light_count, lights);
    EXPECT_EQ(meta.floor_count, floors.size());
    EXPECT_EQ(meta.triangle_count, triangles);
    EXPECT_EQ(meta.largest_room_triangles, largest);
    EXPECT_EQ(meta.largest_room, largest_room);
    EXPECT_EQ(meta.units, "metres");
    EXPECT_EQ(meta.generator, preset);
    EXPECT_EQ(meta.seed, 5u);
    EXPECT_GT(meta.uncompressed_room_bytes, 0u);
    EXPECT_GT(meta.compressed_room_bytes, 0u);
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_NEAR(Coord(meta.bounds_lo, axis), Coord(lo, axis), 1e-9);
      EXPECT_NEAR(Coord(meta.bounds_hi, axis), Coord(hi, axis), 1e-9);
    }
    const nlohmann::json params = nlohmann::json::parse(meta.generator_params, nullptr, false);
    ASSERT_TRUE(params.is_object()) << meta.generator_params;
    EXPECT_EQ(params.value("preset", ""), preset);
    EXPECT_EQ(params.value("seed", uint64_t(0)), 5u);

    // The default view looks from inside the room it names.
    ReadTransaction txn;
    ASSERT_OK(db->env().BeginRead(&txn));
    View view;
    Status s = ReadView(txn, db->tables(), "default", &view);
    ASSERT_OK(s);
    ASSERT_LT(view.room, rooms.size());
    Vec3d rlo, rhi;
    RoomBounds(rooms[view.room], &rlo, &rhi);
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_GT(Coord(view.eye, axis), Coord(rlo, axis));
      EXPECT_LT(Coord(view.eye, axis), Coord(rhi, axis));
    }
  }
}

TEST(Modeler, LShapeMatchesThePapersFigures) {
  TempDir dir;
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("lshape"));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_NE(db, nullptr);
  const BuildingMeta meta = ReadMeta(*db);
  std::printf(
      "lshape: %u rooms, %u lights, %u floors, %llu triangles (avg %.0f, max %llu in "
      "room %u), %.1f MB raw, %.2f MB LZ4, generated in %.2f s\n",
      meta.room_count, meta.light_count, meta.floor_count, (unsigned long long)meta.triangle_count,
      double(meta.triangle_count) / meta.room_count,
      (unsigned long long)meta.largest_room_triangles, meta.largest_room,
      meta.uncompressed_room_bytes / 1e6, meta.compressed_room_bytes / 1e6, seconds);
  // Table 1: 336,500 polygons, 27 rooms, 24 lights, 2 floors; Table 2: 68,400 in the largest.
  EXPECT_EQ(meta.room_count, 27u);
  EXPECT_EQ(meta.light_count, 24u);
  EXPECT_EQ(meta.floor_count, 2u);
  EXPECT_NEAR(double(meta.triangle_count), 336500.0, 0.03 * 336500);
  EXPECT_NEAR(double(meta.largest_room_triangles), 68400.0, 0.05 * 68400);
  EXPECT_LT(seconds, 10.0);

  const std::vector<Room> rooms = ReadRooms(*db);
  bool mirror = false, stairwell = false;
  for (const Room& r : rooms) {
    SCOPED_TRACE(r.name);
    EXPECT_LE(r.lights.size(), 1u) << "at most one light per room";
    for (uint32_t t = 0; t < r.triangles.size(); ++t) {
      const uint16_t m = r.triangle_material[t];
      mirror |= m != kPortalMaterial && r.materials[m].kind == MaterialKind::kMirror;
    }
    for (const Portal& p : r.portals) {
      stairwell |= rooms[p.neighbour].floor != r.floor;
    }
    Vec3d lo, hi;
    RoomBounds(r, &lo, &hi);
    for (const Light& l : r.lights) {
      ASSERT_EQ(l.kind, LightKind::kRect);
      const Vec3f n = Cross(l.edge_u, l.edge_v);
      const float area = Length(n);
      EXPECT_LT(n.z, -0.999f * area) << "ceiling lights emit downward";
      EXPECT_NEAR(r.origin.z + l.position.z, hi.z - 0.01, 1e-5) << "1 cm below the ceiling";
      EXPECT_NEAR(l.power.x + l.power.y + l.power.z, 295.0f, 1.0f);
      // The visible panel: two triangles on the rectangle, facing down, radiance power/(pi A).
      int panel_triangles = 0;
      for (uint32_t t = 0; t < r.triangles.size(); ++t) {
        const uint16_t m = r.triangle_material[t];
        if (m == kPortalMaterial || MaxComponent(r.materials[m].emission) <= 0) continue;
        ++panel_triangles;
        const Material& mat = r.materials[m];
        EXPECT_EQ(mat.albedo, (Vec3f{0, 0, 0}));
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(mat.emission[c], l.power[c] / (M_PI * area), 1e-3 * mat.emission[c]);
        }
        EXPECT_LT(Normal(r, t).z, 0.0);
        for (int i = 0; i < 3; ++i) {
          const Vec3d v = WorldVertex(r, t, i);
          EXPECT_NEAR(v.z, r.origin.z + l.position.z, 1e-5);
          const Vec3d c = r.origin + Vec3d(l.position);
          EXPECT_GE(v.x, c.x + std::min(0.0f, l.edge_u.x + l.edge_v.x) - 1e-5);
          EXPECT_LE(v.x, c.x + std::max(0.0f, l.edge_u.x + l.edge_v.x) + 1e-5);
          EXPECT_GE(v.y, c.y + std::min(0.0f, l.edge_u.y + l.edge_v.y) - 1e-5);
          EXPECT_LE(v.y, c.y + std::max(0.0f, l.edge_u.y + l.edge_v.y) + 1e-5);
        }
      }
      EXPECT_EQ(panel_triangles, 2);
    }
  }
  EXPECT_TRUE(mirror) << "some room has a mirror";
  EXPECT_TRUE(stairwell) << "a portal connects the floors";

  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  View view;
  ASSERT_OK(ReadView(txn, db->tables(), "default", &view));
  const Room& seen_from = rooms[view.room];
  EXPECT_EQ(seen_from.floor, 0u);
  EXPECT_EQ(seen_from.lights.size(), 1u) << "the default view is in a lit room";
  EXPECT_FALSE(seen_from.portals.empty());
}

TEST(Modeler, LShapeFloorsOption) {
  TempDir dir;
  {
    std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("one"), Preset("lshape", 1, 1));
    ASSERT_NE(db, nullptr);
    const BuildingMeta meta = ReadMeta(*db);
    EXPECT_EQ(meta.room_count, 16u);
    EXPECT_EQ(meta.floor_count, 1u);
    EXPECT_EQ(meta.light_count, 15u);
  }
  {
    std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("three"), Preset("lshape", 1, 3));
    ASSERT_NE(db, nullptr);
    const BuildingMeta meta = ReadMeta(*db);
    EXPECT_EQ(meta.room_count, 38u);
    EXPECT_EQ(meta.floor_count, 3u);
    const std::vector<Room> rooms = ReadRooms(*db);
    int between_floors = 0;
    for (const Room& r : rooms) {
      EXPECT_OK(r.Validate());
      for (const Portal& p : r.portals) between_floors += rooms[p.neighbour].floor != r.floor;
    }
    // Two stairwells, each seen from both of its rooms.
    EXPECT_EQ(between_floors, 4);
  }
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("tall"), {}, &db));
  EXPECT_EQ(Generate(Preset("lshape", 1, 101), db.get()).code(), StatusCode::kInvalidArgument);
}

TEST(Modeler, TwoRoomsAndTheMergedRoomHoldTheSameSurfaces) {
  TempDir dir;
  std::unique_ptr<BuildingDb> split = GeneratedBuilding(dir.Sub("split"), Preset("two-rooms"));
  std::unique_ptr<BuildingDb> merged =
      GeneratedBuilding(dir.Sub("merged"), Preset("two-rooms-merged"));
  ASSERT_NE(split, nullptr);
  ASSERT_NE(merged, nullptr);
  const std::vector<Room> a = ReadRooms(*split), b = ReadRooms(*merged);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(a[0].origin, (Vec3d{0, 0, 0}));
  EXPECT_EQ(a[1].origin, (Vec3d{4, 0, 0}));
  EXPECT_EQ(b[0].origin, (Vec3d{0, 0, 0}));
  EXPECT_TRUE(b[0].portals.empty());

  std::vector<WorldTriangle> ta, tb;
  for (const Room& r : a) {
    for (uint32_t t = 0; t < r.triangles.size(); ++t) {
      if (r.triangle_material[t] != kPortalMaterial) ta.push_back(CanonicalTriangle(r, t, true));
    }
  }
  for (uint32_t t = 0; t < b[0].triangles.size(); ++t) {
    tb.push_back(CanonicalTriangle(b[0], t, true));
  }
  std::sort(ta.begin(), ta.end());
  std::sort(tb.begin(), tb.end());
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t i = 0; i < ta.size(); ++i) {
    ASSERT_TRUE(SameTriangle(ta[i], tb[i], 1e-5)) << "triangle " << i;
    EXPECT_EQ(ta[i].albedo, tb[i].albedo);
  }

  // The partition at x = 4 has both faces in the merged room, around an open door.
  int facing_west = 0, facing_east = 0;
  for (uint32_t t = 0; t < b[0].triangles.size(); ++t) {
    bool on_partition = true;
    for (int i = 0; i < 3; ++i) on_partition &= WorldVertex(b[0], t, i).x == 4.0;
    if (!on_partition) continue;
    (Normal(b[0], t).x < 0 ? facing_west : facing_east)++;
  }
  EXPECT_GT(facing_west, 0);
  EXPECT_EQ(facing_west, facing_east);

  // The same light, in world coordinates.
  ASSERT_EQ(a[0].lights.size(), 1u);
  ASSERT_TRUE(a[1].lights.empty());
  ASSERT_EQ(b[0].lights.size(), 1u);
  for (const Room* r : {&a[0], &b[0]}) {
    const Light& l = r->lights[0];
    EXPECT_EQ(l.kind, LightKind::kPoint);
    EXPECT_EQ(r->origin + Vec3d(l.position), (Vec3d{2, 2, 2.5}));
    EXPECT_EQ(l.power, (Vec3f{100, 100, 100}));
  }

  // The same view, from room 0.
  View va, vb;
  {
    ReadTransaction txn;
    ASSERT_OK(split->env().BeginRead(&txn));
    ASSERT_OK(ReadView(txn, split->tables(), "default", &va));
  }
  {
    ReadTransaction txn;
    ASSERT_OK(merged->env().BeginRead(&txn));
    ASSERT_OK(ReadView(txn, merged->tables(), "default", &vb));
  }
  EXPECT_EQ(va.room, 0u);
  EXPECT_EQ(vb.room, 0u);
  EXPECT_EQ(va.eye, vb.eye);
  EXPECT_EQ(va.target, vb.target);
}

TEST(Modeler, TwoRoomsDoorIsCoveredByPortalsInBothRooms) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("two-rooms"));
  ASSERT_NE(db, nullptr);
  const std::vector<Room> rooms = ReadRooms(*db);
  ASSERT_EQ(rooms.size(), 2u);
  for (const Room& r : rooms) {
    ASSERT_EQ(r.portals.size(), 1u);
    const Portal& p = r.portals[0];
    EXPECT_EQ(p.neighbour, 1 - r.id);
    double area = 0;
    for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
      area += 0.5 * LengthD(Normal(r, t));
      // Facing into its own room.
      EXPECT_EQ(Normal(r, t).x > 0, r.id == 0 ? false : true);
      for (int i = 0; i < 3; ++i) {
        const Vec3d v = WorldVertex(r, t, i);
        EXPECT_EQ(v.x, 4.0);
        EXPECT_GE(v.y, 1.5 - 1e-6);
        EXPECT_LE(v.y, 2.5 + 1e-6);
        EXPECT_GE(v.z, 0.0);
        EXPECT_LE(v.z, 2.1 + 1e-6);
      }
    }
    EXPECT_NEAR(area, 1.0 * 2.1, 1e-5);
  }
  // A table in room 1 (surface triangles beyond its six walls).
  EXPECT_GT(rooms[1].SurfaceTriangleCount(), rooms[0].SurfaceTriangleCount() + 100);
}

TEST(Modeler, BoxIsTheAnalyticScene) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("box"));
  ASSERT_NE(db, nullptr);
  const std::vector<Room> rooms = ReadRooms(*db);
  ASSERT_EQ(rooms.size(), 1u);
  const Room& r = rooms[0];
  Vec3d lo, hi;
  RoomBounds(r, &lo, &hi);
  EXPECT_EQ(lo, (Vec3d{0, 0, 0}));
  EXPECT_EQ(hi, (Vec3d{4, 4, 3}));
  EXPECT_TRUE(r.portals.empty());
  for (uint32_t t = 0; t < r.triangles.size(); ++t) {
    const Material& m = r.materials[r.triangle_material[t]];
    EXPECT_EQ(m.kind, MaterialKind::kDiffuse);
    EXPECT_EQ(m.albedo, (Vec3f{0.5f, 0.5f, 0.5f}));
    EXPECT_EQ(m.emission, (Vec3f{0, 0, 0}));
    EXPECT_GE(ShellFaceOf(r, t, lo, hi), 0) << "nothing but the six walls";
  }
  ASSERT_EQ(r.lights.size(), 1u);
  EXPECT_EQ(r.lights[0].kind, LightKind::kPoint);
  EXPECT_EQ(r.lights[0].position, (Vec3f{2, 2, 1.5f}));
  EXPECT_EQ(r.lights[0].power, (Vec3f{100, 100, 100}));
  // The walls' area is the box's: 2 (16 + 12 + 12) m^2.
  double area = 0;
  for (uint32_t t = 0; t < r.triangles.size(); ++t) area += 0.5 * LengthD(Normal(r, t));
  EXPECT_NEAR(area, 80.0, 1e-9);
}

// Room A's portals to B and B's portals to A cover the same world triangles.
void ExpectSymmetricPortals(const std::vector<Room>& rooms) {
  std::map<std::pair<uint32_t, uint32_t>, std::vector<WorldTriangle>> sides;
  for (const Room& r : rooms) {
    for (const Portal& p : r.portals) {
      std::vector<WorldTriangle>& side = sides[{r.id, p.neighbour}];
      for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
        side.push_back(CanonicalTriangle(r, t, false));
      }
    }
  }
  ASSERT_FALSE(sides.empty());
  for (auto& [key, triangles] : sides) {
    SCOPED_TRACE("portal " + std::to_string(key.first) + " -> " + std::to_string(key.second));
    auto other = sides.find({key.second, key.first});
    ASSERT_NE(other, sides.end()) << "no portal back";
    std::vector<WorldTriangle> mine = triangles, theirs = other->second;
    std::sort(mine.begin(), mine.end());
    std::sort(theirs.begin(), theirs.end());
    ASSERT_EQ(mine.size(), theirs.size());
    for (size_t i = 0; i < mine.size(); ++i) EXPECT_TRUE(SameTriangle(mine[i], theirs[i], 1e-5));
  }
}

TEST(Modeler, PortalsAreSymmetric) {
  for (const char* preset : {"two-rooms", "lshape"}) {
    SCOPED_TRACE(preset);
    TempDir dir;
    std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset(preset, 1, 3));
    ASSERT_NE(db, nullptr);
    ExpectSymmetricPortals(ReadRooms(*db));
  }
}

// A few hundred rays from points inside each room, above the furniture: every one must hit a
// triangle (a wall, a piece or a portal), or the room has a hole.
TEST(Modeler, EveryRoomIsClosed) {
  std::unique_ptr<RayDevice> device;
  ASSERT_OK(RayDevice::Create(&device));
  for (const std::string& preset : kPresets) {
    SCOPED_TRACE(preset);
    TempDir dir;
    std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset(preset));
    ASSERT_NE(db, nullptr);
    SplitMix64 rng(12345);
    for (const Room& r : ReadRooms(*db)) {
      SCOPED_TRACE(r.name);
      std::unique_ptr<RoomAccel> accel;
      ASSERT_OK(EmbreeRoomAccel::Build(*device, r, &accel));
      Vec3d lo, hi;
      RoomBounds(r, &lo, &hi);
      const Vec3f size = (hi - lo).ToFloat();
      int misses = 0;
      for (int point = 0; point < 4; ++point) {
        const Vec3f o{float(size.x * rng.Uniform(0.1, 0.9)), float(size.y * rng.Uniform(0.1, 0.9)),
                      float(size.z * 0.9)};
        for (int ray = 0; ray < 100; ++ray) {
          const double z = rng.Uniform(-1, 1), phi = rng.Uniform(0, 2 * M_PI);
          const double s = std::sqrt(1 - z * z);
          const Vec3f d{float(s * std::cos(phi)), float(s * std::sin(phi)), float(z)};
          misses += !accel->Intersect(o, Normalize(d), 0.0f, INFINITY).has_value();
        }
      }
      EXPECT_EQ(misses, 0);
    }
  }
}

TEST(Modeler, WallsFaceIntoTheirRoom) {
  for (const std::string& preset : kPresets) {
    SCOPED_TRACE(preset);
    TempDir dir;
    std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset(preset));
    ASSERT_NE(db, nullptr);
    for (const Room& r : ReadRooms(*db)) {
      Vec3d lo, hi;
      RoomBounds(r, &lo, &hi);
      const Vec3d centre{0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), 0.5 * (lo.z + hi.z)};
      int shell = 0, wrong = 0;
      for (uint32_t t = 0; t < r.triangles.size(); ++t) {
        const int face = ShellFaceOf(r, t, lo, hi);
        if (face < 0) continue;
        ++shell;
        // Inward: along the face's axis, towards the centre.
        const double n = Coord(Normal(r, t), face / 2);
        const double towards = Coord(centre, face / 2) - Coord(WorldVertex(r, t, 0), face / 2);
        wrong += n * towards <= 0;
      }
      EXPECT_GE(shell, 12) << r.name;
      EXPECT_EQ(wrong, 0) << r.name;
    }
  }
}

// The six walls and the portals of every room form one closed surface whose triangles share
// their vertices: no gap, no T-junction for a photon to slip through.
TEST(Modeler, ShellsAreWatertight) {
  for (const char* preset : {"box", "two-rooms", "lshape"}) {
    SCOPED_TRACE(preset);
    TempDir dir;
    std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset(preset, 1, 3));
    ASSERT_NE(db, nullptr);
    for (const Room& r : ReadRooms(*db)) {
      Vec3d lo, hi;
      RoomBounds(r, &lo, &hi);
      std::vector<uint32_t> shell;
      for (uint32_t t = 0; t < r.triangles.size(); ++t) {
        if (r.triangle_material[t] == kPortalMaterial || ShellFaceOf(r, t, lo, hi) >= 0) {
          shell.push_back(t);
        }
      }
      EXPECT_EQ(testing::UnmatchedEdges(r, shell), 0) << r.name;
    }
  }
}

// Furniture (everything off the room's six walls) stays inside the room, off the walls, and out
// of a slab around every portal: portals stay unobstructed.
TEST(Modeler, FurnitureStaysInsideAndClearOfPortals) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("lshape", 3, 3));
  ASSERT_NE(db, nullptr);
  for (const Room& r : ReadRooms(*db)) {
    SCOPED_TRACE(r.name);
    Vec3d lo, hi;
    RoomBounds(r, &lo, &hi);
    struct Slab {
      Vec3d lo, hi;
    };
    std::vector<Slab> slabs;
    for (const Portal& p : r.portals) {
      Slab s{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
      for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
        for (int i = 0; i < 3; ++i) {
          s.lo = Min(s.lo, WorldVertex(r, t, i));
          s.hi = Max(s.hi, WorldVertex(r, t, i));
        }
      }
      for (int axis = 0; axis < 3; ++axis) {
        const bool normal = Coord(s.hi, axis) - Coord(s.lo, axis) < 1e-6;
        const double grow = normal ? 0.15 : 0.05;
        (axis == 0 ? s.lo.x : axis == 1 ? s.lo.y : s.lo.z) -= grow;
        (axis == 0 ? s.hi.x : axis == 1 ? s.hi.y : s.hi.z) += grow;
      }
      slabs.push_back(s);
    }
    int outside = 0, blocking = 0;
    for (uint32_t t = 0; t < r.triangles.size(); ++t) {
      if (r.triangle_material[t] == kPortalMaterial || ShellFaceOf(r, t, lo, hi) >= 0) continue;
      Vec3d tlo{INFINITY, INFINITY, INFINITY}, thi{-INFINITY, -INFINITY, -INFINITY};
      for (int i = 0; i < 3; ++i) {
        const Vec3d v = WorldVertex(r, t, i);
        tlo = Min(tlo, v);
        thi = Max(thi, v);
        for (int axis = 0; axis < 3; ++axis) {
          outside += Coord(v, axis) < Coord(lo, axis) + 1.5e-3 ||
                     Coord(v, axis) > Coord(hi, axis) - 1.5e-3;
        }
      }
      for (const Slab& s : slabs) {
        blocking += tlo.x < s.hi.x && thi.x > s.lo.x && tlo.y < s.hi.y && thi.y > s.lo.y &&
                    tlo.z < s.hi.z && thi.z > s.lo.z;
      }
    }
    EXPECT_EQ(outside, 0);
    EXPECT_EQ(blocking, 0);
  }
}

// Every record of every table, as (table, key, value) bytes.
std::vector<std::string> Dump(BuildingDb& db) {
  std::vector<std::string> out;
  ReadTransaction txn;
  EXPECT_OK(db.env().BeginRead(&txn));
  const BuildingTables& t = db.tables();
  for (const Table* table : {&t.meta, &t.rooms, &t.grids, &t.pending, &t.impacts, &t.maps, &t.rays,
                             &t.lightvis, &t.stats, &t.run}) {
    Cursor c;
    EXPECT_OK(txn.OpenCursor(*table, &c));
    EXPECT_OK(c.SeekToFirst());
    while (c.Valid()) {
      out.push_back(table->name() + "/" + c.key().ToString() + "=" + c.value().bytes().ToString());
      EXPECT_OK(c.Next());
    }
  }
  return out;
}

TEST(Modeler, GenerationIsDeterministic) {
  for (const std::string& preset : kPresets) {
    SCOPED_TRACE(preset);
    TempDir dir;
    std::unique_ptr<BuildingDb> a = GeneratedBuilding(dir.Sub("a"), Preset(preset, 42));
    std::unique_ptr<BuildingDb> b = GeneratedBuilding(dir.Sub("b"), Preset(preset, 42));
    ASSERT_NE(a, nullptr);
    ASSERT_NE(b, nullptr);
    const std::vector<std::string> da = Dump(*a), db = Dump(*b);
    ASSERT_EQ(da.size(), db.size());
    for (size_t i = 0; i < da.size(); ++i) EXPECT_TRUE(da[i] == db[i]) << "record " << i;
  }
  // Another seed furnishes the building differently.
  TempDir dir;
  std::unique_ptr<BuildingDb> a = GeneratedBuilding(dir.Sub("a"), Preset("lshape", 42));
  std::unique_ptr<BuildingDb> b = GeneratedBuilding(dir.Sub("b"), Preset("lshape", 43));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_NE(Dump(*a), Dump(*b));
}

TEST(Modeler, ProgressReportsEveryRoom) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("db"), {}, &db));
  std::vector<std::pair<uint32_t, uint32_t>> calls;
  ASSERT_TRUE(Generate(Preset("lshape", 1, 1), db.get(), [&](uint32_t done, uint32_t total) {
                calls.push_back({done, total});
              }).ok());
  ASSERT_EQ(calls.size(), 16u);
  for (uint32_t i = 0; i < calls.size(); ++i) {
    EXPECT_EQ(calls[i].first, i + 1);
    EXPECT_EQ(calls[i].second, 16u);
  }
}

}  // namespace
}  // namespace cellar
