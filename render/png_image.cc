#include "render/png_image.h"

#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>

namespace cellar {
namespace {

constexpr float kKey = 0.18f;

inline float Luminance(float r, float g, float b) {
  return 0.2126f * r + 0.7152f * g + 0.0722f * b;
}

inline float SrgbEncode(float c) {
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

// libpng reports errors through a longjmp; the message is kept for the Status.
struct PngErrorState {
  std::jmp_buf jump;
  char message[256] = "";
};

void OnPngError(png_structp png, png_const_charp msg) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof(state->message), "%s", msg ? msg : "unknown error");
  std::longjmp(state->jump, 1);
}

void OnPngWarning(png_structp, png_const_charp) {}

}  // namespace

float AutoExposure(const Image& image) {
  const size_t n = size_t(image.width) * size_t(image.height);
  double log_sum = 0;
  size_t lit = 0;
  for (size_t i = 0; i < n && 3 * i + 2 < image.rgb.size(); ++i) {
    const float y = Luminance(image.rgb[3 * i], image.rgb[3 * i + 1], image.rgb[3 * i + 2]);
    if (!(y > 0) || !std::isfinite(y)) continue;
    log_sum += std::log(double(y));
    ++lit;
  }
  if (lit == 0) return 1.0f;
  const double log_average = std::exp(log_sum / double(lit));
  return float(kKey / log_average);
}

void ToneMapToSrgb8(const Image& image, float exposure, std::vector<uint8_t>* rgb8) {
  if (!(exposure > 0)) exposure = AutoExposure(image);
  const size_t n = size_t(image.width) * size_t(image.height);
  rgb8->resize(3 * n);
  for (size_t i = 0; i < n; ++i) {
    float c[3];
    for (int k = 0; k < 3; ++k) {
      const float v = image.rgb[3 * i + k] * exposure;
      c[k] = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
    }
    const float scale = 1.0f / (1.0f + Luminance(c[0], c[1], c[2]));
    for (int k = 0; k < 3; ++k) {
      const float mapped = std::clamp(c[k] * scale, 0.0f, 1.0f);
      (*rgb8)[3 * i + k] = uint8_t(std::lround(SrgbEncode(mapped) * 255.0f));
    }
  }
}

Status WritePng(const Image& image, float exposure, const std::string& path) {
  if (image.width <= 0 || image.height <= 0) {
    return Status::InvalidArgument("cannot write " + path + ": empty image (" +
                                   std::to_string(image.width) + "x" +
                                   std::to_string(image.height) + ")");
  }
  if (image.rgb.size() != 3 * size_t(image.width) * size_t(image.height)) {
    return Status::InvalidArgument("cannot write " + path + ": image holds " +
                                   std::to_string(image.rgb.size()) + " floats for " +
                                   std::to_string(image.width) + "x" +
                                   std::to_string(image.height) + " pixels");
  }
  std::vector<uint8_t> rgb8;
  ToneMapToSrgb8(image, exposure, &rgb8);
  std::vector<png_bytep> rows(size_t(image.height));
  for (int y = 0; y < image.height; ++y) rows[y] = rgb8.data() + 3 * size_t(image.width) * y;

  FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) return Status::IOError(path + ": cannot open for writing: " + std::strerror(errno));

  PngErrorState state;
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, OnPngError, OnPngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, nullptr);
    std::fclose(file);
    return Status::IOError(path + ": png_create_write_struct failed");
  }
  // Nothing with a destructor may be created between setjmp and the last libpng call.
  if (setjmp(state.jump)) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    return Status::IOError(path + ": libpng: " + state.message);
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  // A full disk shows up at fflush/fclose, not in libpng.
  const bool flushed = std::fflush(file) == 0;
  const int saved_errno = errno;
  const bool closed = std::fclose(file) == 0;
  if (!flushed || !closed) {
    return Status::IOError(path +
                           ": write failed: " + std::strerror(flushed ? errno : saved_errno));
  }
  return Status::OK();
}

}  // namespace cellar
