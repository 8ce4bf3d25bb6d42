// A photon impact (PhotonImpact, 24 bytes: Jensen's compact photon plus what the renderer needs)
// and the packing of its fields: power in RGBE, the incoming direction in two bytes, the surface
// normal in two octahedral 16-bit coordinates, the kd byte and its caustic flag; and the numbers
// of the layouts an impact block stores impacts in (schema/impact_layouts.h). Positions are
// room-local. PhotonImpact is stored as arrays and read in place; the static_assert pins it.
#pragma once

#include <cstdint>

#include "schema/vec.h"

namespace cellar {

struct PhotonImpact {
  float position[3];
  uint8_t power[4];   // RGBE (shared exponent), watts
  uint8_t theta;      // incoming direction, polar angle: theta * 256 / pi
  uint8_t phi;        // azimuth: (phi + pi) * 256 / (2 pi)
  uint8_t kd_axis;    // split axis of this node in a photon map (0, 1, 2), 3 for a leaf
  uint8_t bounce;     // reflections before this impact: 0 = straight from the light (saturates)
  int16_t normal[2];  // surface normal, octahedral, signed 16-bit
};
static_assert(sizeof(PhotonImpact) == 24 && alignof(PhotonImpact) == 4);

// PhotonImpact::normal of an impact stored without a normal (the jensen20 layout): both
// components. EncodeOctahedral never produces it (it clamps to +-32767).
inline constexpr int16_t kNoNormal = INT16_MIN;
inline bool HasNormal(const PhotonImpact& p) { return p.normal[0] != kNoNormal; }

// The on-disk layouts of impact blocks (schema/impact_layouts.h). The numbers are stored in
// TraceConfig: never reuse one.
enum class ImpactLayout : uint8_t {
  kCellar24 = 0,     // PhotonImpact as is
  kJensen20 = 1,     // no normal
  kQuantized16 = 2,  // 16-bit positions over the block's bounds, 8-bit octahedral normal
};
inline constexpr uint8_t kImpactLayoutCount = 3;

// RGBE after Ward: three 8-bit mantissas sharing one exponent. Rounds to nearest, so the relative
// error of the largest component is below 2^-8 (half a unit of a mantissa that can be as small as
// 128); every other component is off by at most 2^-8 times the largest.
void EncodeRgbe(Vec3f rgb, uint8_t out[4]);
Vec3f DecodeRgbe(const uint8_t in[4]);

// Incoming direction quantized to (theta, phi) bytes, and back.
void EncodeDirection(Vec3f dir, uint8_t* theta, uint8_t* phi);
Vec3f DecodeDirection(uint8_t theta, uint8_t phi);

// Unit normal in two signed 16-bit octahedral coordinates (Cigolle et al. 2014), and back.
void EncodeOctahedral(Vec3f n, int16_t out[2]);
Vec3f DecodeOctahedral(const int16_t in[2]);

inline constexpr uint8_t kKdLeaf = 3;
// In an impact block (never in a photon map) the kd byte is kKdLeaf, with this bit set when the
// impact is a caustic photon: its path went from the light through one or more mirror reflections
// and nothing else to this diffuse surface. `cellar maps` puts those photons into the room's
// caustic map and the others into its global map; the kd-tree build overwrites the byte.
inline constexpr uint8_t kImpactCausticFlag = 0x80;

}  // namespace cellar
