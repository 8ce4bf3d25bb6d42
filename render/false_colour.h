// False-colour images of a photometric quantity (luminance in cd/m^2, illuminance in lux), with
// the legend drawn into the image: `cellar render --false-colour` and the floor plans of
// `cellar report --plan-dir`.
//
// A value maps to a position t in [0, 1] on its scale, linear ((v - min) / (max - min)) or
// logarithmic ((log v - log min) / (log max - log min)), clamped at both ends; t picks the colour
// on a fixed ramp, dark blue (0) through cyan, green and yellow to red (1). A value that is not a
// number (NaN) is "no data" (a point that was not probed, a ray that left the building) and
// drawn grey. The legend is a strip added to the right of the picture: a bar of the ramp, the
// scale's maximum at its top, labelled at six evenly spaced positions (values printed with three
// significant digits), the unit above it; the labels use a built-in 3 x 5 pixel font drawn twice
// as large.
//
// Photometric conversion (the one `cellar probe` uses for lux): the renderer's RGB values are
// radiometric (W/m^2/sr, W/m^2); luminance = 683 lm/W * (0.2126 R + 0.7152 G + 0.0722 B), the
// Rec. 709 Y weights (kLuminousWeights).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/status.h"
#include "render/renderer.h"

namespace cellar {

enum class PhotometricQuantity : uint8_t { kLuminance, kIlluminance };
const char* PhotometricQuantityName(PhotometricQuantity q);  // "luminance", "illuminance"
const char* PhotometricUnit(PhotometricQuantity q);          // "cd/m2", "lux"

struct FalseColourScale {
  double min = 0, max = 1;  // max > min; both > 0 when log
  bool log = false;
};

// "MIN:MAX" into scale->min and max (scale->log kept). InvalidArgument "--scale ...: REASON" for
// words that are not finite numbers, MIN >= MAX, or MIN <= 0 on a log scale.
Status ParseFalseColourScale(const std::string& text, FalseColourScale* scale);

// A scale covering `values` (NaN, infinities and, when log, values <= 0 left out): linear from 0 to
// the largest value rounded up to 1, 2 or 5 times a power of ten; log from the smallest to the
// largest rounded out to whole decades (at least one decade). A scale with no value to cover
// is [0, 1] or [1, 10].
FalseColourScale AutoFalseColourScale(const std::vector<float>& values, bool log);

// The position of `value` on the scale, in [0, 1]; NaN for a NaN value.
double ScalePosition(const FalseColourScale& scale, double value);
// The value at position t in [0, 1] (the inverse of ScalePosition inside the scale).
double ScaleValue(const FalseColourScale& scale, double t);

// The ramp's colour at t in [0, 1] (clamped), 8-bit sRGB.
std::array<uint8_t, 3> RampColour(double t);
inline constexpr std::array<uint8_t, 3> kNoDataColour = {128, 128, 128};

// An 8-bit sRGB image, 3 bytes a pixel, top row first.
struct Rgb8Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
};

// Where DrawFalseColour puts the legend's bar in an image whose picture is picture_width x
// picture_height: the bar's columns [x0, x1) and rows [y0, y1); row y0 is the scale's maximum.
struct LegendLayout {
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  int width = 0, height = 0;  // the whole image's
};
LegendLayout FalseColourLegendLayout(int picture_width, int picture_height);
// The value the legend's bar shows at row y of its image (the centre of the row).
double LegendValueAtRow(const LegendLayout& layout, const FalseColourScale& scale, int y);

// Draws `values` (picture_width x picture_height, row-major, top row first, NaN for no data,
// -infinity for outside what is drawn: the white background) in false colour with the legend at its
// right (the file comment). REQUIRES: values.size() == picture_width * picture_height, both at
// least 1.
void DrawFalseColour(const std::vector<float>& values, int picture_width, int picture_height,
                     const FalseColourScale& scale, PhotometricQuantity quantity, Rgb8Image* out);

// Per-pixel luminance in cd/m^2 of a rendered image (683 * Rec. 709 Y of its radiance); NaN where
// the pixel is black (no light reached: nothing was seen, or a ray left the building) only when
// black_is_no_data.
std::vector<float> LuminanceOf(const Image& image, bool black_is_no_data);

}  // namespace cellar
