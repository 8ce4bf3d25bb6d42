#include "render/false_colour.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "render/irradiance.h"

namespace cellar {
namespace {

// The ramp's stops: evenly spaced in t, linearly interpolated between.
constexpr std::array<std::array<uint8_t, 3>, 6> kRamp = {{{{0, 0, 110}},
                                                          {{0, 70, 255}},
                                                          {{0, 210, 230}},
                                                          {{60, 210, 40}},
                                                          {{250, 210, 0}},
                                                          {{220, 20, 20}}}};

// The legend's size in pixels: its strip, the bar within it, and the label font's scale.
constexpr int kLegendWidth = 110;
constexpr int kMinHeight = 180;
constexpr int kMargin = 24;  // above and below the bar
constexpr int kBarLeft = 8;  // from the strip's left edge
constexpr int kBarWidth = 18;
constexpr int kFontScale = 2;
constexpr int kLabels = 6;

// A 3 x 5 pixel font: five rows of three bits each (bit 2 the left column).
struct Glyph {
  char c;
  uint8_t rows[5];
};
constexpr Glyph kFont[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'.', {0, 0, 0, 0, 2}}, {'-', {0, 0, 7, 0, 0}},
    {'+', {0, 2, 7, 2, 0}}, {'e', {0, 7, 7, 4, 7}}, {'c', {0, 7, 4, 4, 7}}, {'d', {1, 7, 5, 5, 7}},
    {'/', {1, 1, 2, 4, 4}}, {'m', {0, 7, 7, 5, 5}}, {'l', {6, 2, 2, 2, 7}}, {'u', {0, 5, 5, 5, 7}},
    {'x', {0, 5, 2, 5, 5}}, {'g', {0, 7, 5, 7, 3}}, {' ', {0, 0, 0, 0, 0}},
};

void Put(Rgb8Image* img, int x, int y, std::array<uint8_t, 3> c) {
  if (x < 0 || y < 0 || x >= img->width || y >= img->height) return;
  uint8_t* p = img->rgb.data() + 3 * (size_t(y) * size_t(img->width) + size_t(x));
  p[0] = c[0];
  p[1] = c[1];
  p[2] = c[2];
}

// Draws `text` with its top-left corner at (x, y); characters the font lacks are skipped.
void DrawText(Rgb8Image* img, int x, int y, const std::string& text) {
  constexpr std::array<uint8_t, 3> kInk = {0, 0, 0};
  for (char ch : text) {
    for (const Glyph& g : kFont) {
      if (g.c != ch) continue;
      for (int row = 0; row < 5; ++row) {
        for (int col = 0; col < 3; ++col) {
          if (!(g.rows[row] & (4 >> col))) continue;
          for (int dy = 0; dy < kFontScale; ++dy) {
            for (int dx = 0; dx < kFontScale; ++dx) {
              Put(img, x + col * kFontScale + dx, y + row * kFontScale + dy, kInk);
            }
          }
        }
      }
    }
    x += 4 * kFontScale;
  }
}

// 1, 2 or 5 times a power of ten, the smallest at least v (v > 0).
double NiceCeil(double v) {
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= v * (1 - 1e-12)) return m * p;
  }
  return 10 * p;
}

bool ParseNumber(const std::string& w, double* v) {
  if (w.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(w.c_str(), &end);
  return end == w.c_str() + w.size() && std::isfinite(*v) && errno != ERANGE;
}

}  // namespace

const char* PhotometricQuantityName(PhotometricQuantity q) {
  return q == PhotometricQuantity::kLuminance ? "luminance" : "illuminance";
}

const char* PhotometricUnit(PhotometricQuantity q) {
  return q == PhotometricQuantity::kLuminance ? "cd/m2" : "lux";
}

Status ParseFalseColourScale(const std::string& text, FalseColourScale* scale) {
  const size_t colon = text.find(':');
  double lo = 0, hi = 0;
  if (colon == std::string::npos || !ParseNumber(text.substr(0, colon), &lo) ||
      !ParseNumber(text.substr(colon + 1), &hi)) {
    return Status::InvalidArgument("--scale " + text + ": expected MIN:MAX, two numbers");
  }
  if (!(lo < hi)) return Status::InvalidArgument("--scale " + text + ": MIN must be below MAX");
  if (scale->log && !(lo > 0)) {
    return Status::InvalidArgument("--scale " + text + ": a log scale needs MIN > 0");
  }
  scale->min = lo;
  scale->max = hi;
  return Status::OK();
}

FalseColourScale AutoFalseColourScale(const std::vector<float>& values, bool log) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (float v : values) {
    if (!std::isfinite(v) || (log && !(v > 0))) continue;
    lo = std::min(lo, double(v));
    hi = std::max(hi, double(v));
  }
  FalseColourScale s;
  s.log = log;
  if (!log) {
    s.min = 0;
    s.max = hi > 0 ? NiceCeil(hi) : 1;
    return s;
  }
  if (!(hi > 0)) {
    s.min = 1;
    s.max = 10;
    return s;
  }
  const double dlo = std::floor(std::log10(lo)), dhi = std::ceil(std::log10(hi));
  s.min = std::pow(10.0, dlo);
  s.max = std::pow(10.0, std::max(dhi, dlo + 1));
  return s;
}

double ScalePosition(const FalseColourScale& s, double v) {
  if (std::isnan(v)) return v;
  double t;
  if (s.log) {
    t = v > 0 ? (std::log(v) - std::log(s.min)) / (std::log(s.max) - std::log(s.min)) : 0.0;
  } else {
    t = (v - s.min) / (s.max - s.min);
  }
  return std::clamp(t, 0.0, 1.0);
}

double ScaleValue(const FalseColourScale& s, double t) {
  if (s.log) return std::exp(std::log(s.min) + t * (std::log(s.max) - std::log(s.min)));
  return s.min + t * (s.max - s.min);
}

std::array<uint8_t, 3> RampColour(double t) {
  if (!(t > 0)) return kRamp.front();
  if (t >= 1) return kRamp.back();
  const double x = t * double(kRamp.size() - 1);
  const size_t i = size_t(x);
  const double f = x - double(i);
  std::array<uint8_t, 3> c;
  for (int k = 0; k < 3; ++k) {
    c[k] = uint8_t(std::lround(double(kRamp[i][k]) * (1 - f) + double(kRamp[i + 1][k]) * f));
  }
  return c;
}

LegendLayout FalseColourLegendLayout(int picture_width, int picture_height) {
  LegendLayout l;
  l.width = picture_width + kLegendWidth;
  l.height = std::max(picture_height, kMinHeight);
  l.x0 = picture_width + kBarLeft;
  l.x1 = l.x0 + kBarWidth;
  l.y0 = kMargin;
  l.y1 = l.height - kMargin;
  return l;
}

double LegendValueAtRow(const LegendLayout& l, const FalseColourScale& s, int y) {
  const double t = 1.0 - (double(y - l.y0) + 0.5) / double(l.y1 - l.y0);
  return ScaleValue(s, t);
}

void DrawFalseColour(const std::vector<float>& values, int w, int h, const FalseColourScale& scale,
                     PhotometricQuantity quantity, Rgb8Image* out) {
  const LegendLayout l = FalseColourLegendLayout(w, h);
  out->width = l.width;
  out->height = l.height;
  out->rgb.assign(3 * size_t(l.width) * size_t(l.height), 255);  // white background
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float v = values[size_t(y) * size_t(w) + size_t(x)];
      if (v == -std::numeric_limits<float>::infinity()) continue;  // outside: the background
      Put(out, x, y, std::isnan(v) ? kNoDataColour : RampColour(ScalePosition(scale, v)));
    }
  }
  for (int y = l.y0; y < l.y1; ++y) {
    const std::array<uint8_t, 3> c =
        RampColour(ScalePosition(scale, LegendValueAtRow(l, scale, y)));
    for (int x = l.x0; x < l.x1; ++x) Put(out, x, y, c);
  }
  DrawText(out, l.x0, l.y0 - 7 * kFontScale, PhotometricUnit(quantity));
  for (int i = 0; i < kLabels; ++i) {
    const double t = double(i) / double(kLabels - 1);
    const int y = l.y1 - 1 - int(std::lround(t * double(l.y1 - l.y0 - 1)));
    for (int x = l.x1; x < l.x1 + 4; ++x) Put(out, x, y, {0, 0, 0});  // the tick
    char label[32];
    std::snprintf(label, sizeof label, "%.3g", ScaleValue(scale, t));
    DrawText(out, l.x1 + 6, y - 2 * kFontScale, label);
  }
}

std::vector<float> LuminanceOf(const Image& image, bool black_is_no_data) {
  const size_t n = size_t(image.width) * size_t(image.height);
  std::vector<float> lum(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec3f c{image.rgb[3 * i], image.rgb[3 * i + 1], image.rgb[3 * i + 2]};
    const float y = kLuminousEfficacy * Dot(kLuminousWeights, c);
    lum[i] = (black_is_no_data && !(y > 0)) ? std::numeric_limits<float>::quiet_NaN() : y;
  }
  return lum;
}

}  // namespace cellar
