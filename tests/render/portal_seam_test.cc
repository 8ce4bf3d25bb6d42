// No seam at a doorway: two-rooms (a portal in the door) against two-rooms-merged (the same
// triangles as one room, the door an opening), probed point by point on a grid of floor and wall
// points within 0.5 m of the door on both sides (render/portal_gather.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>

#include "modeler/generate.h"
#include "render/map_builder.h"
#include "render/portal_gather.h"
#include "render/probe.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/traced_building.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

TEST(PortalGather, SegmentCrossesTriangle) {
  const Vec3f v0{0, 0, 0}, v1{0, 1, 0}, v2{0, 0, 1};
  EXPECT_TRUE(SegmentCrossesTriangle({-1, 0.2f, 0.2f}, {1, 0.2f, 0.2f}, v0, v1, v2));
  EXPECT_FALSE(SegmentCrossesTriangle({-1, 0.8f, 0.8f}, {1, 0.8f, 0.8f}, v0, v1, v2));
  EXPECT_FALSE(SegmentCrossesTriangle({-1, 0.2f, 0.2f}, {-0.1f, 0.2f, 0.2f}, v0, v1, v2));
  EXPECT_FALSE(SegmentCrossesTriangle({-1, 0.2f, 0.2f}, {-1, 0.3f, 0.2f}, v0, v1, v2));
}

// The door of two-rooms: the wall x = 4, y in [1.5, 2.5], z in [0, 2.1].
// Floor points within 0.5 m of the door (x in [3.5, 4.5] across its width) and points of the
// door's wall on both sides within 0.5 m of its edges (beside it and above it).
std::vector<ProbePoint> DoorPoints() {
  std::vector<ProbePoint> p;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) {
      const double x = 3.55 + 0.1 * i, y = 1.55 + 0.1 * j;
      p.push_back({{x, y, 0.0}, {0, 0, 1}});
    }
  }
  for (double side : {-1.0, 1.0}) {
    const double x = 4.0;
    const Vec3f n{float(side), 0, 0};  // room 0 sees the wall's -x face, room 1 its +x face
    for (double y : {1.05, 1.3, 2.7, 2.95}) {
      for (double z : {0.3, 0.9, 1.5, 2.0}) p.push_back({{x + side * 1e-4, y, z}, n});
    }
    for (double y : {1.7, 2.3}) {
      for (double z : {2.3, 2.55}) p.push_back({{x + side * 1e-4, y, z}, n});
    }
  }
  return p;
}

struct SeamCounts {
  int points = 0, outside_noise = 0;
  double worst_sigmas = 0;
};

// Probes every point in two-rooms (room 0 for x < 4, room 1 beyond) and in the merged room and
// compares the photon estimates (direct and indirect from photons) point by point, with k = 400.
// Noise: an estimate sums n photons of nearly equal power over a disc set by the k-th photon or by
// max_radius: its relative standard deviation is 1/sqrt(n) (render/irradiance.h; 1/sqrt(n - 2)
// for the k-th photon's disc, within 0.3% at n = 400). The two buildings trace the same photon
// paths (same seeds; a path differs only by the rounding of its portal crossing), so their
// estimates share a fraction f of their photons and their difference has variance
// 2 (1 - f) sigma^2, at most sigma^2 (one estimate's) once f >= 1/2. A point is outside the
// noise beyond 4.5 sigma = 4.5 max(a, b) / sqrt(min(na, nb)): for one of the 148 points of an
// unbiased pair the chance is below 148 * 6.8e-6 = 1e-3 (normal tails). The seam (a disc half
// empty at the threshold) is 30 to 50% off, 6 to 10 sigma.
SeamCounts CompareWithMerged(BuildingDb& split, BuildingDb& merged, bool through_portals) {
  const std::vector<ProbePoint> points = DoorPoints();
  std::vector<ProbePoint> in0, in1;
  for (const ProbePoint& p : points) (p.position.x < 4 ? in0 : in1).push_back(p);
  ProbeOptions o;
  o.irradiance.k = 400;
  o.through_portals = through_portals;
  std::vector<ProbeResult> r0, r1, rm;
  EXPECT_OK(ProbeRoom(split, 0, in0, o, &r0));
  EXPECT_OK(ProbeRoom(split, 1, in1, o, &r1));
  ProbeOptions om;
  om.irradiance.k = 400;
  EXPECT_OK(ProbeRoom(merged, 0, points, om, &rm));
  SeamCounts c;
  size_t i0 = 0, i1 = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    const ProbeResult& a = points[i].position.x < 4 ? r0[i0++] : r1[i1++];
    const ProbeResult& b = rm[i];
    const double ea = Illuminance(a.total), eb = Illuminance(b.total);
    const double na = std::max<uint32_t>(a.photons.photons, 1);
    const double nb = std::max<uint32_t>(b.photons.photons, 1);
    const double sigma = std::max(ea, eb) / std::sqrt(std::min(na, nb));
    ++c.points;
    const double z = sigma > 0 ? std::fabs(ea - eb) / sigma : (ea == eb ? 0 : INFINITY);
    c.worst_sigmas = std::max(c.worst_sigmas, z);
    if (std::getenv("SEAM_DEBUG")) {
      std::printf("%d %.3f %.3f %.3f %.1f %u %.1f %u %.2f\n", int(through_portals),
                  points[i].position.x, points[i].position.y, points[i].position.z, ea,
                  a.photons.photons, eb, b.photons.photons, z);
    }
    if (z > 4.5) {
      ++c.outside_noise;
      if (through_portals) {
        ADD_FAILURE() << "point (" << points[i].position.x << ", " << points[i].position.y << ", "
                      << points[i].position.z << "): " << ea << " lux (" << a.photons.photons
                      << " photons) against " << eb << " merged (" << b.photons.photons << ")";
      }
    }
  }
  return c;
}

TEST(PortalGather, DoorwayMatchesTheMergedRoomPointByPoint) {
  TempDir tmp;
  constexpr uint32_t kPhotons = 200000;  // the figure
  auto split = TracedBuilding(tmp.Sub("split"), "two-rooms", kPhotons);
  auto merged = TracedBuilding(tmp.Sub("merged"), "two-rooms-merged", kPhotons);
  const SeamCounts with = CompareWithMerged(*split, *merged, true);
  EXPECT_EQ(with.outside_noise, 0) << "worst " << with.worst_sigmas << " sigmas";
  // The test sees the seam: without the neighbours' photons the points at the threshold are off.
  const SeamCounts without = CompareWithMerged(*split, *merged, false);
  EXPECT_GT(without.outside_noise, 10) << "worst " << without.worst_sigmas << " sigmas";
}

// --- A portal in a corner, two portals close together -------------------------------------------

using test_building::RoomBuilder;

struct Door {
  float y0, y1;  // along the wall, z from 0 to kDoorTop
};
constexpr float kDoorTop = 2.1f, kHeight = 3.0f;

// The wall x = `at` over y in [lo, hi] with door holes (sorted, inside [lo, hi]).
void WallWithDoors(RoomBuilder* b, float at, float lo, float hi, const std::vector<Door>& doors,
                   uint16_t m) {
  float y = lo;
  for (const Door& d : doors) {
    if (d.y0 > y) b->AxisQuad(0, at, y, d.y0, 0, kHeight, m);
    b->AxisQuad(0, at, d.y0, d.y1, kDoorTop, kHeight, m);
    y = d.y1;
  }
  if (hi > y) b->AxisQuad(0, at, y, hi, 0, kHeight, m);
}

// A box room [0, sx] x [0, sy] x [0, 3] at `origin` whose wall x = door_x holds `doors`, each a
// portal to doors_to[i] (door coordinates in this room's frame).
Room DoorRoom(uint32_t id, Vec3d origin, float sx, float sy, float door_x,
              const std::vector<Door>& doors, const std::vector<uint32_t>& doors_to) {
  RoomBuilder b(id, origin);
  const uint16_t m = b.AddMaterial({0.6f, 0.6f, 0.6f});
  b.AxisQuad(2, 0, 0, sx, 0, sy, m);
  b.AxisQuad(2, kHeight, 0, sx, 0, sy, m);
  b.AxisQuad(1, 0, 0, kHeight, 0, sx, m);
  b.AxisQuad(1, sy, 0, kHeight, 0, sx, m);
  b.AxisQuad(0, door_x == 0 ? sx : 0.0f, 0, sy, 0, kHeight, m);
  WallWithDoors(&b, door_x, 0, sy, doors, m);
  if (id == 0) b.PointLight(0, {2, 2, 2.5f}, {100, 100, 100});
  for (size_t i = 0; i < doors.size(); ++i) {
    b.Portal(0, door_x, doors[i].y0, doors[i].y1, 0, kDoorTop, doors_to[i]);
  }
  return b.room();
}

// The same triangles, materials and lights as one room in room 0's frame, portals left open.
Room Merged(const std::vector<Room>& rooms) {
  Room m;
  m.id = 0;
  m.name = "merged";
  m.origin = rooms[0].origin;
  for (const Room& r : rooms) {
    const Vec3f offset = (r.origin - m.origin).ToFloat();
    const uint32_t base = uint32_t(m.vertices.size());
    const uint16_t materials = uint16_t(m.materials.size());
    for (Vec3f v : r.vertices) m.vertices.push_back(v + offset);
    for (const Material& mat : r.materials) m.materials.push_back(mat);
    for (size_t t = 0; t < r.triangles.size(); ++t) {
      if (r.triangle_material[t] == kPortalMaterial) continue;
      const Triangle& tri = r.triangles[t];
      m.triangles.push_back(Triangle{{tri.v[0] + base, tri.v[1] + base, tri.v[2] + base}});
      m.triangle_material.push_back(uint16_t(r.triangle_material[t] + materials));
    }
    for (Light l : r.lights) {
      l.position = l.position + offset;
      m.lights.push_back(l);
    }
  }
  return m;
}

std::unique_ptr<BuildingDb> TracedRooms(const std::string& dir, const std::vector<Room>& rooms,
                                        uint32_t photons) {
  auto db = test_building::WriteBuilding(dir, rooms);
  TraceOptions t;
  t.photons_per_light = photons;
  TraceSummary ts;
  EXPECT_OK(TraceBuilding(*db, t, &ts));
  MapBuildSummary ms;
  EXPECT_OK(BuildPhotonMaps(*db, MapBuildOptions(), &ms));
  return db;
}

// Probes `points` in the split building (each in the room `room_of` names) and in the merged one
// and counts the points whose estimates differ by more than 4.5 sigma. The hand-built merged
// room need not trace the same photon paths as the split one, so the estimates are taken as
// independent: sigma^2 = a^2 / na + b^2 / nb (portal_seam tolerance above otherwise; 4.5 sigma:
// below 6.8e-6 per point, 2e-3 for 300 points).
int OutsideNoise(BuildingDb& split, BuildingDb& merged, const std::vector<ProbePoint>& points,
                 const std::function<uint32_t(Vec3d)>& room_of, bool through_portals,
                 double* worst) {
  ProbeOptions o;
  o.irradiance.k = 400;
  o.through_portals = through_portals;
  std::vector<ProbeResult> rm;
  EXPECT_OK(ProbeRoom(merged, 0, points, o, &rm));
  int outside = 0;
  *worst = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    std::vector<ProbeResult> r;
    EXPECT_OK(ProbeRoom(split, room_of(points[i].position), {points[i]}, o, &r));
    const double ea = Illuminance(r[0].total), eb = Illuminance(rm[i].total);
    const double na = std::max<uint32_t>(r[0].photons.photons, 1);
    const double nb = std::max<uint32_t>(rm[i].photons.photons, 1);
    const double sigma = std::sqrt(ea * ea / na + eb * eb / nb);
    const double z = sigma > 0 ? std::fabs(ea - eb) / sigma : (ea == eb ? 0 : INFINITY);
    *worst = std::max(*worst, z);
    if (z > 4.5) {
      ++outside;
      if (through_portals) {
        ADD_FAILURE() << "point (" << points[i].position.x << ", " << points[i].position.y << ", "
                      << points[i].position.z << "): " << ea << " lux against " << eb << " merged";
      }
    }
  }
  return outside;
}

// Floor points within 0.5 m of the door wall x = 4 across each door's width.
void AddFloorPoints(const Door& d, std::vector<ProbePoint>* p) {
  for (int i = 0; i < 10; ++i) {
    for (float y = d.y0 + 0.05f; y < d.y1; y += 0.1f) {
      p->push_back({{3.55 + 0.1 * i, double(y), 0.0}, {0, 0, 1}});
    }
  }
}

// A door in the corner of room 0 (y in [0, 1] at x = 4): the floor by it and the wall y = 0
// that runs on through the door into room 1.
TEST(PortalGather, CornerPortalMatchesTheMergedRoom) {
  TempDir tmp;
  const Door door{0.0f, 1.0f};
  const std::vector<Room> rooms = {DoorRoom(0, {0, 0, 0}, 4, 4, 4, {door}, {1}),
                                   DoorRoom(1, {4, 0, 0}, 4, 4, 0, {door}, {0})};
  auto split = TracedRooms(tmp.Sub("split"), rooms, 200000);
  auto merged = TracedRooms(tmp.Sub("merged"), {Merged(rooms)}, 200000);
  std::vector<ProbePoint> points;
  AddFloorPoints(door, &points);
  for (int i = 0; i < 10; ++i) {
    for (double z : {0.5, 1.0, 1.5}) points.push_back({{3.55 + 0.1 * i, 1e-4, z}, {0, 1, 0}});
  }
  auto room_of = [](Vec3d p) { return p.x < 4 ? 0u : 1u; };
  double worst = 0;
  EXPECT_EQ(OutsideNoise(*split, *merged, points, room_of, true, &worst), 0);
  std::printf("corner portal: %zu points, worst %.2f sigma", points.size(), worst);
  const int seam = OutsideNoise(*split, *merged, points, room_of, false, &worst);
  std::printf("; without the neighbours' photons %d outside the noise\n", seam);
  EXPECT_GT(seam, 5);
}

// Two doors 0.2 m apart in room 0's wall x = 4, to two rooms side by side (y < 2 and y > 2):
// points by the pillar between them see both neighbours.
TEST(PortalGather, TwoClosePortalsMatchTheMergedRoom) {
  TempDir tmp;
  const Door d1{1.0f, 1.9f}, d2{2.1f, 3.0f};
  const std::vector<Room> rooms = {
      DoorRoom(0, {0, 0, 0}, 4, 4, 4, {d1, d2}, {1, 2}), DoorRoom(1, {4, 0, 0}, 4, 2, 0, {d1}, {0}),
      DoorRoom(2, {4, 2, 0}, 4, 2, 0, {Door{d2.y0 - 2, d2.y1 - 2}}, {0})};
  auto split = TracedRooms(tmp.Sub("split"), rooms, 200000);
  auto merged = TracedRooms(tmp.Sub("merged"), {Merged(rooms)}, 200000);
  std::vector<ProbePoint> points;
  AddFloorPoints(d1, &points);
  AddFloorPoints(d2, &points);
  auto room_of = [](Vec3d p) { return p.x < 4 ? 0u : (p.y < 2 ? 1u : 2u); };
  double worst = 0;
  EXPECT_EQ(OutsideNoise(*split, *merged, points, room_of, true, &worst), 0);
  std::printf("two close portals: %zu points, worst %.2f sigma", points.size(), worst);
  const int seam = OutsideNoise(*split, *merged, points, room_of, false, &worst);
  std::printf("; without the neighbours' photons %d outside the noise\n", seam);
  EXPECT_GT(seam, 5);
}

}  // namespace
}  // namespace cellar
