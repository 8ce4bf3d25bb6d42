// The plan view and the orthographic camera (render/camera.h): the geometry of PlanCamera and
// CameraRay, then a real render of the box preset's plan view, whose centre pixel must show the
// floor point straight below the eye with its analytic radiance.
#include "render/camera.h"

#include <gtest/gtest.h>

#include <cmath>

#include "base/math.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

// A 6 x 4 x 3 m box room whose frame starts at (100, 200, 10): the plan view's eye is at the
// centre of its footprint, kPlanEyeBelowTop under its top, and looks straight down with +y up.
Room OffsetBoxRoom() {
  Room r;
  r.id = 3;
  r.name = "test";
  r.origin = {100, 200, 10};
  r.vertices = {{0, 0, 0}, {6, 0, 0}, {6, 4, 0}, {0, 4, 0},
                {0, 0, 3}, {6, 0, 3}, {6, 4, 3}, {0, 4, 3}};
  return r;
}

TEST(PlanCamera, LooksStraightDownFromUnderTheTopAtTheFootprintCentre) {
  const CameraSpec c = PlanCamera(3, {100, 200, 10}, {106, 204, 13}, 300, 100);
  EXPECT_EQ(c.room, 3u);
  EXPECT_DOUBLE_EQ(c.eye.x, 103);
  EXPECT_DOUBLE_EQ(c.eye.y, 202);
  EXPECT_DOUBLE_EQ(c.eye.z, 13 - kPlanEyeBelowTop);
  EXPECT_DOUBLE_EQ(c.target.x, c.eye.x);
  EXPECT_DOUBLE_EQ(c.target.y, c.eye.y);
  EXPECT_LT(c.target.z, c.eye.z);
  // A 3:1 image: the 6 m side needs 2 m of height, the 4 m side 4 m: the larger fits both.
  EXPECT_FLOAT_EQ(c.ortho_height, 4.0f);
  EXPECT_FLOAT_EQ(PlanCamera(3, {100, 200, 10}, {106, 204, 13}, 100, 100).ortho_height, 6.0f);
}

TEST(PlanCamera, ThePointStraightBelowIsTheImageCentreAndEdgesAreTheFootprint) {
  const Room room = OffsetBoxRoom();
  RenderOptions o;
  o.width = 60;
  o.height = 40;
  o.camera = PlanCamera(room.id, {100, 200, 10}, {106, 204, 13}, o.width, o.height);
  CameraFrame f;
  ASSERT_OK(MakeCameraFrame(o, room, &f));
  Vec3f origin, dir;
  CameraRay(f, 0, 0, &origin, &dir);  // the image's centre
  // Straight down from (3, 2) in the room's frame: the floor point below the eye.
  EXPECT_FLOAT_EQ(dir.x, 0);
  EXPECT_FLOAT_EQ(dir.y, 0);
  EXPECT_FLOAT_EQ(dir.z, -1);
  EXPECT_FLOAT_EQ(origin.x, 3);
  EXPECT_FLOAT_EQ(origin.y, 2);
  EXPECT_NEAR(origin.z, 3 - kPlanEyeBelowTop, 1e-6);
  // The image's corners: sx = +-aspect, sy = +-1 are the footprint's corners, north up, east
  // right. (Both sides fit exactly for a 3:2 image of a 6 x 4 m room.)
  CameraRay(f, f.aspect, 1, &origin, &dir);
  EXPECT_NEAR(origin.x, 6, 1e-5);
  EXPECT_NEAR(origin.y, 4, 1e-5);
  CameraRay(f, -f.aspect, -1, &origin, &dir);
  EXPECT_NEAR(origin.x, 0, 1e-5);
  EXPECT_NEAR(origin.y, 0, 1e-5);
  EXPECT_FLOAT_EQ(dir.z, -1);
}

TEST(Camera, PerspectiveRaysAllStartAtTheEye) {
  const Room room = OffsetBoxRoom();
  RenderOptions o;
  o.camera.room = 3;
  o.camera.eye = {101, 201, 11.5};
  o.camera.target = {105, 203, 11};
  CameraFrame f;
  ASSERT_OK(MakeCameraFrame(o, room, &f));
  EXPECT_EQ(f.ortho_half_height, 0.0f);
  Vec3f origin, dir;
  CameraRay(f, 0.7f, -0.3f, &origin, &dir);
  EXPECT_FLOAT_EQ(origin.x, 1);
  EXPECT_FLOAT_EQ(origin.y, 1);
  EXPECT_FLOAT_EQ(origin.z, 1.5f);
  EXPECT_NEAR(Length(dir), 1.0f, 1e-6f);
}

// The box preset, untraced, rendered from its plan view with direct light only: the centre pixel
// sees the floor point under the point light, whose radiance is albedo / pi * I / h^2 with
// I = power / (4 pi) and h the light's height. An odd-sized image puts a pixel's centre on it; the
// pixel spans 4 m / 33 on the floor, over which the radiance falls by 1.5 (r / h)^2 at most
// (r the pixel's half diagonal, 0.086 m): 0.5%, plus 0.1% for float arithmetic.
TEST(PlanCamera, BoxPlanViewCentrePixelShowsTheFloorUnderTheLight) {
  TempDir dir;
  auto db = GeneratedBuilding(dir.Sub("box"), "box");
  ASSERT_NE(db, nullptr);
  Room room;
  {
    ReadTransaction txn;
    ASSERT_OK(db->env().BeginRead(&txn));
    ASSERT_OK(ReadRoom(txn, db->tables(), 0, &room));
  }
  ASSERT_EQ(room.lights.size(), 1u);
  const Light& light = room.lights[0];
  ASSERT_EQ(light.kind, LightKind::kPoint);
  Bounds3f b;
  for (const Vec3f& v : room.vertices) b.Extend(v);
  // The light above the footprint's centre, as the preset places it.
  ASSERT_NEAR(light.position.x, 0.5f * (b.lo.x + b.hi.x), 1e-4f);
  ASSERT_NEAR(light.position.y, 0.5f * (b.lo.y + b.hi.y), 1e-4f);
  const float albedo = room.materials[room.triangle_material[0]].albedo.x;
  RenderOptions o;
  o.width = o.height = 33;
  o.spp = 16;
  o.indirect = false;
  o.preview = true;
  o.camera = PlanCamera(0, room.origin + Vec3d(b.lo), room.origin + Vec3d(b.hi), o.width, o.height);
  Image image;
  RenderSummary summary;
  ASSERT_OK(RenderImage(*db, o, &image, &summary));
  const double h = double(light.position.z - b.lo.z);
  const double expected = double(albedo) / kPi * (double(light.power.x) / (4 * kPi)) / (h * h);
  const size_t centre = 3 * (16 * 33 + 16);
  EXPECT_NEAR(image.rgb[centre], expected, expected * 0.006);
  // The view is symmetric about its centre, as the box is: mirrored pixels agree within the same
  // footprint spread.
  const size_t left = 3 * (16 * 33 + 4), right = 3 * (16 * 33 + 28);
  EXPECT_NEAR(image.rgb[left], image.rgb[right], image.rgb[left] * 0.02);
  EXPECT_LT(image.rgb[left], image.rgb[centre]);
}

}  // namespace
}  // namespace cellar
