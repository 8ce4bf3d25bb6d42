// ProbeRoom (render/probe.h) on traced buildings: world coordinates far from the origin, and the
// direct part by shadow rays through a portal.
#include "render/probe.h"

#include <gtest/gtest.h>

#include <cmath>

#include "base/math.h"
#include "modeler/generate.h"
#include "render/map_builder.h"
#include "render/portal_gather.h"
#include "render/renderer.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

// A copy of `src`'s rooms (not traced) with every room origin moved by `offset`.
std::unique_ptr<BuildingDb> Translated(BuildingDb& src, const std::string& dir, Vec3d offset) {
  std::unique_ptr<BuildingDb> db;
  BuildingOpenOptions o;
  o.sync = SyncMode::kNone;
  EXPECT_OK(BuildingDb::Create(dir, o, &db));
  ReadTransaction txn;
  EXPECT_OK(src.env().BeginRead(&txn));
  BuildingMeta meta = src.meta();
  meta.bounds_lo = meta.bounds_lo + offset;
  meta.bounds_hi = meta.bounds_hi + offset;
  EXPECT_OK(db->env().Update([&](WriteTransaction& w) -> Status {
    for (uint32_t r = 0; r < meta.room_count; ++r) {
      Room room;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, src.tables(), r, &room));
      room.origin = room.origin + offset;
      CELLAR_RETURN_IF_ERROR(WriteRoom(w, db->tables(), room));
    }
    return WriteBuildingMeta(w, db->tables(), meta);
  }));
  txn.Close();
  db.reset();
  EXPECT_OK(BuildingDb::Open(dir, o, &db));
  return db;
}

void TraceAndMap(BuildingDb& db, uint32_t photons) {
  TraceOptions t;
  t.photons_per_light = photons;
  TraceSummary ts;
  ASSERT_OK(TraceBuilding(db, t, &ts));
  MapBuildSummary ms;
  ASSERT_OK(BuildPhotonMaps(db, MapBuildOptions(), &ms));
}

// The floor centre and a wall point of every room, in world coordinates.
std::vector<ProbePoint> FloorAndWallPoints(BuildingDb& db, uint32_t room_id) {
  ReadTransaction txn;
  EXPECT_OK(db.env().BeginRead(&txn));
  Room room;
  EXPECT_OK(ReadRoom(txn, db.tables(), room_id, &room));
  Bounds3f b;
  for (Vec3f v : room.vertices) b.Extend(v);
  const Vec3d c{(double(b.lo.x) + b.hi.x) / 2, (double(b.lo.y) + b.hi.y) / 2, b.lo.z};
  return {{room.origin + c, {0, 0, 1}},
          {room.origin + Vec3d{c.x + 0.7, c.y - 0.4, c.z}, {0, 0, 1}},
          {room.origin + Vec3d{c.x, b.lo.y, 1.0}, {0, 1, 0}}};
}

// The hard case: the same building 10^6 m from the origin gives the same irradiance within
// 1e-3. Room-local frames keep the geometry and the photons the same up to the last bits of the
// portal crossings (tests/tracer/hard_cases_test.cc); the probe must convert its world points in
// double before going to float, or at 10^6 m a float's spacing (6 cm) would move every point.
TEST(Probe, BuildingFarFromTheOriginGivesTheSameIrradiance) {
  TempDir tmp;
  auto near = GeneratedBuilding(tmp.Sub("near"), "two-rooms");
  const Vec3d offset{1e6, -2e6, 1e6};
  auto far = Translated(*near, tmp.Sub("far"), offset);
  TraceAndMap(*near, 50000);
  TraceAndMap(*far, 50000);
  ProbeOptions o;
  o.direct = DirectMethod::kRays;
  for (uint32_t room = 0; room < near->meta().room_count; ++room) {
    std::vector<ProbePoint> pn = FloorAndWallPoints(*near, room), pf = pn;
    for (ProbePoint& p : pf) p.position = p.position + offset;
    std::vector<ProbeResult> rn, rf;
    ASSERT_OK(ProbeRoom(*near, room, pn, o, &rn));
    ASSERT_OK(ProbeRoom(*far, room, pf, o, &rf));
    for (size_t i = 0; i < pn.size(); ++i) {
      SCOPED_TRACE("room " + std::to_string(room) + " point " + std::to_string(i));
      EXPECT_GT(rn[i].photons.photons, 0u);
      EXPECT_GT(rn[i].total.x, 0);
      EXPECT_NEAR(rf[i].total.x, rn[i].total.x, 1e-3 * rn[i].total.x);
      EXPECT_NEAR(rf[i].indirect.x, rn[i].indirect.x, 1e-3 * rn[i].indirect.x);
      EXPECT_NEAR(rf[i].direct.x, rn[i].direct.x, 1e-3 * rn[i].direct.x + 1e-9);
      EXPECT_NEAR(rf[i].photons.direct.x, rn[i].photons.direct.x,
                  1e-3 * rn[i].photons.direct.x + 1e-9);
    }
  }
}

// Shadow rays leave the light's room through the door: a point of the other room that sees the
// light through the doorway gets Phi cos / (4 pi d^2) by rays, and the photons' own direct
// estimate agrees within its statistics.
TEST(Probe, DirectRaysCrossPortals) {
  TempDir tmp;
  auto db = GeneratedBuilding(tmp.Sub("b"), "two-rooms");
  TraceAndMap(*db, 50000);
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  Room lit, dark;
  ASSERT_OK(ReadRoom(txn, db->tables(), 0, &lit));
  ASSERT_OK(ReadRoom(txn, db->tables(), 1, &dark));
  txn.Close();
  const Room& with_light = lit.lights.empty() ? dark : lit;
  const Room& other = lit.lights.empty() ? lit : dark;
  ASSERT_EQ(with_light.lights.size(), 1u);
  const Light& light = with_light.lights[0];
  ASSERT_EQ(light.kind, LightKind::kPoint);
  const Vec3d light_world = with_light.origin + Vec3d(light.position);
  ASSERT_EQ(other.portals.size(), 1u);
  // The portal's centre, and the floor point of the other room on the line from the light
  // through it (the door is a vertical opening down to the floor, so the line goes down into
  // the other room).
  Vec3d door{0, 0, 0};
  const uint32_t first = other.portals[0].first_triangle;
  for (uint32_t t = first; t < first + other.portals[0].triangle_count; ++t) {
    for (uint32_t v : other.triangles[t].v) {
      door = door + Vec3d(other.vertices[v]);
    }
  }
  const double nv = 3.0 * other.portals[0].triangle_count;
  door = {door.x / nv, door.y / nv, door.z / nv};
  door = door + other.origin;
  const Vec3d dir{door.x - light_world.x, door.y - light_world.y, door.z - light_world.z};
  ASSERT_LT(dir.z, 0) << "the door's centre is below the light";
  Bounds3f b;
  for (Vec3f v : other.vertices) b.Extend(v);
  const double floor_z = other.origin.z + b.lo.z;
  const double s = (floor_z - light_world.z) / dir.z;
  const ProbePoint p{{light_world.x + dir.x * s, light_world.y + dir.y * s, floor_z}, {0, 0, 1}};
  ProbeOptions o;
  o.direct = DirectMethod::kRays;
  std::vector<ProbeResult> r;
  ASSERT_OK(ProbeRoom(*db, other.id, {p}, o, &r));
  const Vec3d to = light_world - p.position;
  const double d2 = to.x * to.x + to.y * to.y + to.z * to.z;
  const double exact = double(light.power.x) / (4 * kPi) * (to.z / std::sqrt(d2)) / d2;
  EXPECT_NEAR(r[0].direct.x, exact, 1e-4 * exact);
  EXPECT_GT(r[0].shadow_rays, 1u) << "the ray crossed the portal";
}

// The probe's caustic part is the renderer's estimate (render/portal_gather.h's sample-point
// estimate with RenderOptions' defaults, the room's own caustic map, bandwidths from each
// photon's m-th neighbour, at most CausticCap photons), computed here as the renderer's visit
// does, on FiveRooms' caustic (its floor mirror throws the light onto room 0's ceiling). The same
// arithmetic on the same photons: equal to the float, 1e-6 relative for any reordering.
TEST(Probe, CausticPartIsTheRenderersEstimate) {
  TempDir tmp;
  auto db = test_building::WriteBuilding(tmp.Sub("five"), test_building::FiveRooms());
  TraceAndMap(*db, 20000);
  PhotonMapMemory fallback;
  PhotonMapView view;
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  ASSERT_OK(ReadCausticMap(txn, db->tables(), 0, &fallback, &view));
  const PhotonMap caustics(view);
  ASSERT_GT(caustics.size(), 100u);
  const RenderOptions render;
  const uint32_t cap = CausticCap(render.caustic_k_nearest);
  std::vector<FoundPhoton> scratch(cap + render.caustic_k_nearest + 1);
  std::vector<float> h(caustics.size());
  for (size_t i = 0; i < caustics.size(); ++i) {
    h[i] = CausticBandwidth(caustics, i, render.caustic_k_nearest, render.caustic_max_radius,
                            scratch.data());
  }
  Room room;
  ASSERT_OK(ReadRoom(txn, db->tables(), 0, &room));
  // A grid over the ceiling (z = 3, facing down) around the caustic, and points off it.
  std::vector<ProbePoint> points;
  for (int i = 0; i <= 8; ++i) {
    for (int j = 0; j <= 8; ++j) {
      points.push_back(ProbePoint{room.origin + Vec3d{0.5 + 0.375 * i, 0.5 + 0.375 * j, 3.0},
                                  Vec3f{0, 0, -1}});
    }
  }
  ProbeOptions o;
  o.indirect = IndirectMethod::kPhotons;
  std::vector<ProbeResult> results;
  ASSERT_OK(ProbeRoom(*db, 0, points, o, &results));
  ASSERT_EQ(results.size(), points.size());
  size_t lit = 0;
  for (const ProbeResult& r : results) {
    const Vec3f x = (r.point.position - room.origin).ToFloat();
    const Vec3f want = CausticIrradiance(caustics, h.data(), render.caustic_max_radius, cap, x,
                                         r.point.normal, scratch.data());
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(r.caustic[c], want[c], 1e-6f * want[c]) << "at " << x.x << ", " << x.y;
    }
    lit += want.x > 0;
    // The caustic part is in the indirect part, not the direct one.
    EXPECT_GE(r.indirect.x, r.caustic.x);
  }
  EXPECT_GT(lit, points.size() / 4);  // the grid covers the caustic
}

TEST(Probe, Errors) {
  TempDir tmp;
  auto db = GeneratedBuilding(tmp.Sub("b"), "box");
  std::vector<ProbeResult> r;
  const std::vector<ProbePoint> floor{{{2, 2, 0}, {0, 0, 1}}};
  Status s = ProbeRoom(*db, 0, floor, ProbeOptions(), &r);
  EXPECT_TRUE(s.IsNotReady()) << s.ToString();
  EXPECT_NE(s.ToString().find("has not been traced: run `cellar trace"), std::string::npos)
      << s.ToString();
  s = ProbeRoom(*db, 3, floor, ProbeOptions(), &r);
  EXPECT_NE(s.ToString().find("room 3 does not exist"), std::string::npos) << s.ToString();
  s = ProbeRoom(*db, 0, {{{2, 2, -0.01}, {0, 0, 1}}}, ProbeOptions(), &r);
  EXPECT_NE(s.ToString().find("outside room 0"), std::string::npos) << s.ToString();
  // A millimetre off the floor is still in the room (bounds_slack).
  TraceAndMap(*db, 2000);
  EXPECT_OK(ProbeRoom(*db, 0, {{{2, 2, -0.0009}, {0, 0, 1}}}, ProbeOptions(), &r));
}

}  // namespace
}  // namespace cellar
