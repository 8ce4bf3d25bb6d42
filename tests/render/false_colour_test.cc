// False colour (render/false_colour.h): known values land where the scale puts them, the legend's
// bar shows at each row the colour of the value it is labelled with, and the picture's pixels
// are the ramp's colours of their values.
#include "render/false_colour.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/support/status_matchers.h"

namespace cellar {
namespace {

std::array<uint8_t, 3> Pixel(const Rgb8Image& im, int x, int y) {
  const uint8_t* p = im.rgb.data() + 3 * (size_t(y) * size_t(im.width) + size_t(x));
  return {p[0], p[1], p[2]};
}

TEST(FalseColour, LinearAndLogPositionsOfKnownValues) {
  FalseColourScale lin{0, 1000, false};
  EXPECT_DOUBLE_EQ(ScalePosition(lin, 0), 0);
  EXPECT_DOUBLE_EQ(ScalePosition(lin, 250), 0.25);
  EXPECT_DOUBLE_EQ(ScalePosition(lin, 1000), 1);
  EXPECT_DOUBLE_EQ(ScalePosition(lin, 5000), 1);  // clamped
  EXPECT_DOUBLE_EQ(ScalePosition(lin, -3), 0);
  FalseColourScale log{1, 1000, true};
  EXPECT_NEAR(ScalePosition(log, 10), 1.0 / 3, 1e-12);
  EXPECT_NEAR(ScalePosition(log, std::sqrt(1000.0)), 0.5, 1e-12);  // the geometric middle
  EXPECT_DOUBLE_EQ(ScalePosition(log, 0), 0);
  EXPECT_TRUE(std::isnan(ScalePosition(log, std::nan(""))));
  for (double t : {0.0, 0.1, 0.5, 0.9, 1.0}) {
    EXPECT_NEAR(ScalePosition(log, ScaleValue(log, t)), t, 1e-12);
    EXPECT_NEAR(ScalePosition(lin, ScaleValue(lin, t)), t, 1e-12);
  }
}

TEST(FalseColour, RampEndsAndStopsAreExact) {
  EXPECT_EQ(RampColour(0), (std::array<uint8_t, 3>{0, 0, 110}));
  EXPECT_EQ(RampColour(1), (std::array<uint8_t, 3>{220, 20, 20}));
  EXPECT_EQ(RampColour(0.6), (std::array<uint8_t, 3>{60, 210, 40}));  // the fourth of six stops
  EXPECT_EQ(RampColour(-1), RampColour(0));
  EXPECT_EQ(RampColour(2), RampColour(1));
}

TEST(FalseColour, ParsesAndRefusesScales) {
  FalseColourScale s;
  ASSERT_OK(ParseFalseColourScale("10:500", &s));
  EXPECT_EQ(s.min, 10);
  EXPECT_EQ(s.max, 500);
  EXPECT_FALSE(ParseFalseColourScale("500:10", &s).ok());
  EXPECT_FALSE(ParseFalseColourScale("10", &s).ok());
  EXPECT_FALSE(ParseFalseColourScale("a:b", &s).ok());
  s.log = true;
  EXPECT_FALSE(ParseFalseColourScale("0:100", &s).ok());
}

TEST(FalseColour, AutoScaleRoundsOut) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  FalseColourScale lin = AutoFalseColourScale({3, 420, nan, 17}, false);
  EXPECT_EQ(lin.min, 0);
  EXPECT_EQ(lin.max, 500);
  FalseColourScale log = AutoFalseColourScale({3, 420, nan, 0, 17}, true);
  EXPECT_DOUBLE_EQ(log.min, 1);
  EXPECT_DOUBLE_EQ(log.max, 1000);
}

// A 10 x 4 picture of known lux drawn on a 0 to 1000 linear scale: every pixel has its value's
// ramp colour; a NaN pixel the no-data grey; every row of the legend's bar the colour of the
// value LegendValueAtRow gives it, the top row near the maximum and the bottom near the minimum.
TEST(FalseColour, PictureAndLegendMapValuesToTheSameColours) {
  const int w = 10, h = 4;
  std::vector<float> v(w * h);
  for (int i = 0; i < w * h; ++i) v[size_t(i)] = float(i) * 25.0f;  // 0 .. 975
  v[7] = std::numeric_limits<float>::quiet_NaN();
  const FalseColourScale scale{0, 1000, false};
  Rgb8Image im;
  DrawFalseColour(v, w, h, scale, PhotometricQuantity::kIlluminance, &im);
  const LegendLayout l = FalseColourLegendLayout(w, h);
  ASSERT_EQ(im.width, l.width);
  ASSERT_EQ(im.height, l.height);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float value = v[size_t(y * w + x)];
      const auto want = std::isnan(value) ? kNoDataColour : RampColour(value / 1000.0);
      EXPECT_EQ(Pixel(im, x, y), want) << x << " " << y;
    }
  }
  ASSERT_GT(l.y1 - l.y0, 100);
  for (int y = l.y0; y < l.y1; ++y) {
    const double value = LegendValueAtRow(l, scale, y);
    EXPECT_EQ(Pixel(im, (l.x0 + l.x1) / 2, y), RampColour(value / 1000.0)) << y;
  }
  // Half a row from each end of the bar.
  const double half_row = 1000.0 / double(l.y1 - l.y0) / 2;
  EXPECT_NEAR(LegendValueAtRow(l, scale, l.y0), 1000 - half_row, 1e-9);
  EXPECT_NEAR(LegendValueAtRow(l, scale, l.y1 - 1), half_row, 1e-9);
  // A value of 250 is shown a quarter of the way up the bar: the row there has its colour.
  const int quarter = l.y1 - 1 - int(std::floor(0.25 * double(l.y1 - l.y0)));
  EXPECT_LE(std::fabs(LegendValueAtRow(l, scale, quarter) - 250), 2 * half_row);
}

TEST(FalseColour, LuminanceIs683TimesRec709Y) {
  Image im;
  im.width = 2;
  im.height = 1;
  im.rgb = {1, 0, 0, 0.5f, 0.5f, 0.5f};
  const std::vector<float> y = LuminanceOf(im, false);
  EXPECT_FLOAT_EQ(y[0], 683.0f * 0.2126f);
  EXPECT_FLOAT_EQ(y[1], 683.0f * 0.5f);
  im.rgb = {0, 0, 0, 1, 1, 1};
  EXPECT_TRUE(std::isnan(LuminanceOf(im, true)[0]));
}

}  // namespace
}  // namespace cellar
