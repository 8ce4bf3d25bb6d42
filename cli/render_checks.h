// What `cellar render` checks before it renders, so that a render that could not finish or could
// not be saved is refused in a moment rather than after minutes or hours: the image file can be
// written (OpenRenderOutput), and the render fits in the memory the process can still have
// (CheckRenderMemory).
#pragma once

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <string>

#include "cli/format.h"
#include "engine/output_file.h"
#include "engine/process_memory.h"
#include "engine/status.h"
#include "render/exr_image.h"
#include "render/png_image.h"
#include "render/renderer.h"

namespace cellar {

enum class ImageFormat : uint8_t { kPng, kExr };

// The image format `path` (--out) names by its extension, in any case: ".png" or ".exr".
// InvalidArgument "--out PATH: unknown image type; give a .png (tone mapped, 8-bit sRGB) or .exr
// (linear radiance) file" otherwise.
inline Status ImageFormatOf(const std::string& path, ImageFormat* format) {
  std::string extension = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (extension == ".png") {
    *format = ImageFormat::kPng;
  } else if (extension == ".exr") {
    *format = ImageFormat::kExr;
  } else {
    return Status::InvalidArgument("--out " + path +
                                   ": unknown image type; give a .png (tone mapped, 8-bit sRGB) "
                                   "or .exr (linear radiance) file");
  }
  return Status::OK();
}

// Opens `path` (--out) for the image: OutputFile::Open's IOError, "--out PATH: REASON", when it
// cannot be written.
inline Status OpenRenderOutput(const std::string& path, OutputFile* out) {
  Status s = out->Open(path);
  return s.ok() ? s : Status::IOError("--out " + s.message());
}

// InvalidArgument "a WxH image at S samples per pixel needs about N of memory; M are available
// (LIMIT)" when the render's memory and the image encoding's, `encoding_bytes`
// (RenderMemoryBytes and PngWriteMemoryBytes or ExrWriteMemoryBytes, counted as if held at once:
// the encoding may reuse the freed per-pixel sums) exceed ReadMemoryHeadroom.
inline Status CheckRenderMemory(const RenderOptions& options, uint64_t largest_room_triangles,
                                uint64_t encoding_bytes) {
  const uint64_t needed = RenderMemoryBytes(options, largest_room_triangles) + encoding_bytes;
  const MemoryHeadroom headroom = ReadMemoryHeadroom();
  if (needed <= headroom.bytes) return Status::OK();
  return Status::InvalidArgument(
      "a " + std::to_string(options.width) + "x" + std::to_string(options.height) + " image at " +
      std::to_string(options.spp) + (options.spp == 1 ? " sample" : " samples") +
      " per pixel needs about " + Bytes(needed) + " of memory; " + Bytes(headroom.bytes) +
      " are available (" + headroom.limited_by + ")");
}

}  // namespace cellar
