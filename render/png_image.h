// Tone mapping and PNG output of a rendered Image.
//
// The tone curve: each pixel's linear RGB is multiplied by the exposure, then scaled by
// 1 / (1 + Y), where Y is its luminance (Rec. 709 weights) after exposure: Reinhard's global
// operator applied to luminance, which keeps hue and maps any radiance below 1. Channels are then
// clamped to [0, 1] (a saturated colour can still exceed 1 in one channel), encoded with the sRGB
// transfer curve and rounded to 8 bits.
//
// Automatic exposure (exposure <= 0) follows Reinhard et al. 2002: the log-average luminance of
// the image's non-black pixels maps to 0.18 ("key" of a normally lit scene). Black pixels (rays
// that left the building) are left out so that a view through a window does not brighten the
// room; the log average keeps a few very bright pixels (a light panel) from darkening it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/output_file.h"
#include "engine/status.h"
#include "render/renderer.h"

namespace cellar {

// The exposure WritePng uses for exposure <= 0; 1 for an all-black image.
float AutoExposure(const Image& image);

// Tone maps `image` (see the file comment) into 8-bit sRGB, 3 bytes per pixel, top row first.
// exposure <= 0 selects AutoExposure.
void ToneMapToSrgb8(const Image& image, float exposure, std::vector<uint8_t>* rgb8);

// Tone maps and writes an 8-bit RGB PNG into `out`, open and not committed yet: the caller
// commits it (OutputFile::Commit), so a failure leaves the destination as it was. IOError naming
// out->path() when a write fails ("PATH: write failed: REASON"); InvalidArgument for an empty
// image or one whose rgb size does not match.
Status WritePng(const Image& image, float exposure, OutputFile* out);

// Writes `rgb8` (8-bit sRGB, 3 bytes a pixel, top row first: ToneMapToSrgb8's or a false-colour
// image's) as a PNG into `out`, open and not committed, with WritePng's errors.
Status WriteSrgb8Png(const std::vector<uint8_t>& rgb8, int width, int height, OutputFile* out);

// The same into the file at `path`, opened as an OutputFile and committed: the file is replaced
// only by a whole image. IOError naming `path` when it cannot be written (OutputFile::Open).
Status WritePng(const Image& image, float exposure, const std::string& path);

// The bytes WritePng allocates for a width x height image: the 8-bit image (3 bytes a pixel),
// a pointer per row, and libpng's rows and zlib's tables (about 1 MiB for the image widths the
// renderer takes).
uint64_t PngWriteMemoryBytes(int width, int height);

}  // namespace cellar
