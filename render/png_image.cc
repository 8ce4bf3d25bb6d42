#include "render/png_image.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>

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

Status WritePng(const Image& image, float exposure, OutputFile* out) {
  const std::string& path = out->path();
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
  return WriteSrgb8Png(rgb8, image.width, image.height, out);
}

Status WriteSrgb8Png(const std::vector<uint8_t>& rgb8, int width, int height, OutputFile* out) {
  const std::string& path = out->path();
  if (width <= 0 || height <= 0 || rgb8.size() != 3 * size_t(width) * size_t(height)) {
    return Status::InvalidArgument("cannot write " + path + ": " + std::to_string(rgb8.size()) +
                                   " bytes for a " + std::to_string(width) + "x" +
                                   std::to_string(height) + " image");
  }
  if (out->stream() == nullptr) return Status::IOError(path + ": not open for writing");
  std::vector<png_bytep> rows(static_cast<size_t>(height));
  for (int y = 0; y < height; ++y) {
    rows[y] = const_cast<uint8_t*>(rgb8.data()) + 3 * size_t(width) * y;
  }

  PngErrorState state;
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, OnPngError, OnPngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, nullptr);
    return Status::IOError(path + ": png_create_write_struct failed");
  }
  // Nothing with a destructor may be created between setjmp and the last libpng call.
  if (setjmp(state.jump)) {
    png_destroy_write_struct(&png, &info);
    // A failed write ("Write Error" to libpng) is named by the file, with its errno.
    Status written = out->Finish();
    if (!written.ok()) return written;
    return Status::IOError(path + ": libpng: " + state.message);
  }
  png_init_io(png, out->stream());
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  // A full disk shows up when the buffer is flushed, not in libpng.
  return out->Finish();
}

Status WritePng(const Image& image, float exposure, const std::string& path) {
  OutputFile out;
  CELLAR_RETURN_IF_ERROR(out.Open(path));
  CELLAR_RETURN_IF_ERROR(WritePng(image, exposure, &out));
  return out.Commit();
}

uint64_t PngWriteMemoryBytes(int width, int height) {
  const uint64_t row_bytes = 3 * uint64_t(std::max(width, 0)) + 1;  // a filter byte per row
  const uint64_t rows = uint64_t(std::max(height, 0));
  // libpng keeps the row being written, the previous one and those of the filters it tries;
  // zlib's deflate state at the default level is about 256 KiB.
  return (row_bytes - 1) * rows + sizeof(png_bytep) * rows + 5 * row_bytes + (uint64_t(1) << 20);
}

}  // namespace cellar
