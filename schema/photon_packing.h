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
  kRoom16 = 3,       // 20-bit positions over the room's bounds, packed like a PhotonNode
};
inline constexpr uint8_t kImpactLayoutCount = 4;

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

// --- Photon map nodes ----------------------------------------------------------------------------
//
// A photon map stores each photon as a PhotonNode: 16 bytes, fixed-size and 4-byte aligned, so the
// kd-tree is read in place from the memory map. Positions are 20-bit unsigned integers over the
// map's PhotonFrame (its photons' bounds, stored in the map record's header); the other fields
// keep what queries and estimates read:
//
//   bits[0..1]  a 64-bit word (bits[0] low): x in bits 0-19, y in 20-39, z in 40-59, the kd split
//               axis in 60-61 (kKdLeaf for a leaf), the bounce count in 62-63 (saturating at 3:
//               estimates only ask for bounce 0 or >= 1)
//   power[4]    RGBE, as in PhotonImpact (lossless)
//   theta, phi  the incoming direction bytes, as in PhotonImpact (lossless)
//   normal[2]   the surface normal, octahedral in 2 x i8 (+-127, rounded from PhotonImpact's
//               2 x i16; error below 0.0168 rad); kNoNormal8 in both when the impact had none
//
// Position error: at most half a step (extent / 1,048,575 per axis) plus the float rounding of
// lo + q * step: 5 um in a 10 m room, 75 um along the 157 m tower corridor.
inline constexpr int kNodeCoordBits = 20;
inline constexpr uint32_t kNodeCoordMax = (uint32_t(1) << kNodeCoordBits) - 1;
inline constexpr uint8_t kNodeMaxBounce = 3;
inline constexpr int8_t kNoNormal8 = INT8_MIN;

struct PhotonNode {
  uint32_t bits[2];
  uint8_t power[4];  // RGBE (shared exponent), watts
  uint8_t theta, phi;
  int8_t normal[2];

  uint64_t word() const { return uint64_t(bits[0]) | (uint64_t(bits[1]) << 32); }
  // The quantized coordinate on axis a (0, 1, 2).
  uint32_t q(int a) const { return uint32_t(word() >> (kNodeCoordBits * a)) & kNodeCoordMax; }
  uint8_t kd_axis() const { return uint8_t((bits[1] >> 28) & 3); }
  uint8_t bounce() const { return uint8_t(bits[1] >> 30); }
  void set_kd_axis(uint8_t axis) {
    bits[1] = (bits[1] & ~(uint32_t(3) << 28)) | (uint32_t(axis & 3) << 28);
  }
};
static_assert(sizeof(PhotonNode) == 16 && alignof(PhotonNode) == 4);

// The frame of a map's quantized positions: coordinate a of q is lo[a] + float(q) * step[a],
// always computed by NodeCoord (one expression, so every reader gets the same float; the decode is
// non-decreasing in q, which keeps the kd-tree's order valid on the decoded positions).
struct PhotonFrame {
  float lo[3] = {0, 0, 0};
  float step[3] = {0, 0,
                   0};  // about (hi - lo) / kNodeCoordMax; 0 when the photons share the coordinate
};
static_assert(sizeof(PhotonFrame) == 24);

inline float NodeCoord(const PhotonFrame& f, int a, uint32_t q) {
  return f.lo[a] + float(q) * f.step[a];
}
inline Vec3f NodePosition(const PhotonFrame& f, const PhotonNode& n) {
  return {NodeCoord(f, 0, n.q(0)), NodeCoord(f, 1, n.q(1)), NodeCoord(f, 2, n.q(2))};
}
inline bool NodeHasNormal(const PhotonNode& n) { return n.normal[0] != kNoNormal8; }

// The frame over bounds lo..hi (each lo <= hi, finite): lo, and per axis the smallest step whose
// top NodeCoord(f, a, kNodeCoordMax) is >= hi (so FrameOverBounds(lo, top) gives the same frame).
PhotonFrame FrameOverBounds(const float lo[3], const float hi[3]);
// Whether every number of the frame is finite and every step >= 0: readers refuse others.
bool FrameIsValid(const PhotonFrame& f);

// PhotonImpact -> PhotonNode in frame f (positions rounded to the nearest step, clamped to the
// frame; the kd axis set to kKdLeaf). REQUIRES: finite position.
PhotonNode EncodeNode(const PhotonFrame& f, const PhotonImpact& p);
// The same encoding with the frame's reciprocal steps computed once, for encoding many photons.
class NodeEncoder {
 public:
  explicit NodeEncoder(const PhotonFrame& f);
  PhotonNode Encode(const PhotonImpact& p) const;

 private:
  PhotonFrame frame_;
  double inv_step_[3];
};
// And back: the position decoded (NodePosition), the normal widened to i16 (kNoNormal when none),
// the bounce count as stored, kd_axis as stored.
PhotonImpact DecodeNode(const PhotonFrame& f, const PhotonNode& n);
// The node's unit normal (REQUIRES: NodeHasNormal).
Vec3f DecodeNodeNormal(const PhotonNode& n);
// In an impact block (never in a photon map) the kd byte is kKdLeaf, with this bit set when the
// impact is a caustic photon: its path went from the light through one or more mirror reflections
// and nothing else to this diffuse surface. `cellar maps` puts those photons into the room's
// caustic map and the others into its global map; the kd-tree build overwrites the byte.
inline constexpr uint8_t kImpactCausticFlag = 0x80;

}  // namespace cellar
