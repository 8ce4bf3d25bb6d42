// OpenEXR output (render/exr_image.h): what is written reads back, through OpenEXR itself, as the
// renderer's linear values: bit for bit as floats, rounded to the nearest half as halves.
#include "render/exr_image.h"

#include <gtest/gtest.h>
#include <half.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

Image Ramp(int w, int h) {
  Image im;
  im.width = w;
  im.height = h;
  for (int i = 0; i < 3 * w * h; ++i)
    im.rgb.push_back(std::ldexp(float(i % 97) + 0.3f, i % 19 - 9));
  return im;
}

Status Write(const Image& im, ExrPixelType type, const std::string& path) {
  OutputFile out;
  CELLAR_RETURN_IF_ERROR(out.Open(path));
  CELLAR_RETURN_IF_ERROR(WriteExr(im, type, &out));
  return out.Commit();
}

TEST(ExrImage, FloatRoundTripIsBitExact) {
  TempDir dir;
  const Image im = Ramp(37, 11);
  ASSERT_OK(Write(im, ExrPixelType::kFloat, dir.Sub("a.exr")));
  Image back;
  ASSERT_OK(ReadExr(dir.Sub("a.exr"), &back));
  ASSERT_EQ(back.width, 37);
  ASSERT_EQ(back.height, 11);
  ASSERT_EQ(back.rgb.size(), im.rgb.size());
  EXPECT_EQ(std::memcmp(back.rgb.data(), im.rgb.data(), im.rgb.size() * sizeof(float)), 0);
}

TEST(ExrImage, HalfRoundTripIsTheNearestHalf) {
  TempDir dir;
  const Image im = Ramp(8, 5);
  ASSERT_OK(Write(im, ExrPixelType::kHalf, dir.Sub("h.exr")));
  Image back;
  ASSERT_OK(ReadExr(dir.Sub("h.exr"), &back));
  ASSERT_EQ(back.rgb.size(), im.rgb.size());
  for (size_t i = 0; i < im.rgb.size(); ++i) {
    EXPECT_EQ(back.rgb[i], float(half(im.rgb[i]))) << i;
    // Half keeps 11 significant bits: within 2^-11 relative for normal values.
    EXPECT_NEAR(back.rgb[i], im.rgb[i], std::fabs(im.rgb[i]) * std::ldexp(1.0, -11)) << i;
  }
}

// A real render, written and read back: the file holds the renderer's own linear radiance.
TEST(ExrImage, HoldsTheRenderersLinearValues) {
  TempDir dir;
  auto db = GeneratedBuilding(dir.Sub("box"), "box");
  ASSERT_NE(db, nullptr);
  RenderOptions o;
  o.camera.room = 0;
  o.camera.eye = {2, 0.5, 1.5};
  o.camera.target = {2.6, 4, 1.1};
  o.width = 24;
  o.height = 16;
  o.spp = 2;
  o.indirect = false;
  o.preview = true;
  Image image;
  RenderSummary summary;
  ASSERT_OK(RenderImage(*db, o, &image, &summary));
  ASSERT_OK(Write(image, ExrPixelType::kFloat, dir.Sub("r.exr")));
  Image back;
  ASSERT_OK(ReadExr(dir.Sub("r.exr"), &back));
  ASSERT_EQ(back.rgb.size(), image.rgb.size());
  EXPECT_EQ(std::memcmp(back.rgb.data(), image.rgb.data(), image.rgb.size() * sizeof(float)), 0);
  float largest = 0;
  for (float v : image.rgb) largest = std::max(largest, v);
  EXPECT_GT(largest, 0.0f);  // a lit image, not zeros
}

TEST(ExrImage, RefusesAMismatchedImageAndANonExrFile) {
  TempDir dir;
  Image im = Ramp(4, 4);
  im.rgb.pop_back();
  OutputFile out;
  ASSERT_OK(out.Open(dir.Sub("bad.exr")));
  EXPECT_EQ(WriteExr(im, ExrPixelType::kFloat, &out).code(), StatusCode::kInvalidArgument);
  std::ofstream(dir.Sub("not.exr")) << "not an image";
  Image back;
  const Status s = ReadExr(dir.Sub("not.exr"), &back);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not.exr"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace cellar
