// The paper's large buildings (zbuilding, octagon, tower) against Tables 1-2, on a few floors:
// counts, validity, closed and watertight rooms, symmetric portals, stairwells, views,
// determinism whatever the threads, bounded memory and the refusal of a building the disk cannot
// hold. Rooms are read back one at a time: a tower floor does not fit in a test's memory whole.

#include <gtest/gtest.h>
#include <sys/statvfs.h>
#include <xxhash.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "accel/room_accel.h"
#include "engine/process_memory.h"
#include "modeler/generate.h"
#include "modeler/presets.h"
#include "base/split_mix64.h"
#include "tests/modeler/building_test_util.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

using testing::CanonicalTriangle;
using testing::FileDigest;
using testing::ForEachRoom;
using testing::Preset;
using testing::ReadMeta;
using testing::RoomBounds;
using testing::SameTriangle;
using testing::WorldTriangle;
using testing::WorldVertex;

double Coord(const Vec3d& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }
Vec3d CrossD(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double LengthD(Vec3d a) { return std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z); }

// A room's vertices in world coordinates, computed once: a tower room has ~60,000 triangles.
std::vector<Vec3d> WorldVertices(const Room& r) {
  std::vector<Vec3d> world;
  world.reserve(r.vertices.size());
  for (const Vec3f& v : r.vertices) world.push_back(r.origin + Vec3d(v));
  return world;
}

// The face of the box [lo, hi] that the triangle (a, b, c) lies in, 2 * axis + (0 min side, 1 max
// side), or -1.
int ShellFaceOf(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& lo, const Vec3d& hi) {
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const double plane = Coord(side ? hi : lo, axis);
      if (std::abs(Coord(a, axis) - plane) < 1e-5 && std::abs(Coord(b, axis) - plane) < 1e-5 &&
          std::abs(Coord(c, axis) - plane) < 1e-5) {
        return 2 * axis + side;
      }
    }
  }
  return -1;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

void PrintFigures(const char* label, const BuildingMeta& m, double seconds, uint64_t file_bytes) {
  std::printf(
      "%s: %u rooms, %u lights, %u floors, %llu triangles (avg %.0f, max %llu in room %u), "
      "%.1f MB raw, %.1f MB LZ4, %.1f MB file, generated in %.2f s (%.1f M triangles/s)\n",
      label, m.room_count, m.light_count, m.floor_count, (unsigned long long)m.triangle_count,
      double(m.triangle_count) / m.room_count, (unsigned long long)m.largest_room_triangles,
      m.largest_room, m.uncompressed_room_bytes / 1e6, m.compressed_room_bytes / 1e6,
      file_bytes / 1e6, seconds, m.triangle_count / seconds / 1e6);
}

// What a streamed pass over a building saw.
struct BuildingSurvey {
  uint64_t triangles = 0, largest = 0;
  uint32_t largest_room = 0, rooms = 0, lights = 0;
  std::set<uint32_t> floors;
  std::vector<uint64_t> triangles_per_floor;
  Vec3d lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  int floor_crossings = 0;  // portals to a room on another floor (each stairwell counts twice)
  size_t most_portals = 0;  // in one room
  // Rooms whose local vertices repeat an earlier room's: the same geometry twice (instancing).
  int repeated_geometry = 0;
  double seconds = 0;
  std::map<std::pair<uint32_t, uint32_t>, std::vector<WorldTriangle>> portal_sides;
};

// Every room, one at a time: valid, its origin at its min corner, no degenerate triangle, plausible
// materials, walls facing in, a watertight shell (walls and portals share every edge), closed to
// rays from inside (shell and portals alone), furniture inside and clear of every portal. Returns
// the totals to compare with the meta.
BuildingSurvey SurveyBuilding(BuildingDb& db, RayDevice& device) {
  BuildingSurvey s;
  const auto start = std::chrono::steady_clock::now();
  const uint32_t room_count = ReadMeta(db).room_count;
  SplitMix64 rng(12345);
  std::set<uint64_t> geometry;
  ForEachRoom(db, [&](const Room& r) {
    SCOPED_TRACE(r.name);
    EXPECT_EQ(r.id, s.rooms);
    EXPECT_TRUE(r.Validate().ok()) << r.Validate().ToString();
    Vec3d lo, hi;
    RoomBounds(r, &lo, &hi);
    EXPECT_NEAR(lo.x, r.origin.x, 1e-6);
    EXPECT_NEAR(lo.y, r.origin.y, 1e-6);
    EXPECT_NEAR(lo.z, r.origin.z, 1e-6);
    s.lo = Min(s.lo, lo);
    s.hi = Max(s.hi, hi);
    for (const Material& m : r.materials) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_GE(m.albedo[c], 0.0f) << m.name;
        EXPECT_LT(m.albedo[c], 1.0f) << m.name;
      }
    }
    const Vec3d centre{0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), 0.5 * (lo.z + hi.z)};
    int degenerate = 0, facing_out = 0, outside = 0, blocking = 0;
    std::vector<uint32_t> shell;
    // Slabs around the portals that furniture must stay out of.
    std::vector<std::pair<Vec3d, Vec3d>> slabs;
    for (const Portal& p : r.portals) {
      EXPECT_LT(p.neighbour, room_count);
      EXPECT_NE(p.neighbour, r.id);
      EXPECT_GT(p.triangle_count, 0u);
      Vec3d slo{INFINITY, INFINITY, INFINITY}, shi{-INFINITY, -INFINITY, -INFINITY};
      std::vector<WorldTriangle>& side = s.portal_sides[{r.id, p.neighbour}];
      for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
        side.push_back(CanonicalTriangle(r, t, false));
        for (int i = 0; i < 3; ++i) {
          slo = Min(slo, WorldVertex(r, t, i));
          shi = Max(shi, WorldVertex(r, t, i));
        }
      }
      for (int axis = 0; axis < 3; ++axis) {
        const double grow = Coord(shi, axis) - Coord(slo, axis) < 1e-6 ? 0.15 : 0.05;
        (axis == 0 ? slo.x : axis == 1 ? slo.y : slo.z) -= grow;
        (axis == 0 ? shi.x : axis == 1 ? shi.y : shi.z) += grow;
      }
      slabs.push_back({slo, shi});
    }
    s.repeated_geometry +=
        !geometry.insert(XXH3_64bits(r.vertices.data(), r.vertices.size() * sizeof(Vec3f))).second;
    const std::vector<Vec3d> world = WorldVertices(r);
    for (uint32_t t = 0; t < r.triangles.size(); ++t) {
      const Vec3d& a = world[r.triangles[t].v[0]];
      const Vec3d& b = world[r.triangles[t].v[1]];
      const Vec3d& c = world[r.triangles[t].v[2]];
      const Vec3d normal = CrossD(b - a, c - a);
      degenerate += LengthD(normal) <= 1e-10;
      if (r.triangle_material[t] == kPortalMaterial) {
        shell.push_back(t);
        continue;
      }
      const int face = ShellFaceOf(a, b, c, lo, hi);
      if (face >= 0) {
        shell.push_back(t);
        const double towards = Coord(centre, face / 2) - Coord(a, face / 2);
        facing_out += Coord(normal, face / 2) * towards <= 0;
        continue;
      }
      const Vec3d tlo = Min(a, Min(b, c)), thi = Max(a, Max(b, c));
      for (int axis = 0; axis < 3; ++axis) {
        outside += Coord(tlo, axis) < Coord(lo, axis) + 1.5e-3 ||
                   Coord(thi, axis) > Coord(hi, axis) - 1.5e-3;
      }
      for (const auto& [slo, shi] : slabs) {
        blocking += tlo.x < shi.x && thi.x > slo.x && tlo.y < shi.y && thi.y > slo.y &&
                    tlo.z < shi.z && thi.z > slo.z;
      }
    }
    EXPECT_EQ(degenerate, 0);
    EXPECT_EQ(facing_out, 0) << "walls face into their room";
    EXPECT_EQ(outside, 0) << "furniture stays inside, off the walls";
    EXPECT_EQ(blocking, 0) << "furniture stays clear of the portals";
    EXPECT_EQ(testing::UnmatchedEdges(r, shell), 0) << "the shell is watertight";

    // Rays from inside must all hit the shell or a portal: no hole, whatever the furniture hides.
    Room bare;
    bare.id = r.id;
    bare.origin = r.origin;
    bare.vertices = r.vertices;
    bare.materials = r.materials;
    for (uint32_t t : shell) {
      bare.triangles.push_back(r.triangles[t]);
      bare.triangle_material.push_back(
          r.triangle_material[t] == kPortalMaterial ? 0 : r.triangle_material[t]);
    }
    std::unique_ptr<RoomAccel> accel;
    ASSERT_OK(EmbreeRoomAccel::Build(device, bare, &accel));
    const Vec3f size = (hi - lo).ToFloat();
    int misses = 0;
    for (int point = 0; point < 2; ++point) {
      const Vec3f o{float(size.x * rng.Uniform(0.1, 0.9)), float(size.y * rng.Uniform(0.1, 0.9)),
                    float(size.z * rng.Uniform(0.1, 0.9))};
      for (int ray = 0; ray < 64; ++ray) {
        const double z = rng.Uniform(-1, 1), phi = rng.Uniform(0, 2 * M_PI);
        const double sz = std::sqrt(1 - z * z);
        const Vec3f d{float(sz * std::cos(phi)), float(sz * std::sin(phi)), float(z)};
        misses += !accel->Intersect(o, Normalize(d), 0.0f, INFINITY).has_value();
      }
    }
    EXPECT_EQ(misses, 0) << "the room is closed";

    const uint64_t n = r.SurfaceTriangleCount();
    s.triangles += n;
    if (n > s.largest) {
      s.largest = n;
      s.largest_room = r.id;
    }
    for (const Light& l : r.lights) EXPECT_EQ(l.id, s.lights++) << "light ids run in room order";
    s.floors.insert(r.floor);
    if (s.triangles_per_floor.size() <= r.floor) s.triangles_per_floor.resize(r.floor + 1);
    s.triangles_per_floor[r.floor] += n;
    s.most_portals = std::max(s.most_portals, r.portals.size());
    ++s.rooms;
  });
  // Floors: each portal's far side is known only once every room was read.
  for (const auto& [key, triangles] : s.portal_sides) {
    // A portal between floors covers a horizontal hole: its triangles are flat in z.
    const WorldTriangle& t = triangles.front();
    s.floor_crossings += t.v[0].z == t.v[1].z && t.v[1].z == t.v[2].z;
  }
  s.seconds = Seconds(start);
  return s;
}

// The meta says what the survey saw, and every portal has its twin on the other side.
void ExpectMetaAndPortalsMatch(BuildingDb& db, const BuildingSurvey& s, const std::string& preset) {
  const BuildingMeta meta = ReadMeta(db);
  EXPECT_EQ(meta.room_count, s.rooms);
  EXPECT_EQ(meta.light_count, s.lights);
  EXPECT_EQ(meta.floor_count, s.floors.size());
  EXPECT_EQ(meta.triangle_count, s.triangles);
  EXPECT_EQ(meta.largest_room_triangles, s.largest);
  EXPECT_EQ(meta.largest_room, s.largest_room);
  EXPECT_EQ(meta.generator, preset);
  EXPECT_EQ(s.repeated_geometry, 0) << "every room is tessellated on its own";
  std::printf("%s: %u rooms read back and checked in %.2f s\n", preset.c_str(), s.rooms, s.seconds);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(Coord(meta.bounds_lo, axis), Coord(s.lo, axis), 1e-9);
    EXPECT_NEAR(Coord(meta.bounds_hi, axis), Coord(s.hi, axis), 1e-9);
  }
  for (const auto& [key, triangles] : s.portal_sides) {
    SCOPED_TRACE("portal " + std::to_string(key.first) + " -> " + std::to_string(key.second));
    auto other = s.portal_sides.find({key.second, key.first});
    ASSERT_NE(other, s.portal_sides.end()) << "no portal back";
    std::vector<WorldTriangle> mine = triangles, theirs = other->second;
    std::sort(mine.begin(), mine.end());
    std::sort(theirs.begin(), theirs.end());
    ASSERT_EQ(mine.size(), theirs.size());
    for (size_t i = 0; i < mine.size(); ++i) EXPECT_TRUE(SameTriangle(mine[i], theirs[i], 1e-5));
  }
}

// The default view stands in a lit, furnished room and looks through one of its doors: the first
// thing along the line of sight is a portal.
void ExpectDefaultViewThroughADoor(BuildingDb& db, RayDevice& device) {
  ReadTransaction txn;
  ASSERT_OK(db.env().BeginRead(&txn));
  View view;
  ASSERT_OK(ReadView(txn, db.tables(), "default", &view));
  Room r;
  ASSERT_OK(ReadRoom(txn, db.tables(), view.room, &r));
  SCOPED_TRACE(r.name);
  EXPECT_EQ(r.floor, 0u);
  EXPECT_FALSE(r.lights.empty()) << "the view's room is lit";
  EXPECT_GT(r.SurfaceTriangleCount(), 10'000u) << "and furnished";
  Vec3d lo, hi;
  RoomBounds(r, &lo, &hi);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_GT(Coord(view.eye, axis), Coord(lo, axis));
    EXPECT_LT(Coord(view.eye, axis), Coord(hi, axis));
  }
  std::unique_ptr<RoomAccel> accel;
  ASSERT_OK(EmbreeRoomAccel::Build(device, r, &accel));
  const Vec3f eye = (view.eye - r.origin).ToFloat();
  const Vec3f dir = Normalize((view.target - view.eye).ToFloat());
  std::optional<RayHit> hit = accel->Intersect(eye, dir, 0.0f, INFINITY);
  ASSERT_TRUE(hit.has_value());
  EXPECT_GE(r.PortalOfTriangle(hit->triangle), 0) << "the view looks through a door";
}

std::unique_ptr<RayDevice> Device() {
  std::unique_ptr<RayDevice> device;
  EXPECT_OK(RayDevice::Create(&device));
  return device;
}

uint64_t Estimate(const std::string& preset, uint32_t floors) {
  uint64_t bytes = 0;
  EXPECT_OK(EstimateDatabaseBytes(Preset(preset, 1, floors), &bytes));
  return bytes;
}

// --- Z-Building ----------------------------------------------------------------------------------

TEST(Modeler, ZBuildingMatchesThePapersFigures) {
  TempDir dir;
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("zbuilding"));
  const double seconds = Seconds(start);
  ASSERT_NE(db, nullptr);
  const BuildingMeta meta = ReadMeta(*db);
  PrintFigures("zbuilding", meta, seconds, db->env().FileBytes());
  // Table 1: 1,074,000 polygons, 22 rooms, 15 lights, 1 floor; Table 2: 48,816 per room on
  // average, 217,429 in the largest.
  EXPECT_EQ(meta.room_count, 22u);
  EXPECT_EQ(meta.light_count, 15u);
  EXPECT_EQ(meta.floor_count, 1u);
  EXPECT_NEAR(double(meta.triangle_count), 1'074'000.0, 0.03 * 1'074'000);
  EXPECT_NEAR(double(meta.triangle_count) / meta.room_count, 48'816.0, 0.03 * 48'816);
  EXPECT_NEAR(double(meta.largest_room_triangles), 217'429.0, 0.05 * 217'429);
  EXPECT_EQ(nlohmann::json::parse(meta.generator_params).value("floors", 0), 1);
  // The size estimate the disk check uses is close to the real thing.
  EXPECT_NEAR(double(db->env().FileBytes()), double(Estimate("zbuilding", 1)),
              0.1 * double(db->env().FileBytes()));

  std::unique_ptr<RayDevice> device = Device();
  const BuildingSurvey s = SurveyBuilding(*db, *device);
  ExpectMetaAndPortalsMatch(*db, s, "zbuilding");
  EXPECT_EQ(s.floor_crossings, 0);
  ExpectDefaultViewThroughADoor(*db, *device);
}

TEST(Modeler, ZBuildingFloorsAreStackedCopies) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("zbuilding", 1, 2));
  ASSERT_NE(db, nullptr);
  const BuildingMeta meta = ReadMeta(*db);
  EXPECT_EQ(meta.room_count, 44u);
  EXPECT_EQ(meta.light_count, 30u);
  EXPECT_EQ(meta.floor_count, 2u);
  std::unique_ptr<RayDevice> device = Device();
  const BuildingSurvey s = SurveyBuilding(*db, *device);
  ExpectMetaAndPortalsMatch(*db, s, "zbuilding");
  EXPECT_EQ(s.floor_crossings, 2) << "one stairwell, seen from both of its rooms";
  ASSERT_EQ(s.triangles_per_floor.size(), 2u);
  // Each floor is furnished to the same budget: Z-Building_021 and _101 of Table 3 are 21 and
  // 101 of them (22.6 and 108 million triangles).
  for (uint64_t floor : s.triangles_per_floor) EXPECT_NEAR(double(floor), 1'074'000.0, 0.03e6);
  EXPECT_NEAR(21.0 * s.triangles_per_floor[1], 22.6e6, 0.03 * 22.6e6);
  EXPECT_NEAR(101.0 * s.triangles_per_floor[1], 108e6, 0.03 * 108e6);
  EXPECT_NEAR(double(Estimate("zbuilding", 101)), 101.0 * double(Estimate("zbuilding", 1)),
              0.01 * 101.0 * double(Estimate("zbuilding", 1)));
}

// --- Octagon -------------------------------------------------------------------------------------

TEST(Modeler, OctagonMatchesThePapersFigures) {
  TempDir dir;
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("octagon"));
  const double seconds = Seconds(start);
  ASSERT_NE(db, nullptr);
  const BuildingMeta meta = ReadMeta(*db);
  PrintFigures("octagon", meta, seconds, db->env().FileBytes());
  // Table 1: 5,250,000 polygons, 232 rooms, 155 lights, 3 floors; Table 2: 22,621 per room on
  // average, 451,606 in the largest, "more than 400K triangles".
  EXPECT_EQ(meta.room_count, 232u);
  EXPECT_EQ(meta.light_count, 155u);
  EXPECT_EQ(meta.floor_count, 3u);
  EXPECT_NEAR(double(meta.triangle_count), 5'250'000.0, 0.03 * 5'250'000);
  EXPECT_NEAR(double(meta.triangle_count) / meta.room_count, 22'621.0, 0.03 * 22'621);
  EXPECT_NEAR(double(meta.largest_room_triangles), 451'606.0, 0.05 * 451'606);
  EXPECT_GT(meta.largest_room_triangles, 400'000u);
  EXPECT_NEAR(double(db->env().FileBytes()), double(Estimate("octagon", 3)),
              0.1 * double(db->env().FileBytes()));

  std::unique_ptr<RayDevice> device = Device();
  const BuildingSurvey s = SurveyBuilding(*db, *device);
  ExpectMetaAndPortalsMatch(*db, s, "octagon");
  EXPECT_EQ(s.floor_crossings, 8) << "two stair cores, two stairwells each, both sides";
  // The hall opens on the ring through eight doors, corridors on far more.
  EXPECT_GE(s.most_portals, 8u);
  ExpectDefaultViewThroughADoor(*db, *device);
}

// --- Tower ---------------------------------------------------------------------------------------

TEST(Modeler, TowerFloorMatchesThePapersFigures) {
  TempDir dir;
  const auto start = std::chrono::steady_clock::now();
  GenerateOptions two_threads = Preset("tower", 1, 1);
  two_threads.threads = 2;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), two_threads);
  const double seconds = Seconds(start);
  ASSERT_NE(db, nullptr);
  const BuildingMeta meta = ReadMeta(*db);
  PrintFigures("tower --floors 1", meta, seconds, db->env().FileBytes());
  // Table 1 for 100 floors: 1.074 billion polygons, 17.8K rooms, 61K lights; Table 2: 60,134 per
  // room on average, 172,772 in the largest. One floor holds a hundredth.
  EXPECT_EQ(meta.room_count, 178u);
  EXPECT_EQ(meta.light_count, 610u);
  EXPECT_EQ(meta.floor_count, 1u);
  EXPECT_NEAR(double(meta.triangle_count), 10.74e6, 0.03 * 10.74e6);
  EXPECT_NEAR(double(meta.triangle_count) / meta.room_count, 60'134.0, 0.03 * 60'134);
  EXPECT_NEAR(double(meta.largest_room_triangles), 172'772.0, 0.05 * 172'772);
  EXPECT_EQ(100 * meta.room_count, 17'800u);
  EXPECT_EQ(100 * meta.light_count, 61'000u);
  EXPECT_NEAR(100.0 * double(meta.triangle_count), 1.074e9, 0.03 * 1.074e9);
  EXPECT_GE(double(meta.light_count) / meta.room_count, 3.4) << "several lights per room";
  EXPECT_NEAR(double(db->env().FileBytes()), double(Estimate("tower", 1)),
              0.1 * double(db->env().FileBytes()));
  EXPECT_NEAR(double(Estimate("tower", 100)), 100.0 * double(Estimate("tower", 1)),
              0.01 * 100.0 * double(Estimate("tower", 1)));

  std::unique_ptr<RayDevice> device = Device();
  ExpectDefaultViewThroughADoor(*db, *device);
  // "A corridor with a high number of portals".
  size_t most_portals = 0;
  ForEachRoom(*db, [&](const Room& r) { most_portals = std::max(most_portals, r.portals.size()); });
  EXPECT_GE(most_portals, 40u);

  // Built on one thread instead of every core, the database is the same, byte for byte.
  db.reset();
  GenerateOptions one_thread = Preset("tower", 1, 1);
  one_thread.threads = 1;
  ASSERT_NE(GeneratedBuilding(dir.Sub("one thread"), one_thread), nullptr);
  EXPECT_EQ(FileDigest(dir.Sub("db") + "/data.mdb"),
            FileDigest(dir.Sub("one thread") + "/data.mdb"));
}

TEST(Modeler, TowerFloorsScaleAndStayValid) {
  TempDir dir;
  GenerateOptions options = Preset("tower", 1, 2);
  PeakMemory peak;
  peak.Sample();
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("db"), {.sync = SyncMode::kNone}, &db));
  const auto start = std::chrono::steady_clock::now();
  ASSERT_OK(Generate(options, db.get(), [&](uint32_t, uint32_t) { peak.Sample(); }));
  const double seconds = Seconds(start);
  const BuildingMeta meta = ReadMeta(*db);
  PrintFigures("tower --floors 2", meta, seconds, db->env().FileBytes());
  std::printf("tower --floors 2: peak RssAnon %.1f MB during generation\n", peak.anon_bytes / 1e6);
  // Streaming room by room: memory does not grow with the building.
  EXPECT_LT(peak.anon_bytes, uint64_t(200) << 20);
  EXPECT_EQ(meta.room_count, 2 * 178u);
  EXPECT_EQ(meta.light_count, 2 * 610u);
  EXPECT_EQ(meta.floor_count, 2u);

  std::unique_ptr<RayDevice> device = Device();
  const BuildingSurvey s = SurveyBuilding(*db, *device);
  ExpectMetaAndPortalsMatch(*db, s, "tower");
  EXPECT_EQ(s.floor_crossings, 4) << "two stair cores, both sides of each stairwell";
  ASSERT_EQ(s.triangles_per_floor.size(), 2u);
  for (uint64_t floor : s.triangles_per_floor) EXPECT_NEAR(double(floor), 10.74e6, 0.03 * 10.74e6);
}

// --- Every large preset --------------------------------------------------------------------------

// The same options give the same database file, byte for byte, on one thread or two.
void ExpectSameBytesWhateverTheThreads(const std::string& preset, uint32_t floors) {
  SCOPED_TRACE(preset);
  TempDir dir;
  uint64_t digest[2];
  for (int threads : {1, 2}) {
    GenerateOptions o = Preset(preset, 42, floors);
    o.threads = threads;
    const std::string path = dir.Sub(threads == 1 ? "one" : "two");
    const auto start = std::chrono::steady_clock::now();
    std::unique_ptr<BuildingDb> db = GeneratedBuilding(path, o);
    ASSERT_NE(db, nullptr);
    const BuildingMeta meta = ReadMeta(*db);
    std::printf("%s --floors %u on %d thread(s): %.2f s, %.1f M triangles/s\n", preset.c_str(),
                floors, threads, Seconds(start), meta.triangle_count / Seconds(start) / 1e6);
    db.reset();
    digest[threads - 1] = FileDigest(path + "/data.mdb");
  }
  EXPECT_NE(digest[0], 0u);
  EXPECT_EQ(digest[0], digest[1]);
}

TEST(Modeler, ZBuildingIsDeterministicWhateverTheThreads) {
  ExpectSameBytesWhateverTheThreads("zbuilding", 2);
  // Another seed furnishes the building differently.
  TempDir dir;
  std::unique_ptr<BuildingDb> a = GeneratedBuilding(dir.Sub("a"), Preset("zbuilding", 42));
  std::unique_ptr<BuildingDb> b = GeneratedBuilding(dir.Sub("b"), Preset("zbuilding", 43));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  a.reset();
  b.reset();
  EXPECT_NE(FileDigest(dir.Sub("a") + "/data.mdb"), FileDigest(dir.Sub("b") + "/data.mdb"));
}

TEST(Modeler, OctagonIsDeterministicWhateverTheThreads) {
  ExpectSameBytesWhateverTheThreads("octagon", 3);
}

TEST(Modeler, LargePresetsRefuseTooManyFloors) {
  for (const auto& [preset, floors] :
       std::vector<std::pair<std::string, uint32_t>>{{"zbuilding", kZBuildingMaxFloors + 1},
                                                     {"octagon", kOctagonMaxFloors + 1},
                                                     {"tower", kTowerMaxFloors + 1}}) {
    SCOPED_TRACE(preset);
    TempDir dir;
    std::unique_ptr<BuildingDb> db;
    ASSERT_OK(BuildingDb::Create(dir.Sub("db"), {}, &db));
    Status s = Generate(Preset(preset, 1, floors), db.get());
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
    EXPECT_NE(s.message().find("floors requested"), std::string::npos) << s.message();
  }
}

// Nothing at all was written: no room, no meta.
void ExpectNothingWritten(BuildingDb& db) {
  ReadTransaction txn;
  ASSERT_OK(db.env().BeginRead(&txn));
  uint64_t rooms = 1, meta = 1;
  ASSERT_OK(txn.Count(db.tables().rooms, &rooms));
  ASSERT_OK(txn.Count(db.tables().meta, &meta));
  EXPECT_EQ(rooms, 0u);
  EXPECT_EQ(meta, 0u);
}

TEST(Modeler, RefusesABuildingTheDiskCannotHold) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("db"), {}, &db));
  GenerateOptions o = Preset("tower", 1, 100);
  std::string asked_about;
  o.free_space = [&](const std::string& path, uint64_t* free_bytes) {
    asked_about = path;
    *free_bytes = 2'000'000'000;
    return Status::OK();
  };
  uint64_t needed = 0;
  ASSERT_OK(EstimateDatabaseBytes(o, &needed));
  // Tower_100: about 1.074 billion triangles at about 3.05 bytes each.
  EXPECT_NEAR(double(needed), 1.074e9 * 3.05, 0.05 * 1.074e9 * 3.05);
  char gb[32];
  std::snprintf(gb, sizeof(gb), "%.1f GB", needed / 1e9);
  Status s = Generate(o, db.get());
  EXPECT_EQ(s.code(), StatusCode::kNoSpace) << s.ToString();
  EXPECT_EQ(s.message(), "tower --floors 100 needs about " + std::string(gb) +
                             ", only 2.0 GB free on " + dir.Sub("db"));
  EXPECT_EQ(asked_about, dir.Sub("db"));
  ExpectNothingWritten(*db);

  // What the caller adds after generation (the CLI's grids) counts too.
  uint64_t with_grids = 0;
  o.extra_bytes_per_triangle = 16;
  ASSERT_OK(EstimateDatabaseBytes(o, &with_grids));
  EXPECT_NEAR(double(with_grids - needed), 16 * 1.074e9, 0.01 * 16 * 1.074e9);

  // With the room, the same check lets a small building through.
  o = Preset("zbuilding");
  o.free_space = [](const std::string&, uint64_t* free_bytes) {
    *free_bytes = 2'000'000'000;
    return Status::OK();
  };
  EXPECT_OK(Generate(o, db.get()));
}

// The estimate the disk check uses holds for the small presets too.
TEST(Modeler, LShapeDatabaseEstimateIsClose) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir.Sub("db"), Preset("lshape", 1, 3));
  ASSERT_NE(db, nullptr);
  EXPECT_NEAR(double(db->env().FileBytes()), double(Estimate("lshape", 3)),
              0.1 * double(db->env().FileBytes()));
  uint64_t box = 0;
  EXPECT_OK(EstimateDatabaseBytes(Preset("box"), &box));
  EXPECT_GT(box, 0u);
  EXPECT_EQ(EstimateDatabaseBytes(Preset("castle"), &box).code(), StatusCode::kInvalidArgument);
}

TEST(Modeler, RefusesABuildingLargerThanTheRealDisk) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("db"), {}, &db));
  const GenerateOptions o = Preset("tower", 1, kTowerMaxFloors);
  uint64_t needed = 0;
  ASSERT_OK(EstimateDatabaseBytes(o, &needed));
  struct statvfs vfs;
  ASSERT_EQ(::statvfs(dir.path().c_str(), &vfs), 0);
  if (uint64_t(vfs.f_bavail) * vfs.f_frsize >= needed) {
    GTEST_SKIP() << "this disk holds " << needed / 1e9 << " GB";
  }
  Status s = Generate(o, db.get());
  EXPECT_EQ(s.code(), StatusCode::kNoSpace) << s.ToString();
  EXPECT_EQ(s.message().rfind("tower --floors 10000 needs about ", 0), 0u) << s.message();
  EXPECT_NE(s.message().find(" GB free on " + dir.Sub("db")), std::string::npos) << s.message();
  ExpectNothingWritten(*db);
}

// The plans behind the presets: every floor the same counts, stair cores in place, a long corridor.
TEST(Modeler, StackedPlansHoldThePapersCountsPerFloor) {
  StackedPlan z, o, t;
  ASSERT_OK(MakeZBuildingPlan(101, &z));
  EXPECT_EQ(z.room_count(), 101 * 22u);
  EXPECT_EQ(z.light_count(), 101 * 15u);
  ASSERT_OK(MakeOctagonPlan(3, &o));
  EXPECT_EQ(o.room_count(), 232u);
  EXPECT_EQ(o.light_count(), 155u);
  EXPECT_NEAR(double(o.PlannedTriangles()), 5.25e6, 0.001 * 5.25e6);
  ASSERT_OK(MakeTowerPlan(100, &t));
  EXPECT_EQ(t.room_count(), 17'800u);
  EXPECT_EQ(t.light_count(), 61'000u);
  EXPECT_NEAR(double(t.PlannedTriangles()), 1.074e9, 0.001 * 1.074e9);
  ASSERT_OK(MakeTowerPlan(24, &t));
  EXPECT_EQ(t.room_count(), 24 * 178u);
  // Tower_024: "257.385 million triangles" in the paper's text; a 24-floor cut of ours.
  EXPECT_NEAR(double(t.PlannedTriangles()), 24 * 10.74e6, 0.001 * 24 * 10.74e6);
  // A tower corridor with a high number of doors.
  std::map<uint32_t, int> doors;
  for (const PlannedDoor& d : t.ground.doors()) {
    ++doors[d.a];
    ++doors[d.b];
  }
  int most = 0;
  for (const auto& [room, n] : doors) most = std::max(most, n);
  EXPECT_GE(most, 40);
  for (const StackedPlan* p : {&z, &o, &t}) {
    SCOPED_TRACE(p->preset);
    EXPECT_TRUE(p->Check().ok()) << p->Check().ToString();
    EXPECT_GE(p->upper.StairRoom(0), 0) << "stairs join the floors";
    ASSERT_EQ(p->views.size(), 1u);
    EXPECT_EQ(p->views[0].name, "default");
  }
}

}  // namespace
}  // namespace cellar
