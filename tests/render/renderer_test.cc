// Renderer tests: direct light against the analytic answer, portal transparency (two rooms joined
// by a portal render like the same geometry as one room), the rays table's life cycle, thread
// independence, and PNG output.
//
// The buildings here are built by hand (tests/support/test_buildings.h), so every number the tests
// compare against can be derived from the geometry below.
#include "render/renderer.h"

#include <gtest/gtest.h>
#include <png.h>
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "accel/room_accel.h"
#include "base/math.h"
#include "modeler/generate.h"
#include "render/map_builder.h"
#include "render/photon_map.h"
#include "render/png_image.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

// --- Hand-built buildings ------------------------------------------------------------------------

using test_building::kDoorY0;
using test_building::kDoorY1;
using test_building::kDoorZ1;
using test_building::RoomBuilder;
using test_building::WallWithDoor;

// The rooms written as a building whose trace finished without storing a photon: `vis` (room i's
// light visibility) stands for what it found. Every room must pass Room::Validate.
std::unique_ptr<BuildingDb> WriteTraced(const std::string& dir, const std::vector<Room>& rooms,
                                        std::vector<std::vector<VisibleLight>> vis = {}) {
  test_building::BuildingContents contents;
  contents.validate = true;
  contents.light_visibility = std::move(vis);
  contents.traced = true;
  contents.bounds_lo = {0, 0, 0};
  contents.bounds_hi = {8, 4, 3};
  return test_building::WriteBuilding(dir, rooms, contents);
}

// The `box` building: one closed room 4 x 4 x 3 m, albedo 0.5, a 100 W point light at the centre.
const Vec3f kBoxLight{2, 2, 1.5f};
constexpr float kBoxPower = 100;
std::unique_ptr<BuildingDb> MakeBox(const std::string& dir) {
  RoomBuilder b(0, {0, 0, 0});
  const uint16_t grey = b.AddMaterial({0.5f, 0.5f, 0.5f});
  b.Box({0, 0, 0}, {4, 4, 3}, grey);
  b.PointLight(0, kBoxLight, {kBoxPower, kBoxPower, kBoxPower});
  return WriteTraced(dir, {b.room()});
}

// Two rooms 4 x 4 x 3 m side by side along x, joined by a door in the wall x = 4 (world), or the
// same geometry as one room (`merged`). Room 0 has a 100 W point light (unless not
// `point_light`), room 1 (or the merged room's right half) a 60 W rect light on the ceiling.
// Room 1's frame starts at world x = 4, so portal crossings convert coordinates.
const Vec3f kPointLightWorld{2, 2, 2.5f};
constexpr float kRectX0 = 5.5f, kRectY0 = 1.5f, kRectZ = 2.95f;
std::unique_ptr<BuildingDb> MakeTwoRooms(const std::string& dir, bool merged,
                                         bool point_light = true) {
  const Vec3f point_power{100, 90, 80}, rect_power{40, 50, 60};
  if (merged) {
    RoomBuilder b(0, {0, 0, 0});
    const uint16_t grey = b.AddMaterial({0.6f, 0.5f, 0.4f});
    b.Box({0, 0, 0}, {8, 4, 3}, grey);
    WallWithDoor(&b, 4, grey);
    if (point_light) b.PointLight(0, kPointLightWorld, point_power);
    b.CeilingRectLight(1, kRectX0, kRectY0, kRectZ, 1, 1, rect_power);
    return WriteTraced(dir, {b.room()});
  }
  RoomBuilder a(0, {0, 0, 0});
  const uint16_t grey_a = a.AddMaterial({0.6f, 0.5f, 0.4f});
  a.Box({0, 0, 0}, {4, 4, 3}, grey_a, grey_a, grey_a, {.x_hi = true});
  WallWithDoor(&a, 4, grey_a);
  if (point_light) a.PointLight(0, kPointLightWorld, point_power);
  a.Portal(0, 4, kDoorY0, kDoorY1, 0, kDoorZ1, 1);

  RoomBuilder b(1, {4, 0, 0});
  const uint16_t grey_b = b.AddMaterial({0.6f, 0.5f, 0.4f});
  b.Box({0, 0, 0}, {4, 4, 3}, grey_b, grey_b, grey_b, {.x_lo = true});
  WallWithDoor(&b, 0, grey_b);
  b.CeilingRectLight(1, kRectX0 - 4, kRectY0, kRectZ, 1, 1, rect_power);
  b.Portal(0, 0, kDoorY0, kDoorY1, 0, kDoorZ1, 0);

  std::vector<Room> rooms = {a.room(), b.room()};
  std::vector<std::vector<VisibleLight>> vis(2);
  vis[0].push_back(VisibleLight{1, rooms[1].origin, rooms[1].lights[0]});
  if (point_light) vis[1].push_back(VisibleLight{0, rooms[0].origin, rooms[0].lights[0]});
  return WriteTraced(dir, rooms, std::move(vis));
}

// Looks from room 0 through the door into room 1.
CameraSpec DoorCamera() {
  CameraSpec c;
  c.room = 0;
  c.eye = {1.5, 2, 1.4};
  c.target = {6, 2, 1.2};
  c.vertical_fov_degrees = 50;
  return c;
}

uint64_t RayRecords(BuildingDb& db) {
  ReadTransaction txn;
  EXPECT_OK(db.env().BeginRead(&txn));
  uint64_t n = 0;
  EXPECT_OK(txn.Count(db.tables().rays, &n));
  return n;
}

// The direction of the camera ray through image point (sx, sy) in pixels, as the renderer builds
// it (renderer.h: pinhole, top row first).
Vec3d CameraDirection(const RenderOptions& o, double sx, double sy) {
  const CameraSpec& c = o.camera;
  Vec3d f = c.target - c.eye;
  const double fl = std::sqrt(f.x * f.x + f.y * f.y + f.z * f.z);
  f = {f.x / fl, f.y / fl, f.z / fl};
  const Vec3d up(c.up);
  Vec3d r{f.y * up.z - f.z * up.y, f.z * up.x - f.x * up.z, f.x * up.y - f.y * up.x};
  const double rl = std::sqrt(r.x * r.x + r.y * r.y + r.z * r.z);
  r = {r.x / rl, r.y / rl, r.z / rl};
  const Vec3d u{r.y * f.z - r.z * f.y, r.z * f.x - r.x * f.z, r.x * f.y - r.y * f.x};
  const double t = std::tan(c.vertical_fov_degrees * kPi / 360.0);
  const double nx = (2 * sx / o.width - 1) * (double(o.width) / o.height) * t;
  const double ny = (1 - 2 * sy / o.height) * t;
  return {f.x + nx * r.x + ny * u.x, f.y + nx * r.y + ny * u.y, f.z + nx * r.z + ny * u.z};
}

// Traces the building's photons and builds its photon maps.
void TraceAndMap(BuildingDb& db, uint32_t photons_per_light) {
  TraceOptions t;
  t.photons_per_light = photons_per_light;
  t.seed = 11;
  TraceSummary ts;
  ASSERT_OK(TraceBuilding(db, t, &ts));
  MapBuildSummary ms;
  ASSERT_OK(BuildPhotonMaps(db, MapBuildOptions(), &ms));
}

// --- Tests ---------------------------------------------------------------------------------------

// A camera in the `box` preset (the same room as MakeBox) looking at the wall y = 4: the radiance
// of a pixel is the direct radiance albedo / pi * I cos(theta) / d^2 averaged over the pixel's
// footprint on the wall. The reference averages the analytic value over a 16 x 16 grid of the
// footprint; the tolerance is the spread of the analytic value over the footprint (the renderer's
// 64 jittered samples can fall anywhere in it) plus 0.1% for float arithmetic.
TEST(Renderer, BoxDirectLightMatchesAnalyticRadiance) {
  TempDir dir;
  auto db = GeneratedBuilding(dir.Sub("box"), "box");
  RenderOptions o;
  o.camera.room = 0;
  o.camera.eye = {2, 0.5, 1.5};
  o.camera.target = {2.6, 4, 1.1};
  o.width = 33;
  o.height = 25;
  o.spp = 64;
  o.indirect = false;
  o.preview = true;  // the box untraced: its own light, by shadow rays
  Image image;
  RenderSummary summary;
  ASSERT_OK(RenderImage(*db, o, &image, &summary));
  ASSERT_EQ(image.width, 33);
  ASSERT_EQ(image.height, 25);
  ASSERT_EQ(image.rgb.size(), 3u * 33 * 25);
  EXPECT_EQ(summary.room_visits, 1u);
  EXPECT_EQ(summary.rays_through_portals, 0u);
  EXPECT_EQ(summary.camera_rays, 33u * 25 * 64);
  EXPECT_EQ(summary.shadow_rays, 33u * 25 * 64);  // one light, every hit faces it

  const double intensity = kBoxPower / (4 * kPi);
  auto radiance_on_back_wall = [&](double sx, double sy, bool* on_wall) {
    const Vec3d d = CameraDirection(o, sx, sy);
    const double t = (4 - o.camera.eye.y) / d.y;
    const Vec3d p{o.camera.eye.x + t * d.x, 4, o.camera.eye.z + t * d.z};
    *on_wall = p.x > 0.01 && p.x < 3.99 && p.z > 0.01 && p.z < 2.99;
    const Vec3d to{kBoxLight.x - p.x, kBoxLight.y - p.y, kBoxLight.z - p.z};
    const double d2 = to.x * to.x + to.y * to.y + to.z * to.z;
    const double cos_theta = -to.y / std::sqrt(d2);  // the wall's normal is -y
    return 0.5 / kPi * intensity * cos_theta / d2;
  };
  int checked = 0;
  for (int py = 0; py < o.height; py += 3) {
    for (int px = 0; px < o.width; px += 4) {
      double sum = 0, lo = INFINITY, hi = -INFINITY;
      bool all_on_wall = true;
      for (int j = 0; j < 16; ++j) {
        for (int i = 0; i < 16; ++i) {
          bool on_wall;
          const double l =
              radiance_on_back_wall(px + (i + 0.5) / 16, py + (j + 0.5) / 16, &on_wall);
          all_on_wall &= on_wall;
          sum += l;
          lo = std::min(lo, l);
          hi = std::max(hi, l);
        }
      }
      if (!all_on_wall) continue;
      const double expected = sum / 256;
      const double tolerance = (hi - lo) + 1e-3 * expected;
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(image.rgb[3 * (py * o.width + px) + k], expected, tolerance)
            << "pixel " << px << "," << py;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 30);
}

TEST(Renderer, BadCameraRoomIsNotFound) {
  TempDir dir;
  auto db = MakeBox(dir.Sub("box"));
  RenderOptions o;
  o.camera.room = 7;
  o.camera.eye = {2, 2, 1.5};
  o.camera.target = {2, 4, 1.5};
  o.width = 8;
  o.height = 8;
  Image image;
  RenderSummary summary;
  Status s = RenderImage(*db, o, &image, &summary);
  EXPECT_TRUE(s.IsNotFound()) << s.ToString();
  EXPECT_NE(s.message().find("room 7 does not exist"), std::string::npos) << s.ToString();
}

TEST(Renderer, EyeOutsideTheRoomIsInvalidArgument) {
  TempDir dir;
  auto db = MakeBox(dir.Sub("box"));
  RenderOptions o;
  o.camera.eye = {2, 5, 1.5};
  o.camera.target = {2, 4, 1.5};
  o.width = 8;
  o.height = 8;
  Image image;
  Status s = RenderImage(*db, o, &image, nullptr);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_NE(s.message().find("outside room 0"), std::string::npos) << s.ToString();
}

// Rays that reach the door are queued in the rays table for room 1, which is visited after room
// 0; the table is empty again at the end, and a leftover ray of an interrupted render is dropped.
TEST(Renderer, QueuesRaysThroughPortalsAndEmptiesTheRaysTable) {
  TempDir dir;
  auto db = MakeTwoRooms(dir.Sub("two"), false);
  // A leftover block of a killed render: a camera ray that would light a pixel white.
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) {
    QueuedRay q{};
    q.origin[0] = 4.0;
    q.origin[1] = 2.0;
    q.origin[2] = 1.0;
    q.direction[0] = 1;
    q.weight[0] = q.weight[1] = q.weight[2] = 1e6f;
    q.t_max = INFINITY;
    q.kind = uint16_t(RayKind::kCamera);
    return WriteRayBlock(txn, db->tables(), 1, 0, &q, 1);
  }));
  ASSERT_EQ(RayRecords(*db), 1u);
  RenderOptions o;
  o.camera = DoorCamera();
  o.width = 64;
  o.height = 48;
  o.spp = 2;
  o.indirect = false;
  Image image;
  RenderSummary summary;
  ASSERT_OK(RenderImage(*db, o, &image, &summary));
  EXPECT_EQ(RayRecords(*db), 0u);
  EXPECT_GE(summary.room_visits, 2u);
  EXPECT_EQ(summary.rooms_touched, 2u);
  EXPECT_GT(summary.rays_through_portals, 0u);
  EXPECT_GT(summary.shadow_rays, 0u);
  for (float v : image.rgb) EXPECT_LT(v, 1e3f);  // the leftover ray was not traced
}

// rooms_seen counts the rooms camera rays reached, lights_sampled the lights shadow rays went
// to: looking through the door, both rooms and both lights; looking at the wall away from the
// door, one room seen, yet both lights sampled (room 1's rect light lights room 0 through the
// door) and both rooms loaded (the shadow rays continue through the door).
TEST(Renderer, SummaryCountsRoomsSeenAndLightsSampled) {
  TempDir dir;
  auto db = MakeTwoRooms(dir.Sub("two"), false);
  RenderOptions o;
  o.width = 32;
  o.height = 24;
  o.spp = 1;
  o.indirect = false;
  Image image;
  RenderSummary through;
  o.camera = DoorCamera();
  ASSERT_OK(RenderImage(*db, o, &image, &through));
  EXPECT_EQ(through.rooms_seen, 2u);
  EXPECT_EQ(through.lights_sampled, 2u);
  RenderSummary away;
  o.camera.eye = {3.0, 2, 1.4};
  o.camera.target = {0, 2, 1.2};
  ASSERT_OK(RenderImage(*db, o, &image, &away));
  EXPECT_EQ(away.rooms_seen, 1u);
  EXPECT_EQ(away.rooms_touched, 2u);
  EXPECT_EQ(away.lights_sampled, 2u);
}

// The same picture with 1 or 2 threads and with batches far smaller than the image: pixel sums
// are fixed point, so the images are identical to the bit.
TEST(Renderer, ImageDoesNotDependOnThreadsOrBatchSize) {
  TempDir dir;
  auto db = MakeTwoRooms(dir.Sub("two"), false);
  RenderOptions o;
  o.camera = DoorCamera();
  o.width = 80;
  o.height = 60;
  o.spp = 3;
  o.threads = 1;
  Image a, b;
  RenderSummary sa, sb;
  ASSERT_OK(RenderImage(*db, o, &a, &sa));
  o.threads = 2;
  o.rays_per_batch = 1000;  // below one block: every batch takes a single block or 4096 samples
  ASSERT_OK(RenderImage(*db, o, &b, &sb));
  EXPECT_GT(sb.batches, sa.batches);
  EXPECT_EQ(sa.camera_rays, sb.camera_rays);
  EXPECT_EQ(sa.shadow_rays, sb.shadow_rays);
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  EXPECT_EQ(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)), 0);
  EXPECT_EQ(RayRecords(*db), 0u);
}

// Portal transparency, direct light only: the two-room building and the merged room are the same
// geometry with the same lights, and the renderer draws the same random numbers for a camera
// path whether or not it crossed the door (they are keyed on the ray's direction, not on its
// depth), so the images differ only by float rounding of the coordinates re-based at the portal.
TEST(Renderer, PortalIsTransparentForDirectLight) {
  TempDir dir;
  auto two = MakeTwoRooms(dir.Sub("two"), false);
  auto one = MakeTwoRooms(dir.Sub("one"), true);
  RenderOptions o;
  o.camera = DoorCamera();
  o.width = 96;
  o.height = 72;
  o.spp = 4;
  o.indirect = false;
  Image a, b;
  RenderSummary sa, sb;
  ASSERT_OK(RenderImage(*two, o, &a, &sa));
  ASSERT_OK(RenderImage(*one, o, &b, &sb));
  EXPECT_GE(sa.room_visits, 2u);
  EXPECT_EQ(sb.room_visits, 1u);
  EXPECT_GT(sa.rays_through_portals, 0u);
  EXPECT_EQ(sb.rays_through_portals, 0u);
  // Rays that graze an edge of the door frame can pass in one building and not the other; allow
  // a handful of such pixels. A camera ray that crossed the door well inside it goes on along
  // its own line (PortalEntryOnRay), so its hit is the open door's to float rounding.
  int differing = 0;
  double sum_a = 0, sum_b = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    sum_a += a.rgb[i];
    sum_b += b.rgb[i];
    if (std::abs(a.rgb[i] - b.rgb[i]) > 1e-3f * std::max(a.rgb[i], b.rgb[i]) + 1e-6f) {
      ++differing;
    }
  }
  EXPECT_LE(differing, 3) << "of " << a.rgb.size() << " values";
  EXPECT_NEAR(sum_a, sum_b, 1e-4 * sum_b);
}

// Camera rays that cross the door within a fraction of a millimetre of its edges: a camera with a
// field of view of 0.01 degrees looks at the threshold (where the door meets the floor under it)
// and at the corner where it meets the jamb too, so that its 64 x 64 rays cross the door plane
// within 0.25 mm of the edge, on both sides of it. A ray that enters room 1 just above the
// threshold must hit room 1's floor, however short its way there: it is lit by room 1's rect
// light like the merged room's, never black, and the image is the merged room's up to float
// rounding. Only the rect light shines: room 0's point light reaches room 1's floor by door
// shadow rays, and those leaving the floor within 0.1 mm of the wall's foot skip the wall
// (kSurfaceEpsilon), in both buildings, at points that the entry point moves by up to 0.1 mm.
// Returns the samples that came back black where the merged room's are lit, and counts those
// that differ at all in *differing.
// 64 x 64 rays from `eye` in room 0 within 0.01 degrees of `target`, direct light only: they
// meet a door within a fraction of a millimetre of the point aimed at.
RenderOptions NarrowView(Vec3d eye, Vec3d target) {
  RenderOptions o;
  o.camera.room = 0;
  o.camera.eye = eye;
  o.camera.target = target;
  o.camera.vertical_fov_degrees = 0.01f;
  o.width = 64;
  o.height = 64;
  o.spp = 1;
  o.indirect = false;
  return o;
}

int BlackRaysThroughTheDoor(BuildingDb& two, BuildingDb& one, Vec3d eye, Vec3d target,
                            int* differing) {
  const RenderOptions o = NarrowView(eye, target);
  Image a, b;
  RenderSummary sa, sb;
  EXPECT_OK(RenderImage(two, o, &a, &sa));
  EXPECT_OK(RenderImage(one, o, &b, &sb));
  EXPECT_GT(sa.rays_through_portals, 0u);
  EXPECT_EQ(sb.rays_through_portals, 0u);
  int black = 0;
  *differing = 0;
  for (size_t p = 0; p + 2 < a.rgb.size(); p += 3) {
    bool lit_a = false, lit_b = false, differs = false;
    for (size_t k = p; k < p + 3; ++k) {
      lit_a |= a.rgb[k] > 0;
      lit_b |= b.rgb[k] > 0;
      differs |= std::abs(a.rgb[k] - b.rgb[k]) > 1e-3f * std::max(a.rgb[k], b.rgb[k]) + 1e-6f;
    }
    black += lit_b && !lit_a;
    *differing += differs;
  }
  return black;
}

TEST(Renderer, CameraRaysCrossingADoorAtItsEdgesHitTheNextRoom) {
  TempDir dir;
  auto two = MakeTwoRooms(dir.Sub("two"), false, /*point_light=*/false);
  auto one = MakeTwoRooms(dir.Sub("one"), true, /*point_light=*/false);
  struct View {
    const char* what;
    Vec3d eye, target;  // the target is on the door's edge, at x = 4
  };
  const View views[] = {
      {"threshold", {2, 2, 1}, {4, 2, 0}},
      {"threshold and jamb", {2, 2.5, 1}, {4, kDoorY0, 0}},
      {"threshold and jamb, from the side", {3, 3.5, 0.5}, {4, kDoorY0, 0}},
  };
  for (const View& v : views) {
    int differing = 0;
    const int black = BlackRaysThroughTheDoor(*two, *one, v.eye, v.target, &differing);
    std::printf("%s: %d of 4096 rays black, %d differ from the merged room\n", v.what, black,
                differing);
    EXPECT_EQ(black, 0) << v.what;
    EXPECT_LE(differing, 4) << v.what;
  }
}

// Shadow rays that cross the door just above its threshold, heading down: the camera (field of
// view 0.01 degrees, 64 x 64 rays) looks at the points of room 0's back wall whose shadow rays to
// the light under room 1's floor (test_building::TwoRoomsOverALight) cross the door within
// 0.06 mm of the threshold, at its middle and at its corner with the jamb. Room 1's floor blocks
// every one of them, however close to the door it meets it: the image is black.
TEST(Renderer, ShadowRaysCrossingADoorJustAboveItsThresholdMeetTheFloor) {
  TempDir dir;
  auto db = test_building::TwoRoomsOverALight(dir.Sub("two"));
  for (const double y : {2.0, 3.0 * kDoorY0 - 4.0}) {    // crossing at y = 2 and at the jamb
    RenderOptions o = NarrowView({2, y, 2}, {0, y, 2});  // crosses the door plane at h = 0
    o.preview = true;  // untraced: the light through the door is the test building's own record
    Image image;
    RenderSummary summary;
    ASSERT_OK(RenderImage(*db, o, &image, &summary));
    EXPECT_GT(summary.rays_through_portals, 1000u) << "shadow rays crossed the door";
    int lit = 0;
    for (size_t p = 0; p + 2 < image.rgb.size(); p += 3) {
      lit += image.rgb[p] > 0 || image.rgb[p + 1] > 0 || image.rgb[p + 2] > 0;
    }
    std::printf("shadow rays over the threshold at y = %.1f: %d of 4096 pixels lit\n", y, lit);
    EXPECT_EQ(lit, 0) << "y " << y;
  }
}

// Photons laid on a regular 200 x 200 grid on the floor z = 0 of a 4 x 4 m room (room-local),
// bounce 1, facing up, and stored as the room's photon map. Direct-light photons (bounce 0) and
// photons on the floor's underside (normal -z) with large powers are mixed in: the estimate must
// leave them out. The photons are stored as the room's impacts too, with a trace config, as a
// finished trace and `cellar maps` would leave them. Returns the flux density of the counted
// photons (W/m^2), after RGBE rounding.
double WriteLatticeFloorMap(BuildingDb& db, uint32_t room) {
  const int n = 200;  // 2500 photons per m^2
  const float photon_power = 0.004f;
  std::vector<PhotonImpact> photons;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      PhotonImpact p{};
      p.position[0] = (i + 0.5f) * 4.0f / n;
      p.position[1] = (j + 0.5f) * 4.0f / n;
      p.position[2] = 0;
      EncodeRgbe({photon_power, photon_power, photon_power}, p.power);
      EncodeOctahedral({0, 0, 1}, p.normal);
      p.bounce = 1;
      photons.push_back(p);
      if ((i + j) % 7 == 0) {
        PhotonImpact direct = p;
        direct.bounce = 0;
        EncodeRgbe({50, 50, 50}, direct.power);
        photons.push_back(direct);
        PhotonImpact under = p;
        EncodeOctahedral({0, 0, -1}, under.normal);
        EncodeRgbe({50, 50, 50}, under.power);
        photons.push_back(under);
      }
    }
  }
  EXPECT_OK(db.env().Update([&](WriteTransaction& txn) -> Status {
    CELLAR_RETURN_IF_ERROR(WriteTraceConfig(txn, db.tables(), TraceConfig()));
    return WriteImpactBlock(txn, db.tables(), room, 0, photons.data(), photons.size());
  }));
  PhotonMapHeader header;
  std::vector<PhotonNode> nodes;
  BuildLeftBalancedKdTree(photons, &nodes, &header);
  EXPECT_OK(db.env().Update([&](WriteTransaction& txn) {
    return WritePhotonMap(txn, db.tables(), room, header, nodes.data());
  }));
  uint8_t rgbe[4];
  EncodeRgbe({photon_power, photon_power, photon_power}, rgbe);
  return DecodeRgbe(rgbe).x * n * n / 16.0;
}

// On a regular lattice the disc holding the k nearest photons is off by about one ring of
// photons: 2 pi r / h photons out of k, ~2 sqrt(pi / k) = 35% at worst for k = 100, but averaged
// over the disc centres of a pixel's samples the error is a few percent.
constexpr double kLatticeTolerance = 0.08;

// Indirect light: the lattice's flux density E on the box floor gives a floor radiance
// albedo / pi * E (Jensen's estimate with f_r = albedo / pi).
TEST(Renderer, IndirectEstimateMatchesPhotonFluxDensity) {
  TempDir dir;
  auto db = MakeBox(dir.Sub("box"));
  const double flux_density = WriteLatticeFloorMap(*db, 0);
  RenderOptions o;
  o.camera.eye = {2, 2, 2.5};
  o.camera.target = {2, 2, 0};
  o.camera.up = {0, 1, 0};
  o.camera.vertical_fov_degrees = 40;
  o.width = 16;
  o.height = 16;
  o.spp = 2;
  o.direct = false;
  o.k_nearest = 100;
  o.max_radius = 0.3f;
  Image image;
  RenderSummary summary;
  ASSERT_OK(RenderImage(*db, o, &image, &summary));
  EXPECT_EQ(summary.shadow_rays, 0u);
  const double expected = 0.5 / kPi * flux_density;
  for (size_t i = 0; i < image.rgb.size(); ++i) {
    EXPECT_NEAR(image.rgb[i], expected, kLatticeTolerance * expected) << "value " << i;
  }
}

// A camera ray that crosses the door is shaded with the photon map of the room it lands in,
// queried in that room's frame (room 1's origin is at world x = 4).
TEST(Renderer, IndirectThroughPortalUsesTheNeighboursMap) {
  TempDir dir;
  auto db = MakeTwoRooms(dir.Sub("two"), false);
  const double flux_density = WriteLatticeFloorMap(*db, 1);
  RenderOptions o;
  o.camera.eye = {1.5, 2, 1.8};
  o.camera.target = {6, 2, 0};  // through the door, onto room 1's floor
  o.camera.vertical_fov_degrees = 8;
  o.width = 12;
  o.height = 12;
  o.spp = 2;
  o.direct = false;
  Image image;
  RenderSummary summary;
  ASSERT_OK(RenderImage(*db, o, &image, &summary));
  EXPECT_EQ(summary.rays_through_portals, 12u * 12 * 2);
  const float albedo[3] = {0.6f, 0.5f, 0.4f};
  for (size_t i = 0; i < image.rgb.size(); ++i) {
    const double expected = albedo[i % 3] / kPi * flux_density;
    EXPECT_NEAR(image.rgb[i], expected, kLatticeTolerance * expected) << "value " << i;
  }
}

// A mirror wall in the box: the camera sees the lit wall behind it through the mirror, dimmed by
// the mirror's reflectance; with max_depth 0 the mirror shows black.
TEST(Renderer, MirrorReflectsAndCountsTowardsDepth) {
  TempDir dir;
  RoomBuilder b(0, {0, 0, 0});
  const uint16_t grey = b.AddMaterial({0.5f, 0.5f, 0.5f});
  const uint16_t mirror = b.AddMaterial({0.8f, 0.8f, 0.8f}, MaterialKind::kMirror);
  b.AxisQuad(2, 0, 0, 4, 0, 4, grey);
  b.AxisQuad(2, 3, 0, 4, 0, 4, grey);
  b.AxisQuad(1, 0, 0, 3, 0, 4, grey);
  b.AxisQuad(1, 4, 0, 3, 0, 4, mirror);
  b.AxisQuad(0, 0, 0, 4, 0, 3, grey);
  b.AxisQuad(0, 4, 0, 4, 0, 3, grey);
  b.PointLight(0, kBoxLight, {kBoxPower, kBoxPower, kBoxPower});
  auto db = WriteTraced(dir.Sub("mirror"), {b.room()});
  ASSERT_NE(db, nullptr);

  RenderOptions o;
  o.camera.eye = {2, 1, 1.5};
  o.camera.target = {2, 4, 1.5};
  o.camera.vertical_fov_degrees = 10;  // the centre of the view sees only the mirror
  o.width = 9;
  o.height = 9;
  o.spp = 4;
  o.indirect = false;
  Image image;
  ASSERT_OK(RenderImage(*db, o, &image, nullptr));
  // Through the mirror the camera sees the wall y = 0 head-on, 2 m from the light: 0.8 times
  // albedo / pi * I / d^2 at the centre.
  const double expected = 0.8 * 0.5 / kPi * kBoxPower / (4 * kPi) / 4.0;
  const size_t centre = 3 * (4 * 9 + 4);
  EXPECT_NEAR(image.rgb[centre], expected, 0.01 * expected);
  o.max_depth = 0;
  ASSERT_OK(RenderImage(*db, o, &image, nullptr));
  EXPECT_EQ(image.rgb[centre], 0.0f);
}

// The part of an image that the portal cannot change: pixels whose hit points (pixel centre and
// corners, in the merged room) lie farther than `margin` from the plane of the door's portal, or
// on the dividing wall in that plane. Near that
// plane the two buildings' photon maps differ on purpose: the merged room's map holds the photons
// of both halves, so an estimate near the wall x = 4 also gathers photons from the other side of
// the wall (through it, on the floor and ceiling) and through the door, while each room of the
// two-room building sees only its own photons (the paper's boundary effect, Section 8).
// *footprint receives each usable pixel's area on the surface it sees (m^2), for the noise bound.
void PixelsAwayFromPortal(BuildingDb& two, BuildingDb& merged, const RenderOptions& o,
                          double margin, std::vector<bool>* usable,
                          std::vector<double>* footprint) {
  Room r0, m;
  {
    ReadTransaction txn;
    ASSERT_OK(two.env().BeginRead(&txn));
    ASSERT_OK(ReadRoom(txn, two.tables(), 0, &r0));
    ReadTransaction txn2;
    ASSERT_OK(merged.env().BeginRead(&txn2));
    ASSERT_OK(ReadRoom(txn2, merged.tables(), 0, &m));
  }
  ASSERT_FALSE(r0.portals.empty());
  // The portal's plane, in world coordinates.
  const Triangle& pt = r0.triangles[r0.portals[0].first_triangle];
  const Vec3f v0 = r0.vertices[pt.v[0]], v1 = r0.vertices[pt.v[1]], v2 = r0.vertices[pt.v[2]];
  const Vec3f n = Normalize(Cross(v1 - v0, v2 - v0));
  const Vec3d p0 = r0.origin + Vec3d(v0);

  std::unique_ptr<RayDevice> device;
  ASSERT_OK(RayDevice::Create(&device));
  std::unique_ptr<RoomAccel> accel;
  ASSERT_OK(EmbreeRoomAccel::Build(*device, m, &accel));
  const double t = std::tan(o.camera.vertical_fov_degrees * kPi / 360.0);
  const double pixel_size = 2 * t / o.height;  // on the image plane at distance 1, square pixels
  usable->assign(size_t(o.width) * o.height, false);
  footprint->assign(size_t(o.width) * o.height, 0.0);
  const Vec3f eye = (o.camera.eye - m.origin).ToFloat();
  // Whether the ray through image point (sx, sy) sees a point the split cannot change.
  auto unaffected = [&](double sx, double sy, std::optional<RayHit>* hit_out, Vec3f* dir) {
    const Vec3d dd = CameraDirection(o, sx, sy);
    const double len = std::sqrt(dd.x * dd.x + dd.y * dd.y + dd.z * dd.z);
    const Vec3f d = Vec3d(dd.x / len, dd.y / len, dd.z / len).ToFloat();
    const std::optional<RayHit> hit = accel->Intersect(eye, d, 0, INFINITY);
    if (hit_out) *hit_out = hit;
    if (dir) *dir = d;
    if (!hit) return false;
    const Vec3d p = m.origin + Vec3d(eye + d * hit->t);
    const double dist = std::abs((p.x - p0.x) * n.x + (p.y - p0.y) * n.y + (p.z - p0.z) * n.z);
    // On the dividing wall itself the photons of the other side face the other way and are
    // rejected by the estimate's normal test: the wall is unaffected.
    const bool on_wall = dist < 1e-3 && std::abs(Dot(hit->normal, n)) > 0.99f;
    return dist >= margin || on_wall;
  };
  for (int y = 0; y < o.height; ++y) {
    for (int x = 0; x < o.width; ++x) {
      std::optional<RayHit> hit;
      Vec3f d;
      // The centre and the four corners: jittered samples fall anywhere in the pixel.
      if (!unaffected(x + 0.5, y + 0.5, &hit, &d) || !unaffected(x, y, nullptr, nullptr) ||
          !unaffected(x + 1, y, nullptr, nullptr) || !unaffected(x, y + 1, nullptr, nullptr) ||
          !unaffected(x + 1, y + 1, nullptr, nullptr)) {
        continue;
      }
      const size_t i = size_t(y) * o.width + x;
      (*usable)[i] = true;
      // Solid angle of the pixel, pixel_size^2 cos^3(off-axis angle), times t^2 / cos(incidence).
      const Vec3d dd = CameraDirection(o, x + 0.5, y + 0.5);
      const double cos_axis = 1 / std::sqrt(dd.x * dd.x + dd.y * dd.y + dd.z * dd.z);
      const double cos_in = std::max(0.05, double(std::abs(Dot(hit->normal, d))));
      (*footprint)[i] = pixel_size * pixel_size * cos_axis * cos_axis * cos_axis * double(hit->t) *
                        hit->t / cos_in;
    }
  }
}

// Portal transparency on the generated buildings: two-rooms (two rooms joined by a door portal)
// against two-rooms-merged (the same triangles as one room), traced with the same settings and
// mapped, rendered from their identical "default" view, which looks from room 0 through the door
// into room 1.
TEST(Renderer, TwoRoomsRenderLikeTheMergedRoom) {
  TempDir dir;
  auto two = GeneratedBuilding(dir.Sub("two"), "two-rooms");
  auto one = GeneratedBuilding(dir.Sub("one"), "two-rooms-merged");
  TraceAndMap(*two, 100000);
  TraceAndMap(*one, 100000);
  RenderOptions o;
  ASSERT_OK(CameraFromView(*two, "default", &o.camera));
  CameraSpec merged_camera;
  ASSERT_OK(CameraFromView(*one, "default", &merged_camera));
  ASSERT_EQ(o.camera.room, merged_camera.room);
  ASSERT_TRUE(o.camera.eye == merged_camera.eye && o.camera.target == merged_camera.target);
  o.width = 160;
  o.height = 120;
  o.spp = 4;

  // Direct light only: the same up to float rounding (see PortalIsTransparentForDirectLight).
  o.indirect = false;
  Image direct_two, direct_one;
  RenderSummary s_two, s_one;
  ASSERT_OK(RenderImage(*two, o, &direct_two, &s_two));
  ASSERT_OK(RenderImage(*one, o, &direct_one, &s_one));
  EXPECT_GE(s_two.room_visits, 2u);
  EXPECT_GT(s_two.rays_through_portals, 0u);
  EXPECT_EQ(s_one.rays_through_portals, 0u);
  int differing = 0;
  for (size_t i = 0; i < direct_two.rgb.size(); ++i) {
    const float a = direct_two.rgb[i], b = direct_one.rgb[i];
    differing += std::abs(a - b) > 1e-3f * std::max(a, b) + 1e-6f;
  }
  EXPECT_LE(differing, 6) << "of " << direct_two.rgb.size() << " values";
  std::printf("direct light: %d of %zu values differ by more than 0.1%%\n", differing,
              direct_two.rgb.size());

  // Indirect only and everything: compared over blocks of 8 x 8 pixels away from the portal.
  o.direct = false;
  o.indirect = true;
  Image indirect_two, indirect_one, full_two, full_one;
  ASSERT_OK(RenderImage(*two, o, &indirect_two, nullptr));
  ASSERT_OK(RenderImage(*one, o, &indirect_one, nullptr));
  o.direct = true;
  ASSERT_OK(RenderImage(*two, o, &full_two, &s_two));
  ASSERT_OK(RenderImage(*one, o, &full_one, &s_one));
  EXPECT_EQ(RayRecords(*two), 0u);

  std::vector<bool> usable;
  std::vector<double> footprint;
  PixelsAwayFromPortal(*two, *one, o, 2 * o.max_radius, &usable, &footprint);
  // The tolerance. One radiance estimate sums the k nearest photons; their count in a disc of
  // area pi r^2 is Poisson, so one estimate has a relative standard error of about 1 / sqrt(k).
  // The two buildings' maps are traced with the same seed, but assume the worst, independent
  // photons: the difference of two estimates then has a relative standard deviation
  // sqrt(2) / sqrt(k). A block averages estimates whose discs overlap: only discs that are about
  // 2 r apart use disjoint photons, so a block whose footprint covers area A on the surfaces holds
  // about n = max(1, A / (pi r^2)) independent estimates (r <= max_radius, so using max_radius
  // undercounts them: conservative). Blocks must agree within 4 standard deviations of their
  // indirect part, sqrt(2) / sqrt(k n); their direct part agrees to float rounding (0.1% allowed).
  // Photons absorbed by the zero-thickness wall or split by it are excluded by the margin above.
  constexpr int kBlock = 8;
  int compared = 0, failed = 0;
  double worst = 0;
  double sum_two = 0, sum_one = 0, area = 0, sum_indirect = 0;
  for (int by = 0; by + kBlock <= o.height; by += kBlock) {
    for (int bx = 0; bx + kBlock <= o.width; bx += kBlock) {
      bool all_usable = true;
      double a = 0, b = 0, indirect = 0, direct = 0, block_area = 0;
      for (int y = by; y < by + kBlock; ++y) {
        for (int x = bx; x < bx + kBlock; ++x) {
          const size_t i = size_t(y) * o.width + x;
          all_usable &= bool(usable[i]);
          block_area += footprint[i];
          for (int k = 0; k < 3; ++k) {
            a += full_two.rgb[3 * i + k];
            b += full_one.rgb[3 * i + k];
            indirect += 0.5 * (indirect_two.rgb[3 * i + k] + indirect_one.rgb[3 * i + k]);
            direct += direct_one.rgb[3 * i + k];
          }
        }
      }
      if (!all_usable) continue;
      const double independent = std::max(1.0, block_area / (kPi * o.max_radius * o.max_radius));
      const double tolerance =
          4 * std::sqrt(2.0 / (o.k_nearest * independent)) * indirect + 1e-3 * direct + 1e-6;
      ++compared;
      worst = std::max(worst, std::abs(a - b) / tolerance);
      if (std::abs(a - b) > tolerance) {
        ++failed;
        ADD_FAILURE() << "block at " << bx << "," << by << ": " << a << " vs " << b
                      << " (tolerance " << tolerance << ", indirect " << indirect << ")";
      }
      sum_two += a;
      sum_one += b;
      sum_indirect += indirect;
      area += block_area;
    }
  }
  EXPECT_GT(compared, 40);
  EXPECT_EQ(failed, 0);
  // The mean over every compared block: the same bound with all their footprints together.
  const double independent = std::max(1.0, area / (kPi * o.max_radius * o.max_radius));
  EXPECT_NEAR(sum_two, sum_one,
              4 * std::sqrt(2.0 / (o.k_nearest * independent)) * sum_indirect + 1e-3 * sum_one);
  std::printf(
      "portal transparency: %d blocks compared, worst |difference| / tolerance %.3f, "
      "image means %.5g vs %.5g\n",
      compared, worst, sum_two, sum_one);
}

// The image strip around the doorway: pixels whose sample points (centre and corners) all land on
// the floor within max_radius (0.3 m) of the door's plane, where a disc can reach through it,
// across the door's width less max_radius on each side (nearer the door's jambs the merged room's
// estimate also takes photons through the zero-thickness wall beside the door, which no portal
// shows). Pixel by pixel, the two buildings agree within the noise of one estimate: its indirect
// part sums k photons, relative standard deviation 1/sqrt(k); the maps are traced with the same
// seed, so the two estimates share most photons and their difference is smaller than that
// (portal_seam_test.cc says why). Allowed: 4.5 sigma of the indirect part, plus 0.1% of the direct
// part (float rounding, as above). Without the neighbours' photons the strip is the seam the issue
// saw: many pixels fail.
TEST(Renderer, DoorwayStripHasNoSeam) {
  TempDir dir;
  auto two = GeneratedBuilding(dir.Sub("two"), "two-rooms");
  auto one = GeneratedBuilding(dir.Sub("one"), "two-rooms-merged");
  TraceAndMap(*two, 100000);
  TraceAndMap(*one, 100000);
  RenderOptions o;
  // Looking down at the threshold from room 0.
  o.camera.room = 0;
  o.camera.eye = {2.6, 2.0, 1.6};
  o.camera.target = {4.0, 2.0, 0.0};
  o.width = 96;
  o.height = 72;
  o.spp = 4;
  o.k_nearest = 400;  // sigma 5%: the seam (up to 50% at the threshold) stands out
  Room m;
  {
    ReadTransaction txn;
    ASSERT_OK(one->env().BeginRead(&txn));
    ASSERT_OK(ReadRoom(txn, one->tables(), 0, &m));
  }
  std::unique_ptr<RayDevice> device;
  ASSERT_OK(RayDevice::Create(&device));
  std::unique_ptr<RoomAccel> accel;
  ASSERT_OK(EmbreeRoomAccel::Build(*device, m, &accel));
  const Vec3f eye = (o.camera.eye - m.origin).ToFloat();
  auto in_strip = [&](double sx, double sy) {
    const Vec3d dd = CameraDirection(o, sx, sy);
    const double len = std::sqrt(dd.x * dd.x + dd.y * dd.y + dd.z * dd.z);
    const Vec3f d = Vec3d(dd.x / len, dd.y / len, dd.z / len).ToFloat();
    const std::optional<RayHit> hit = accel->Intersect(eye, d, 0, INFINITY);
    if (!hit) return false;
    const Vec3f p = eye + d * hit->t;
    return p.z < 1e-3f && std::abs(p.x - 4.0f) < o.max_radius && p.y > 1.5f + o.max_radius &&
           p.y < 2.5f - o.max_radius;
  };
  std::vector<bool> strip(size_t(o.width) * o.height, false);
  int strip_pixels = 0;
  for (int y = 0; y < o.height; ++y) {
    for (int x = 0; x < o.width; ++x) {
      if (in_strip(x + 0.5, y + 0.5) && in_strip(x, y) && in_strip(x + 1, y) &&
          in_strip(x, y + 1) && in_strip(x + 1, y + 1)) {
        strip[size_t(y) * o.width + x] = true;
        ++strip_pixels;
      }
    }
  }
  ASSERT_GT(strip_pixels, 100);
  o.indirect = false;
  Image direct;
  ASSERT_OK(RenderImage(*one, o, &direct, nullptr));
  o.indirect = true;
  Image merged, split, seam;
  ASSERT_OK(RenderImage(*one, o, &merged, nullptr));
  RenderSummary summary;
  ASSERT_OK(RenderImage(*two, o, &split, &summary));
  EXPECT_GT(summary.neighbour_queries, 0u);
  o.through_portals = false;
  ASSERT_OK(RenderImage(*two, o, &seam, nullptr));
  auto outside = [&](const Image& a, bool report) {
    int n = 0;
    for (size_t i = 0; i < strip.size(); ++i) {
      if (!strip[i]) continue;
      double ea = 0, eb = 0, lit = 0;
      for (int k = 0; k < 3; ++k) {
        ea += a.rgb[3 * i + k];
        eb += merged.rgb[3 * i + k];
        lit += direct.rgb[3 * i + k];
      }
      const double indirect = std::max(0.0, eb - lit);
      const double tolerance = 4.5 * indirect / std::sqrt(double(o.k_nearest)) + 1e-3 * lit + 1e-6;
      if (std::abs(ea - eb) > tolerance) {
        ++n;
        if (report) {
          ADD_FAILURE() << "pixel " << i % o.width << "," << i / o.width << ": " << ea << " vs "
                        << eb << " merged (tolerance " << tolerance << ")";
        }
      }
    }
    return n;
  };
  EXPECT_EQ(outside(split, true), 0) << "of " << strip_pixels << " strip pixels";
  const int seam_pixels = outside(seam, false);
  EXPECT_GT(seam_pixels, strip_pixels / 10) << "of " << strip_pixels;
  std::printf("doorway strip: %d pixels; without the neighbours' photons %d outside the noise\n",
              strip_pixels, seam_pixels);
}

// With photon maps too: 1 or 2 threads, whole batches or small ones, the same bits.
TEST(Renderer, FullImageDoesNotDependOnThreads) {
  TempDir dir;
  auto db = GeneratedBuilding(dir.Sub("two"), "two-rooms");
  TraceAndMap(*db, 20000);
  RenderOptions o;
  ASSERT_OK(CameraFromView(*db, "default", &o.camera));
  o.width = 64;
  o.height = 48;
  o.spp = 2;
  o.threads = 1;
  Image a, b;
  ASSERT_OK(RenderImage(*db, o, &a, nullptr));
  o.threads = 2;
  o.rays_per_batch = 1;
  ASSERT_OK(RenderImage(*db, o, &b, nullptr));
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  EXPECT_EQ(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)), 0);
}

TEST(Renderer, WritesPngThatLibpngReadsBack) {
  Image image;
  image.width = 37;
  image.height = 21;
  image.rgb.assign(3 * 37 * 21, 0.5f);
  for (int x = 0; x < 37; ++x) image.rgb[3 * x] = 4.0f;  // a red top row
  TempDir dir;
  const std::string path = dir.Sub("out.png");
  ASSERT_OK(WritePng(image, 0, path));

  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&png, path.c_str())) << png.message;
  EXPECT_EQ(png.width, 37u);
  EXPECT_EQ(png.height, 21u);
  png.format = PNG_FORMAT_RGB;
  std::vector<uint8_t> pixels(PNG_IMAGE_SIZE(png));
  ASSERT_TRUE(png_image_finish_read(&png, nullptr, pixels.data(), 0, nullptr)) << png.message;
  // Automatic exposure maps the log-average luminance (nearly all pixels 0.5) to about 0.18;
  // after Reinhard's curve and sRGB a grey pixel is mid-grey, the red row saturates red.
  const uint8_t* grey = &pixels[3 * (10 * 37 + 5)];
  EXPECT_EQ(grey[0], grey[1]);
  EXPECT_GT(grey[0], 90);
  EXPECT_LT(grey[0], 130);
  EXPECT_GT(pixels[0], 200);
  EXPECT_LT(pixels[1], grey[1]);

  EXPECT_EQ(WritePng(image, 1, dir.Sub("no/such/dir/out.png")).code(), StatusCode::kIOError);
  Image empty;
  EXPECT_EQ(WritePng(empty, 1, path).code(), StatusCode::kInvalidArgument);
}

TEST(Renderer, AutoExposureMapsLogAverageToKey) {
  Image image;
  image.width = 2;
  image.height = 2;
  image.rgb = {1, 1, 1, 4, 4, 4, 0, 0, 0, 16, 16, 16};  // black pixels are left out
  EXPECT_NEAR(AutoExposure(image), 0.18f / 4.0f, 1e-6f);
  Image black;
  black.width = black.height = 1;
  black.rgb = {0, 0, 0};
  EXPECT_EQ(AutoExposure(black), 1.0f);
}

}  // namespace
}  // namespace cellar
