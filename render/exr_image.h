// OpenEXR output of a rendered Image: linear and scene-referred, the renderer's own values.
//
// The file holds the Image's linear RGB radiance (W / m^2 / sr, render/renderer.h) unchanged: no
// exposure, no tone curve, no clamp. Channels R, G, B, as 32-bit floats (bit-exact) or halves
// (16-bit, 11 significant bits, largest finite value 65504; a larger radiance becomes +inf);
// ZIP compression (lossless), scanlines top row first, chromaticities Rec. 709 (the renderer's
// RGB primaries) and the standard whiteLuminance attribute set to 683: luminance in cd/m^2 is
// 683 * (0.2126 R + 0.7152 G + 0.0722 B), the conversion `cellar probe` uses for lux.
//
// The file is encoded in memory (OpenEXR seeks back to write its offset table, an OutputFile's
// stream only appends) and then written to the OutputFile: the caller commits it, so a failure
// leaves the destination as it was.
#pragma once

#include <cstdint>
#include <string>

#include "engine/output_file.h"
#include "engine/status.h"
#include "render/renderer.h"

namespace cellar {

enum class ExrPixelType : uint8_t { kFloat, kHalf };
const char* ExrPixelTypeName(ExrPixelType t);  // "float", "half"

// Writes `image` into `out` (open, not committed). InvalidArgument for an empty image or one whose
// rgb size does not match; IOError naming out->path() when OpenEXR or a write fails.
Status WriteExr(const Image& image, ExrPixelType type, OutputFile* out);

// Reads an RGB OpenEXR file (any pixel type; a missing channel reads as 0) into *image as floats.
// IOError "PATH: REASON" when the file cannot be read or is not OpenEXR.
Status ReadExr(const std::string& path, Image* image);

// The bytes WriteExr allocates for a width x height image: the channels' pixels in the file's
// type and the encoded file, at most as large again (ZIP never grows a block by more than a few
// bytes), and OpenEXR's line buffers.
uint64_t ExrWriteMemoryBytes(int width, int height, ExrPixelType type);

}  // namespace cellar
