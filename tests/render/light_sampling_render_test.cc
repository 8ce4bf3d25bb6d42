// The renderer's direct light with a few shadow rays per hit (render/light_sampler.h) converges to
// the image with one shadow ray to every light: in a room that sees 17 lights (16 points, one
// panel) and a box that shadows them, the two images of one camera agree within the noise of
// their difference, and the sampled one casts at most its rays per hit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "render/renderer.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

std::unique_ptr<BuildingDb> ManyLightsRoom(const std::string& dir) {
  test_building::RoomBuilder b(0, {0, 0, 0});
  const uint16_t grey = b.AddMaterial({0.5f, 0.5f, 0.5f});
  b.Box({0, 0, 0}, {8, 8, 3}, grey);
  b.Box({3, 3, 0}, {5, 5, 1.2f}, grey);  // a table-high block in the middle
  uint32_t id = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const float p = 10.0f + 15.0f * float((i * 4 + j) % 5);
      b.PointLight(id++, {1 + 2.0f * i, 1 + 2.0f * j, 2.7f}, {p, p * 0.9f, p * 0.8f});
    }
  }
  b.CeilingRectLight(id++, 5.5f, 0.5f, 2.99f, 1, 1, {80, 80, 80});
  std::unique_ptr<BuildingDb> db =
      test_building::WriteBuilding(dir, {b.room()});
  // A finished trace that stored no photon: the room is lit by its own lights only.
  EXPECT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return WriteTraceConfig(txn, db->tables(), TraceConfig()); }));
  return db;
}

TEST(LightSampling, FewShadowRaysPerHitConvergeToTheEveryLightImage) {
  TempDir dir;
  auto db = ManyLightsRoom(dir.Sub("b"));
  RenderOptions o;
  o.camera.room = 0;
  o.camera.eye = {0.5, 0.5, 1.8};
  o.camera.target = {6, 6, 0.3};
  o.camera.vertical_fov_degrees = 70;
  o.width = 48;
  o.height = 36;
  o.spp = 16;
  o.indirect = false;
  o.threads = 2;
  Image every, sampled;
  RenderSummary se, ss;
  o.shadow_rays_per_hit = 0;
  ASSERT_OK(RenderImage(*db, o, &every, &se));
  o.shadow_rays_per_hit = 2;
  ASSERT_OK(RenderImage(*db, o, &sampled, &ss));
  // Same seed, so the same camera rays and hits: a pixel's difference is the light sampling's
  // noise alone (and the panel's area samples), zero-mean if the sampled estimate is unbiased.
  // Pixels are independent, so the mean difference over P pixels has standard error sd / sqrt(P):
  // within 4 of them with probability 0.99994.
  const size_t pixels = size_t(o.width) * size_t(o.height);
  double sum = 0, sum2 = 0, level = 0;
  for (size_t p = 0; p < pixels; ++p) {
    double e = 0, s = 0;
    for (int c = 0; c < 3; ++c) e += every.rgb[3 * p + c], s += sampled.rgb[3 * p + c];
    sum += s - e;
    sum2 += (s - e) * (s - e);
    level += e;
  }
  const double mean = sum / double(pixels), sd = std::sqrt(sum2 / double(pixels) - mean * mean);
  const double tolerance = 4 * sd / std::sqrt(double(pixels));
  const double per_hit_every = double(se.shadow_rays) / double(se.camera_rays);
  const double per_hit_sampled = double(ss.shadow_rays) / double(ss.camera_rays);
  std::printf("mean pixel %.4f; sampled - every light: %.5f (tolerance %.5f, pixel sd %.4f); "
              "shadow rays per camera ray %.2f against %.2f\n",
              level / double(pixels), mean, tolerance, sd, per_hit_sampled, per_hit_every);
  EXPECT_GT(level, 0);
  EXPECT_NEAR(mean, 0, tolerance);
  EXPECT_LE(per_hit_sampled, 2.0);
  EXPECT_GT(per_hit_every, 8.0);
}

}  // namespace
}  // namespace cellar
