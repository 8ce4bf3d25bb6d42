// Hard cases of the tracer, each on a building written by hand (tests/support/test_buildings.h)
// so that every expected number follows from the geometry here:
// a building 10^6 m from the origin, a closed box over 10^7 photons, photons on a portal's plane,
// albedo 0.999 without a bounce limit, albedo 0, a light of zero power, a light shut in a piece of
// furniture, rooms with broken geometry or lights (refused when loaded, by the library and by
// `cellar trace`), and powers at the ends of the float range. After each trace the whole
// database must pass VerifyBuilding (no NaN or Inf anywhere, the ledger exact).
#include <gtest/gtest.h>
#include <stdlib.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "audit/verify.h"
#include "tests/support/cellar_command.h"
#include "tests/support/expect_verifies.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

using test_building::kDoorY0;
using test_building::kDoorY1;
using test_building::kDoorZ1;
using test_building::RoomBuilder;
using test_building::RoomWithDoor;
using test_building::WallWithDoor;
using test_building::WriteBuilding;

RoomStats TotalStats(BuildingDb& db, std::vector<RoomStats>* per_room = nullptr) {
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  RoomStats total;
  for (uint32_t r = 0; r < db.meta().room_count; ++r) {
    RoomStats s;
    EXPECT_OK(ReadRoomStats(rt, db.tables(), r, &s));
    total.Add(s);
    if (per_room) per_room->push_back(s);
  }
  return total;
}

struct StoredImpact {
  uint32_t room;
  Vec3f local;
  Vec3f power;
  PhotonImpact raw;
};

std::vector<StoredImpact> AllImpacts(BuildingDb& db) {
  std::vector<StoredImpact> out;
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  for (uint32_t r = 0; r < db.meta().room_count; ++r) {
    EXPECT_OK(ForEachImpactBlock(
        rt, db.tables(), r, [&](uint64_t, ByteView value, const std::string& where) {
          ImpactBlockScratch scratch;
          MappedArray<PhotonImpact> block;
          CELLAR_RETURN_IF_ERROR(DecodeImpactBlock(value, where, &scratch, &block));
          for (const PhotonImpact& p : block) {
            out.push_back(StoredImpact{
                r, {p.position[0], p.position[1], p.position[2]}, DecodeRgbe(p.power), p});
          }
          return Status::OK();
        }));
  }
  return out;
}

// The whole database passes `cellar verify`'s checks, with no photon left waiting.
void ExpectVerifiesWithNothingPending(BuildingDb& db) {
  VerifyReport r;
  ExpectVerifies(db, &r);
  EXPECT_EQ(r.pending_photons, 0u);
}

void ExpectLedgerExact(const RoomStats& t) {
  EXPECT_EQ(t.emitted_paths, t.absorbed_paths + t.escaped_paths + t.capped_paths);
  EXPECT_EQ(t.photons_in, t.photons_out);
}

TraceSummary Trace(BuildingDb& db, uint32_t photons, uint32_t max_bounces = 64) {
  TraceOptions o;
  o.photons_per_light = photons;
  o.max_bounces = max_bounces;
  TraceSummary sum;
  Status s = TraceBuilding(db, o, &sum);
  EXPECT_OK(s);
  return sum;
}

// Two 4 x 4 x 3 m rooms along x joined by a door (y in [1.5, 2.5], z in [0, 2.1]) in the wall
// x = 4 (world, relative to `at`); a 100 W point light in room 0.
std::vector<Room> TwoRooms(Vec3d at, Vec3f light = {2, 2, 2.5f}) {
  RoomBuilder a(0, at);
  const uint16_t ga = a.AddMaterial({0.6f, 0.5f, 0.4f});
  a.Box({0, 0, 0}, {4, 4, 3}, ga, ga, ga, {.x_hi = true});
  WallWithDoor(&a, 4, ga);
  a.PointLight(0, light, {100, 100, 100});
  a.Portal(0, 4, kDoorY0, kDoorY1, 0, kDoorZ1, 1);

  RoomBuilder b =
      RoomWithDoor(1, at + Vec3d(4, 0, 0), 0, /*door_at_x_hi=*/false, {0.6f, 0.5f, 0.4f});
  return {a.room(), b.room()};
}

// --- Tests
// -------------------------------------------------------------------------------------------

// Rooms store float vertices relative to a double origin, and photons cross portals in double
// world coordinates: moving the whole building 10^6 m away changes nothing but the last bits of
// the portal crossings. The same random numbers give nearly the same paths, so the stored power
// per patch (0.25 m cells of the room-local surfaces) and in total agree within 1e-3 relative.
TEST(HardCases, BuildingFarFromTheOriginGivesTheSameIrradiance) {
  TempDir tmp;
  auto near = WriteBuilding(tmp.Sub("near"), TwoRooms({0, 0, 0}));
  auto far = WriteBuilding(tmp.Sub("far"), TwoRooms({1e6, 1e6, 1e6}));
  Trace(*near, 50000);
  Trace(*far, 50000);
  const RoomStats tn = TotalStats(*near), tf = TotalStats(*far);
  ASSERT_GT(tn.photons_out, 1000u);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(tf.stored_power[c], tn.stored_power[c], 1e-3 * tn.stored_power[c]);
  }
  auto patches = [](const std::vector<StoredImpact>& impacts) {
    std::map<std::array<int, 4>, double> out;
    for (const StoredImpact& i : impacts) {
      out[{int(i.room), int(std::floor(i.local.x / 0.25f)), int(std::floor(i.local.y / 0.25f)),
           int(std::floor(i.local.z / 0.25f))}] += i.power.x;
    }
    return out;
  };
  auto pn = patches(AllImpacts(*near)), pf = patches(AllImpacts(*far));
  int compared = 0;
  for (const auto& [cell, power] : pn) {
    if (power < 1e-3 * tn.stored_power[0] / double(pn.size())) continue;  // nearly dark
    EXPECT_NEAR(pf[cell], power, 1e-3 * power)
        << "room " << cell[0] << " cell " << cell[1] << "," << cell[2] << "," << cell[3];
    ++compared;
  }
  EXPECT_GT(compared, 500);
  ExpectVerifiesWithNothingPending(*near);
  ExpectVerifiesWithNothingPending(*far);
}

// 10^7 photons in a closed box whose walls are cut into 8 x 8 quads each (inner edges and corner
// edges everywhere), the light 0.1 mm from a corner so that many rays graze the walls at
// the edges: none may leak out. The walls are mirrors that reflect half and store nothing, so the
// test costs ray casts, not impacts.
TEST(HardCases, NoPhotonLeaksThroughClosedWalls) {
  TempDir tmp;
  RoomBuilder b(0, {0, 0, 0});
  const uint16_t mirror = b.AddMaterial({0.5f, 0.5f, 0.5f}, MaterialKind::kMirror);
  b.Box({0, 0, 0}, {2, 2, 2}, mirror, 8);
  b.PointLight(0, {1e-4f, 1e-4f, 1e-4f}, {1, 1, 1});
  b.PointLight(1, {1, 1, 1}, {1, 1, 1});  // the centre: rays hit the inner edges exactly
  auto db = WriteBuilding(tmp.Sub("box"), {b.room()});
  TraceSummary sum = Trace(*db, 5000000);
  const RoomStats t = TotalStats(*db);
  EXPECT_EQ(t.emitted_paths, 10000000u);
  EXPECT_EQ(t.escaped_paths, 0u) << "photons leaked out of a closed box";
  ExpectLedgerExact(t);
  EXPECT_EQ(sum.impacts, 0u);
  ExpectVerifiesWithNothingPending(*db);
}

// A light exactly on the portal's plane, in the middle of the door: its photons start on the
// portal itself, half of them heading into each room. Every path must end (the trace
// terminates), the ledger must be exact and nothing may escape the closed pair of rooms.
TEST(HardCases, PhotonsOnThePortalPlaneMakeProgress) {
  TempDir tmp;
  auto db = WriteBuilding(tmp.Sub("door"), TwoRooms({0, 0, 0}, {4, 2, 1}));
  Trace(*db, 50000);
  std::vector<RoomStats> rooms;
  const RoomStats t = TotalStats(*db, &rooms);
  EXPECT_EQ(t.emitted_paths, 50000u);
  ExpectLedgerExact(t);
  EXPECT_EQ(t.escaped_paths, 0u) << "photons starting on the portal escaped";
  // Both rooms are lit directly: half of the unreflected photons go each way.
  uint64_t direct[2] = {0, 0};
  for (const StoredImpact& i : AllImpacts(*db)) direct[i.room] += i.raw.bounce == 0;
  EXPECT_NEAR(double(direct[0]), 25000, 5 * std::sqrt(12500.0));
  EXPECT_NEAR(double(direct[1]), 25000, 5 * std::sqrt(12500.0));
  ExpectVerifiesWithNothingPending(*db);
}

// Two rooms whose portals are coincident twice over: room 0's door to room 1 and a second,
// identical door triangle pair to room 1 on the same plane. A photon reaching the door can be
// handed back and forth between the coincident portals; it must still cross and the trace end.
TEST(HardCases, CoincidentPortalsMakeProgress) {
  TempDir tmp;
  std::vector<Room> rooms = TwoRooms({0, 0, 0}, {2, 2, 1});
  for (Room& r : rooms) {
    // A second portal, the same triangles again, to the same neighbour.
    const cellar::Portal first = r.portals[0];
    cellar::Portal again = first;
    again.first_triangle = uint32_t(r.triangles.size());
    for (uint32_t k = 0; k < first.triangle_count; ++k) {
      r.triangles.push_back(r.triangles[first.first_triangle + k]);
      r.triangle_material.push_back(kPortalMaterial);
    }
    r.portals.push_back(again);
  }
  auto db = WriteBuilding(tmp.Sub("twice"), rooms);
  Trace(*db, 50000);
  const RoomStats t = TotalStats(*db);
  ExpectLedgerExact(t);
  EXPECT_EQ(t.escaped_paths, 0u);
  EXPECT_GT(t.photons_out, 1000u);
  ExpectVerifiesWithNothingPending(*db);
}

// A closed box of albedo rho = 0.999 and no practical bounce limit: a path is stored at each of
// its K hits, K geometric with E[K] = 1/(1 - rho) = 1000 and Var[K] = rho/(1 - rho)^2. The stored
// power Phi/N sum K_i has mean Phi/(1 - rho) and standard deviation Phi/N sqrt(N Var[K]), i.e.
// sqrt(rho/N) relative: 2.2% for N = 2000. We allow 5 standard deviations; no path is capped.
TEST(HardCases, AlbedoNearOneStaysUnbiasedAndTerminates) {
  TempDir tmp;
  RoomBuilder b(0, {0, 0, 0});
  const float rho_f = 0.999f;
  const uint16_t grey = b.AddMaterial({rho_f, rho_f, rho_f});
  b.Box({0, 0, 0}, {3, 3, 3}, grey);
  b.PointLight(0, {1.5f, 1.5f, 1.5f}, {10, 10, 10});
  auto db = WriteBuilding(tmp.Sub("white"), {b.room()});
  const uint32_t n = 2000;
  Trace(*db, n, 1u << 30);
  const RoomStats t = TotalStats(*db);
  const double rho = double(rho_f), phi = 10;
  const double expected = phi / (1 - rho);
  const double sd = phi / n * std::sqrt(n * rho / ((1 - rho) * (1 - rho)));
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(t.stored_power[c], expected, 5 * sd);
  EXPECT_EQ(t.capped_paths, 0u);
  EXPECT_EQ(t.escaped_paths, 0u);
  ExpectLedgerExact(t);
  ExpectVerifiesWithNothingPending(*db);
}

// Albedo 0: every photon is stored once, where it first lands, and absorbed there.
TEST(HardCases, AlbedoZeroStoresOnlyDirectImpacts) {
  TempDir tmp;
  RoomBuilder b(0, {0, 0, 0});
  const uint16_t black = b.AddMaterial({0, 0, 0});
  b.Box({0, 0, 0}, {3, 3, 3}, black);
  b.PointLight(0, {1, 2, 1.5f}, {30, 20, 10});
  auto db = WriteBuilding(tmp.Sub("black"), {b.room()});
  Trace(*db, 20000);
  const RoomStats t = TotalStats(*db);
  EXPECT_EQ(t.impacts, 20000u);
  EXPECT_EQ(t.absorbed_paths, 20000u);
  EXPECT_EQ(t.bounce_histogram[0], 20000u);
  EXPECT_NEAR(t.stored_power[0], 30, 1e-3);
  EXPECT_NEAR(t.stored_power[2], 10, 1e-3);
  for (const StoredImpact& i : AllImpacts(*db)) ASSERT_EQ(i.raw.bounce, 0);
  ExpectVerifiesWithNothingPending(*db);
}

// A light of zero power: paths are traced as usual, every stored power is exactly zero.
TEST(HardCases, LightOfZeroPowerStoresZeroPower) {
  TempDir tmp;
  RoomBuilder b(0, {0, 0, 0});
  const uint16_t grey = b.AddMaterial({0.5f, 0.5f, 0.5f});
  b.Box({0, 0, 0}, {3, 3, 3}, grey);
  b.PointLight(0, {1.5f, 1.5f, 1.5f}, {0, 0, 0});
  auto db = WriteBuilding(tmp.Sub("dark"), {b.room()});
  Trace(*db, 10000);
  const RoomStats t = TotalStats(*db);
  ExpectLedgerExact(t);
  for (double p : t.stored_power) EXPECT_EQ(p, 0.0);
  for (const StoredImpact& i : AllImpacts(*db)) {
    ASSERT_EQ(i.power.x, 0.0f);
    ASSERT_EQ(i.power.y, 0.0f);
    ASSERT_EQ(i.power.z, 0.0f);
  }
  ExpectVerifiesWithNothingPending(*db);
}

// A light shut inside a closed cabinet (a box of its own in the room): every photon is stored
// inside the cabinet and absorbed there; the room's walls see nothing.
TEST(HardCases, LightInsideClosedFurnitureStaysInside) {
  TempDir tmp;
  RoomBuilder b(0, {0, 0, 0});
  const uint16_t wall = b.AddMaterial({0.5f, 0.5f, 0.5f});
  const uint16_t wood = b.AddMaterial({0.7f, 0.6f, 0.5f});
  b.Box({0, 0, 0}, {4, 4, 3}, wall);
  const Vec3f lo{1, 1, 0.5f}, hi{1.6f, 1.5f, 1.2f};
  b.Box(lo, hi, wood);
  b.PointLight(0, {1.3f, 1.25f, 0.85f}, {50, 50, 50});
  auto db = WriteBuilding(tmp.Sub("cabinet"), {b.room()});
  Trace(*db, 20000);
  const RoomStats t = TotalStats(*db);
  EXPECT_EQ(t.absorbed_paths + t.capped_paths, 20000u);
  EXPECT_EQ(t.escaped_paths, 0u);
  for (const StoredImpact& i : AllImpacts(*db)) {
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(i.local[a], lo[a] - 1e-4f) << "an impact outside the cabinet";
      ASSERT_LE(i.local[a], hi[a] + 1e-4f) << "an impact outside the cabinet";
    }
  }
  ExpectVerifiesWithNothingPending(*db);
}

// --- Broken rooms: refused when loaded
// ----------------------------------------------------------------

Room SmallBox() {
  RoomBuilder b(0, {0, 0, 0});
  const uint16_t grey = b.AddMaterial({0.5f, 0.5f, 0.5f});
  b.Box({0, 0, 0}, {2, 2, 2}, grey);
  b.PointLight(0, {1, 1, 1}, {10, 10, 10});
  b.room().name = "closet";
  return b.room();
}

struct BrokenRoom {
  const char* what;
  void (*damage)(Room*);
  const char* message;  // what the refusal must say, after "room 0 (closet): "
};

const BrokenRoom kBrokenRooms[] = {
    {"a triangle using one vertex twice",
     [](Room* r) { r->triangles[5].v[2] = r->triangles[5].v[1]; }, "triangle 5 is degenerate"},
    {"a zero-area triangle (collinear vertices)",
     [](Room* r) {
       const uint32_t base = uint32_t(r->vertices.size());
       r->vertices.push_back({0, 0, 1});
       r->vertices.push_back({1, 1, 1});
       r->vertices.push_back({2, 2, 1});
       r->triangles[3] = Triangle{{base, base + 1, base + 2}};
     },
     "triangle 3 has zero area"},
    {"a NaN vertex", [](Room* r) { r->vertices[r->triangles[6].v[0]].y = NAN; },
     "triangle 6 has a non-finite vertex"},
    {"an infinite vertex", [](Room* r) { r->vertices[r->triangles[2].v[1]].z = INFINITY; },
     "triangle 2 has a non-finite vertex"},
    {"a NaN light power", [](Room* r) { r->lights[0].power.y = NAN; },
     "light 0 has a power that is not finite and >= 0"},
    {"a negative light power", [](Room* r) { r->lights[0].power.x = -1; },
     "light 0 has a power that is not finite and >= 0"},
    {"a NaN light position", [](Room* r) { r->lights[0].position.x = NAN; },
     "light 0 has a non-finite position or edge"},
};

TEST(HardCases, BrokenGeometryAndLightsAreRefusedByValidate) {
  for (const BrokenRoom& c : kBrokenRooms) {
    Room r = SmallBox();
    ASSERT_OK(r.Validate());
    c.damage(&r);
    Status s = r.Validate();
    EXPECT_FALSE(s.ok()) << c.what;
    EXPECT_NE(s.message().find(std::string("room 0 (closet): ") + c.message), std::string::npos)
        << c.what << ": " << s.ToString();
  }
}

// The same rooms written to a database (without validation) are refused when the tracer loads
// them, library and command alike, with the room and the triangle (or light) named.
TEST(HardCases, BrokenGeometryAndLightsAreRefusedByCellarTrace) {
  TempDir tmp;
  int i = 0;
  for (const BrokenRoom& c : kBrokenRooms) {
    Room r = SmallBox();
    c.damage(&r);
    const std::string dir = tmp.Sub("broken" + std::to_string(i++));
    {
      auto db = WriteBuilding(dir, {r});
      TraceOptions o;
      o.photons_per_light = 100;
      TraceSummary sum;
      Status s = TraceBuilding(*db, o, &sum);
      EXPECT_FALSE(s.ok()) << c.what;
      EXPECT_NE(s.message().find(c.message), std::string::npos) << s.ToString();
    }
    const CommandResult run = RunCellar(tmp.path(), "trace --photons-per-light 100 " + dir);
    ASSERT_NE(run.exit_code, -1) << c.what;  // the shell exited
    EXPECT_NE(run.exit_code, 0) << c.what;
    const std::string& text = run.err;
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
    EXPECT_NE(text.find(std::string("room 0 (closet): ") + c.message), std::string::npos)
        << c.what << ": " << text;
  }
}

// --- Powers at the ends of the float range
// ------------------------------------------------------------

// A light of 10^38 W (near FLT_MAX) and one of 10^-38 W (near FLT_MIN, its photons' powers
// subnormal), albedos that shrink one channel by 1000x per bounce: nothing stored may be NaN or
// infinite, and RGBE keeps what fits (the huge light's impacts decode finite, the tiny one's to
// zero or a positive value).
TEST(HardCases, ExtremePowersStoreNoNaNOrInf) {
  TempDir tmp;
  RoomBuilder a(0, {0, 0, 0});
  const uint16_t skew = a.AddMaterial({0.999f, 0.5f, 0.000999f});
  a.Box({0, 0, 0}, {3, 3, 3}, skew);
  a.PointLight(0, {1, 1, 1}, {1e38f, 1e38f, 1e38f});
  a.PointLight(1, {2, 2, 2}, {1e-38f, 1e-38f, 1e-38f});
  auto db = WriteBuilding(tmp.Sub("extreme"), {a.room()});
  Trace(*db, 1000, 1u << 20);
  const RoomStats t = TotalStats(*db);
  ExpectLedgerExact(t);
  for (double p : t.stored_power) {
    EXPECT_TRUE(std::isfinite(p));
    EXPECT_GT(p, 0);
  }
  for (const StoredImpact& i : AllImpacts(*db)) {
    ASSERT_TRUE(std::isfinite(i.power.x) && std::isfinite(i.power.y) && std::isfinite(i.power.z));
    ASSERT_GE(i.power.x, 0.0f);
  }
  ExpectVerifiesWithNothingPending(*db);
}

// Photons carrying more than RGBE's largest value, 255 * 2^119 W (a light of 3e38 W emitting one
// photon): the stored impacts saturate at that value, finite, instead of wrapping the exponent.
TEST(HardCases, PowerAboveTheLargestRgbeValueSaturates) {
  TempDir tmp;
  RoomBuilder a(0, {0, 0, 0});
  const uint16_t black = a.AddMaterial({0, 0, 0});
  a.Box({0, 0, 0}, {3, 3, 3}, black);
  a.PointLight(0, {1, 1, 1}, {3e38f, 3e38f, 1e38f});
  auto db = WriteBuilding(tmp.Sub("huge"), {a.room()});
  Trace(*db, 1);
  const std::vector<StoredImpact> impacts = AllImpacts(*db);
  ASSERT_EQ(impacts.size(), 1u);
  const float largest = std::ldexp(255.0f, 119);
  EXPECT_EQ(impacts[0].power.x, largest);
  EXPECT_EQ(impacts[0].power.y, largest);
  EXPECT_NEAR(impacts[0].power.z, 1e38f, 1e38f / 128);  // below the largest: kept
  ExpectVerifiesWithNothingPending(*db);
}

}  // namespace
}  // namespace cellar
