// No seam at a doorway: two-rooms (a portal in the door) against two-rooms-merged (the same
// triangles as one room, the door an opening), probed point by point on a grid of floor and wall
// points within 0.5 m of the door on both sides (render/portal_gather.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "modeler/generate.h"
#include "render/map_builder.h"
#include "render/portal_gather.h"
#include "render/probe.h"
#include "tests/engine/test_util.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

std::unique_ptr<BuildingDb> Traced(const std::string& dir, const std::string& preset,
                                   uint32_t photons) {
  std::unique_ptr<BuildingDb> db;
  BuildingOpenOptions o;
  o.sync = SyncMode::kNone;
  EXPECT_OK(BuildingDb::Create(dir, o, &db));
  GenerateOptions g;
  g.preset = preset;
  EXPECT_OK(Generate(g, db.get(), nullptr));
  db.reset();
  EXPECT_OK(BuildingDb::Open(dir, o, &db));
  TraceOptions t;
  t.photons_per_light = photons;
  TraceSummary ts;
  EXPECT_OK(TraceBuilding(*db, t, &ts));
  MapBuildSummary ms;
  EXPECT_OK(BuildPhotonMaps(*db, MapBuildOptions(), &ms));
  return db;
}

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
  auto split = Traced(tmp.Sub("split"), "two-rooms", kPhotons);
  auto merged = Traced(tmp.Sub("merged"), "two-rooms-merged", kPhotons);
  const SeamCounts with = CompareWithMerged(*split, *merged, true);
  EXPECT_EQ(with.outside_noise, 0) << "worst " << with.worst_sigmas << " sigmas";
  // The test sees the seam: without the neighbours' photons the points at the threshold are off.
  const SeamCounts without = CompareWithMerged(*split, *merged, false);
  EXPECT_GT(without.outside_noise, 10) << "worst " << without.worst_sigmas << " sigmas";
}

}  // namespace
}  // namespace cellar
