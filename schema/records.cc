#include "schema/records.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <utility>

#include "engine/coding.h"
#include "engine/hash.h"

namespace cellar {
namespace {

constexpr RecordFormat MakeFormat(RecordType type, uint16_t version, Codec codec,
                                  const char* name) {
  return RecordFormat{type, version, codec, RecordExpectation{uint16_t(type), 1, version, name}};
}

Status Malformed(const char* what) {
  return Status::Corruption(std::string(what) + " record payload is malformed or truncated");
}

void PutVec3f(ByteWriter& w, Vec3f v) {
  w.F32(v.x);
  w.F32(v.y);
  w.F32(v.z);
}
Vec3f GetVec3f(ByteReader& r) {
  Vec3f v;
  v.x = r.F32();
  v.y = r.F32();
  v.z = r.F32();
  return v;
}
void PutVec3d(ByteWriter& w, Vec3d v) {
  w.F64(v.x);
  w.F64(v.y);
  w.F64(v.z);
}
Vec3d GetVec3d(ByteReader& r) {
  Vec3d v;
  v.x = r.F64();
  v.y = r.F64();
  v.z = r.F64();
  return v;
}

void PutLight(ByteWriter& w, const Light& l) {
  w.U32(l.id);
  w.U8(uint8_t(l.kind));
  PutVec3f(w, l.position);
  PutVec3f(w, l.edge_u);
  PutVec3f(w, l.edge_v);
  PutVec3f(w, l.power);
}
bool GetLight(ByteReader& r, Light* l) {
  l->id = r.U32();
  uint8_t kind = r.U8();
  l->kind = LightKind(kind);
  l->position = GetVec3f(r);
  l->edge_u = GetVec3f(r);
  l->edge_v = GetVec3f(r);
  l->power = GetVec3f(r);
  return kind <= uint8_t(LightKind::kRect);
}

// An index written as u16 (room and grid format 2, where every valid index fits): one that does
// not fit, which only an invalid room or grid holds, becomes 0xFFFF, out of range in turn, so the
// reader still refuses it instead of reading another, valid index.
uint16_t NarrowIndex(uint32_t index) { return uint16_t(std::min<uint32_t>(index, 0xFFFF)); }

// Grid format 3 stores its cell offsets and triangle indices as differences: each value less
// the one before it (the first less 0), modulo 2^(8 sizeof(T)). Offsets grow by a cell's few
// references and a cell's indices ascend by small steps, so the differences are small values
// that repeat, which LZ4 stores in about a third of the bytes (Tower: 20.8 instead of 67.2 MB of
// grids a floor). Modular, so restoring gives back every value exactly, a wild one included.
template <typename T>
void StoreDifferences(std::span<T> values) {
  T last = 0;
  for (T& v : values) {
    const T value = v;
    v = T(value - last);
    last = value;
  }
}
template <typename T>
void RestoreDifferences(std::span<T> values) {
  T last = 0;
  for (T& v : values) {
    last = T(last + v);
    v = last;
  }
}

// Room format 2: a room of fewer than 65,536 vertices (nearly every room) stores its vertex indices
// as u16, 6 bytes a triangle instead of 12, which takes about a quarter off the bytes a room load
// decodes (12 + 8 + 2 bytes a triangle on the presets: indices, vertices, material). Format 3
// stores each index as its difference from the one before it (the first from 0), modulo 2^16 or
// 2^32 at the record's width: a mesh's triangles use the vertices near those of the triangle
// before, so the differences are a few small values that LZ4 finds again and again. On Tower's
// rooms that stores 2.4 times fewer bytes than format 2 for the same decoded bytes (LZ4 then
// writes about as fast), so a load hashes and reads fewer cold pages. The arithmetic is modular,
// so every index comes back exactly, 0xFFFF (NarrowIndex) included.
template <typename Index>
void ReadIndices(ByteReader& r, bool differences, std::vector<Triangle>* out) {
  const uint32_t n = r.U32();
  const ByteView bytes = r.View(size_t(n) * 3 * sizeof(Index));
  if (!r.ok()) {
    out->clear();
    return;
  }
  // Resized (zeroed) first, then written through a pointer: appending instead kept the vector's
  // end in memory, a store and a reload per triangle that cost more than the zeroing.
  out->resize(n);
  Triangle* t = out->data();
  const uint8_t* p = bytes.data();
  Index last = 0;
  for (uint32_t i = 0; i < n; ++i, p += 3 * sizeof(Index)) {
    Index v[3];
    std::memcpy(v, p, sizeof v);
    if (differences) {
      v[0] = Index(last + v[0]);
      v[1] = Index(v[0] + v[1]);
      v[2] = Index(v[1] + v[2]);
      last = v[2];
    }
    t[i] = Triangle{{v[0], v[1], v[2]}};
  }
}

// Format 3's index stream: the triangles' indices at width Index, each less the one before.
template <typename Index>
void WriteIndexDifferences(ByteWriter& w, const std::vector<Triangle>& triangles) {
  std::vector<Index> out;
  out.reserve(triangles.size() * 3);
  for (const Triangle& t : triangles) {
    for (uint32_t v : t.v) out.push_back(sizeof(Index) == 2 ? Index(NarrowIndex(v)) : Index(v));
  }
  StoreDifferences(std::span<Index>(out));
  w.U32(uint32_t(triangles.size()));
  w.Raw(out.data(), out.size() * sizeof(Index));
}

// Room format 4 stores the vertices as three columns, every x, then every y, then every z: a
// room's vertices share a few coordinates (a wall's, a shelf's), which lie next to each other in
// a column, so LZ4 stores Tower's vertices in 27 instead of 39 MB a floor.
void WriteVertexColumns(ByteWriter& w, const std::vector<Vec3f>& vertices) {
  std::vector<float> columns(vertices.size() * 3);
  const size_t n = vertices.size();
  for (size_t i = 0; i < n; ++i) {
    columns[i] = vertices[i].x;
    columns[n + i] = vertices[i].y;
    columns[2 * n + i] = vertices[i].z;
  }
  w.U32(uint32_t(n));
  w.Raw(columns.data(), columns.size() * sizeof(float));
}
void ReadVertexColumns(ByteReader& r, std::vector<Vec3f>* out) {
  const uint32_t n = r.U32();
  const ByteView bytes = r.View(size_t(n) * 3 * sizeof(float));
  if (!r.ok()) {
    out->clear();
    return;
  }
  out->resize(n);
  Vec3f* v = out->data();
  const uint8_t* x = bytes.data();
  const uint8_t* y = x + size_t(n) * sizeof(float);
  const uint8_t* z = y + size_t(n) * sizeof(float);
  for (uint32_t i = 0; i < n; ++i) {
    std::memcpy(&v[i].x, x + i * sizeof(float), sizeof(float));
    std::memcpy(&v[i].y, y + i * sizeof(float), sizeof(float));
    std::memcpy(&v[i].z, z + i * sizeof(float), sizeof(float));
  }
}

}  // namespace

const RecordFormat kBuildingMetaFormat =
    MakeFormat(RecordType::kBuildingMeta, 1, Codec::kRaw, "building meta");
const RecordFormat kRoomFormat = MakeFormat(RecordType::kRoom, 4, Codec::kLz4, "room");
const RecordFormat kPendingBlockFormat =
    MakeFormat(RecordType::kPendingBlock, 1, Codec::kRaw, "pending photon block");
const RecordFormat kImpactBlockFormat =
    MakeFormat(RecordType::kImpactBlock, 1, Codec::kRaw, "impact block");
const RecordFormat kPhotonMapFormat =
    MakeFormat(RecordType::kPhotonMap, 1, Codec::kRaw, "photon map");
const RecordFormat kRayBlockFormat = MakeFormat(RecordType::kRayBlock, 1, Codec::kRaw, "ray block");
const RecordFormat kLightVisibilityFormat =
    MakeFormat(RecordType::kLightVisibility, 1, Codec::kRaw, "light visibility");
const RecordFormat kRoomStatsFormat =
    MakeFormat(RecordType::kRoomStats, 3, Codec::kRaw, "room statistics");
const RecordFormat kTraceConfigFormat =
    MakeFormat(RecordType::kTraceConfig, 2, Codec::kRaw, "trace configuration");
const RecordFormat kEmissionProgressFormat =
    MakeFormat(RecordType::kEmissionProgress, 1, Codec::kRaw, "emission progress");
const RecordFormat kViewFormat = MakeFormat(RecordType::kView, 1, Codec::kRaw, "view");
const RecordFormat kGridFormat = MakeFormat(RecordType::kGrid, 3, Codec::kLz4, "grid");
const RecordFormat kRoomFactsFormat =
    MakeFormat(RecordType::kRoomFacts, 1, Codec::kRaw, "room facts");

// ---------------------------------------------------------------------------------------------
// Photon packing

// Exact but slow path of EncodeRgbe, for magnitudes whose scale does not fit a float.
void EncodeRgbeWide(Vec3f rgb, float m, uint8_t out[4]) {
  int e;
  std::frexp(m, &e);  // m = f * 2^e, f in [0.5, 1)
  // Mantissas are value / 2^e * 256, rounded; a component that rounds up to 256 bumps the
  // exponent. The scale is a double: 2^(8 - e) overflows a float for m below about 4e-37.
  double scale = std::ldexp(256.0, -e);
  double rm = std::floor(double(m) * scale + 0.5);
  if (rm >= 256.0) {
    e += 1;
    scale *= 0.5;
  }
  if (!std::isfinite(m) || e > 127) {
    // Above the largest RGBE value, 255 * 2^119 (~1.7e38): saturate to it. The exponent byte
    // would wrap past 255 and the value decode to half of itself.
    e = 127;
    scale = std::ldexp(256.0, -127);
  }
  auto q = [&](float c) {
    if (!(c > 0.0f)) return uint8_t(0);  // negative or NaN
    double v = std::floor(double(c) * scale + 0.5);
    return uint8_t(std::min(v, 255.0));
  };
  out[0] = q(rgb.x);
  out[1] = q(rgb.y);
  out[2] = q(rgb.z);
  out[3] = uint8_t(std::clamp(e + 128, 0, 255));
}

// The tracer encodes every impact it stores, so the common case avoids libm: the exponent is
// read from the float's bits and the scale 2^(8 - e) is built from bits too.
void EncodeRgbe(Vec3f rgb, uint8_t out[4]) {
  const float m = std::max(rgb.x, std::max(rgb.y, rgb.z));
  if (!(m > 1e-38f)) {
    out[0] = out[1] = out[2] = out[3] = 0;
    return;
  }
  const uint32_t bits = std::bit_cast<uint32_t>(m);
  int e = int((bits >> 23) & 0xFF) - 126;  // m = f * 2^e, f in [0.5, 1), for normal m
  const int scale_exponent = 127 + 8 - e;
  if ((bits >> 23) == 0xFF || scale_exponent < 2 || scale_exponent > 253) {
    EncodeRgbeWide(rgb, m, out);
    return;
  }
  float scale = std::bit_cast<float>(uint32_t(scale_exponent) << 23);
  if (m * scale + 0.5f >= 256.0f) {
    e += 1;
    scale *= 0.5f;
  }
  if (e > 127) {  // saturate, as EncodeRgbeWide
    e = 127;
    scale = std::bit_cast<float>(uint32_t(127 + 8 - 127) << 23);  // 2^(8 - 127)
  }
  // Clamped in float before the conversion: a negative or NaN component gives max(0, x) = 0
  // (std::max returns its first argument when the comparison is false), without a branch.
  auto q = [&](float c) {
    return uint8_t(int(std::min(255.0f, std::max(0.0f, c * scale + 0.5f))));
  };
  out[0] = q(rgb.x);
  out[1] = q(rgb.y);
  out[2] = q(rgb.z);
  out[3] = uint8_t(std::clamp(e + 128, 0, 255));
}

Vec3f DecodeRgbe(const uint8_t in[4]) {
  if (in[3] == 0) return {0, 0, 0};
  float f = std::ldexp(1.0f, int(in[3]) - (128 + 8));
  return {in[0] * f, in[1] * f, in[2] * f};
}

namespace {

// The encoders below run at every impact the tracer stores, on directions and normals whose signs
// and octants follow no pattern (a photon heads up or down, a wall faces +x or -x): a branch on
// them is mispredicted about half the time. With no encoding at all, bench_tracer's BM_TraceRoom
// ran 10% faster on the tower room. So they pick between values already computed with
// SelectIfLess, which the compiler keeps a blend where it turned a ?: between floats into a
// branch. Each select gives the exact result of the branch it replaced (checked on 441 million
// inputs, signed zeros and random bit patterns included): the bytes stored are the same.

// x < y ? a : b. The operands sit in lane 0 of GCC/Clang vectors, whose comparison is a mask and
// whose ?: is a blend.
inline float SelectIfLess(float x, float y, float a, float b) {
  using Float4 = float __attribute__((vector_size(16)));
  const Float4 vx = {x}, vy = {y}, va = {a}, vb = {b};
  return (vx < vy ? va : vb)[0];
}

// atan2 to within about 1e-5 radians (a bin of phi is 0.0245 radians); 0 for (0, 0).
float FastAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float hi = std::max(ax, ay), lo = std::min(ax, ay);
  const float a = lo / SelectIfLess(0.0f, hi, hi, 1.0f), s = a * a;  // a is 0 when hi is 0
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
  r = SelectIfLess(ax, ay, float(M_PI / 2) - r, r);
  r = SelectIfLess(x, 0.0f, float(M_PI) - r, r);
  return SelectIfLess(y, 0.0f, -r, r);
}

}  // namespace

void EncodeDirection(Vec3f d, uint8_t* theta, uint8_t* phi) {
  // acos by Abramowitz & Stegun 4.4.45 (absolute error below 7e-5 radians; a theta bin is 0.0123
  // radians): the tracer encodes every impact, and libm's acos and atan2 were a tenth of its time.
  const float z = std::clamp(d.z, -1.0f, 1.0f);
  const float az = std::abs(z);
  float t = std::sqrt(1.0f - az) *
            (1.5707288f + az * (-0.2121144f + az * (0.0742610f - az * 0.0187293f)));
  t = SelectIfLess(z, 0.0f, float(M_PI) - t, t);
  *theta = uint8_t(std::min(255, int(t * (256.0f / float(M_PI)))));
  const float p = (FastAtan2(d.y, d.x) + float(M_PI)) * (256.0f / (2.0f * float(M_PI)));
  *phi = uint8_t(int(p) & 255);
}

Vec3f DecodeDirection(uint8_t theta, uint8_t phi) {
  float t = (theta + 0.5f) * (float(M_PI) / 256.0f);
  float p = (phi + 0.5f) * (2.0f * float(M_PI) / 256.0f) - float(M_PI);
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

void EncodeOctahedral(Vec3f n, int16_t out[2]) {
  const float inv = 1.0f / (std::abs(n.x) + std::abs(n.y) + std::abs(n.z));
  float u = n.x * inv, v = n.y * inv;
  // The lower hemisphere folds over the diagonals: (1 - |v|, 1 - |u|) with the signs of (u, v),
  // +1 for -0 (x + 0 is +0 for -0 and x for any other x).
  const float fu = (1 - std::abs(v)) * std::copysign(1.0f, u + 0.0f);
  const float fv = (1 - std::abs(u)) * std::copysign(1.0f, v + 0.0f);
  u = SelectIfLess(n.z, 0.0f, fu, u);
  v = SelectIfLess(n.z, 0.0f, fv, v);
  // Rounds half away from zero: x - 0.5 is exactly -(0.5 - x), and the conversion truncates.
  auto round = [](float x) { return int16_t(int(x + std::copysign(0.5f, x))); };
  out[0] = round(std::clamp(u, -1.0f, 1.0f) * 32767.0f);
  out[1] = round(std::clamp(v, -1.0f, 1.0f) * 32767.0f);
}

Vec3f DecodeOctahedral(const int16_t in[2]) {
  float u = in[0] / 32767.0f, v = in[1] / 32767.0f;
  Vec3f n{u, v, 1.0f - std::abs(u) - std::abs(v)};
  if (n.z < 0) {
    float nx = (1 - std::abs(v)) * (u >= 0 ? 1.0f : -1.0f);
    float ny = (1 - std::abs(u)) * (v >= 0 ? 1.0f : -1.0f);
    n.x = nx;
    n.y = ny;
  }
  return Normalize(n);
}

// ---------------------------------------------------------------------------------------------
// Room helpers

uint64_t Room::SurfaceTriangleCount() const {
  uint64_t n = 0;
  for (uint16_t m : triangle_material) n += m != kPortalMaterial;
  return n;
}

int Room::PortalOfTriangle(uint32_t triangle) const {
  for (size_t i = 0; i < portals.size(); ++i) {
    const Portal& p = portals[i];
    if (triangle >= p.first_triangle && triangle - p.first_triangle < p.triangle_count) {
      return int(i);
    }
  }
  return -1;
}

namespace {

bool FiniteVec(Vec3f v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// False when the triangle (a, b, c) has no normal: its vertices are collinear, or so nearly that
// the float cross product Embree computes for its normal is zero. Relative to the longest edge, so
// the test does not depend on the room's size.
inline bool HasArea(Vec3f a, Vec3f b, Vec3f c) {
  const Vec3f n = Cross(b - a, c - a);
  const double n2 = double(n.x) * n.x + double(n.y) * n.y + double(n.z) * n.z;
  auto length2 = [](Vec3f e) { return double(e.x) * e.x + double(e.y) * e.y + double(e.z) * e.z; };
  const double longest2 = std::max(std::max(length2(b - a), length2(c - b)), length2(a - c));
  // |n| = 2 area <= longest^2; below 1e-12 of it the triangle is a line at float precision.
  return n2 > 0 && std::isfinite(n2) && n2 > 1e-24 * longest2 * longest2;
}

// HasArea's quick half, in float for finite vertices: true only for a triangle whose normal is
// far above HasArea's bound (|n|^2 > 1e-8 longest^2, where HasArea asks 1e-24; a float's rounding
// of these products is about 1e-7 relative), so that a true answer is always HasArea's. A false
// answer (a sliver, a tiny or an enormous triangle) goes to HasArea. Every triangle Cellar builds
// takes this path: a room load runs it for each one, and the double products cost twice as much.
inline bool ClearlyHasArea(Vec3f a, Vec3f b, Vec3f c) {
  const Vec3f e0 = b - a, e1 = c - b, e2 = a - c;
  const Vec3f n = Cross(e0, -e2);
  const float n2 = Dot(n, n);
  const float longest2 = std::max(std::max(Dot(e0, e0), Dot(e1, e1)), Dot(e2, e2));
  // Both sides normal floats (no overflow, no underflow): longest2 within [1e-12, 1e12].
  return longest2 > 1e-12f && longest2 < 1e12f && n2 > 1e-8f * longest2 * longest2;
}

// The triangle checks of Room::Validate as one pass that only says yes or no: every room load
// runs it (a 60,000-triangle room in a fraction of a millisecond), and only a room that fails
// goes through the checks that name the fault.
bool TrianglesAreValid(const Room& room) {
  bool finite = true;
  for (const Vec3f& v : room.vertices) finite &= FiniteVec(v);
  if (!finite || room.triangle_material.size() != room.triangles.size()) return false;
  const size_t vertices = room.vertices.size(), materials = room.materials.size();
  const Vec3f* vx = room.vertices.data();
  for (size_t i = 0; i < room.triangles.size(); ++i) {
    const Triangle& t = room.triangles[i];
    const uint16_t m = room.triangle_material[i];
    const bool bad = (t.v[0] >= vertices) | (t.v[1] >= vertices) | (t.v[2] >= vertices) |
                     (t.v[0] == t.v[1]) | (t.v[1] == t.v[2]) | (t.v[0] == t.v[2]) |
                     (m != kPortalMaterial && m >= materials);
    if (bad) return false;
    const Vec3f a = vx[t.v[0]], b = vx[t.v[1]], c = vx[t.v[2]];
    if (!ClearlyHasArea(a, b, c) && !HasArea(a, b, c)) return false;
  }
  return true;
}

}  // namespace

Status Room::Validate() const {
  const std::string who = "room " + std::to_string(id) + " (" + name + ")";
  if (triangle_material.size() != triangles.size()) {
    return Status::Corruption(who + ": " + std::to_string(triangle_material.size()) +
                              " triangle materials for " + std::to_string(triangles.size()) +
                              " triangles");
  }
  // The common case in one quick pass; the loop below only runs to name a fault.
  const size_t checked = TrianglesAreValid(*this) ? triangles.size() : 0;
  for (size_t i = checked; i < triangles.size(); ++i) {
    for (uint32_t v : triangles[i].v) {
      if (v >= vertices.size()) {
        return Status::Corruption(who + ": triangle " + std::to_string(i) + " uses vertex " +
                                  std::to_string(v) + " of " + std::to_string(vertices.size()));
      }
    }
    uint16_t m = triangle_material[i];
    if (m != kPortalMaterial && m >= materials.size()) {
      return Status::Corruption(who + ": triangle " + std::to_string(i) + " uses material " +
                                std::to_string(m) + " of " + std::to_string(materials.size()));
    }
    // A triangle without a normal would give the tracer a NaN direction at its first hit.
    const Triangle& t = triangles[i];
    if (t.v[0] == t.v[1] || t.v[1] == t.v[2] || t.v[0] == t.v[2]) {
      return Status::Corruption(who + ": triangle " + std::to_string(i) +
                                " is degenerate (it uses a vertex twice)");
    }
    const Vec3f a = vertices[t.v[0]], b = vertices[t.v[1]], c = vertices[t.v[2]];
    if (!FiniteVec(a) || !FiniteVec(b) || !FiniteVec(c)) {
      return Status::Corruption(who + ": triangle " + std::to_string(i) +
                                " has a non-finite vertex");
    }
    if (!HasArea(a, b, c)) {
      return Status::Corruption(who + ": triangle " + std::to_string(i) +
                                " has zero area (its vertices are collinear)");
    }
  }
  uint64_t portal_triangles = 0;
  for (const Portal& p : portals) {
    if (uint64_t(p.first_triangle) + p.triangle_count > triangles.size()) {
      return Status::Corruption(who + ": portal to room " + std::to_string(p.neighbour) +
                                " runs past the last triangle");
    }
    for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
      if (triangle_material[t] != kPortalMaterial) {
        return Status::Corruption(who + ": portal triangle " + std::to_string(t) +
                                  " is not marked as a portal");
      }
    }
    portal_triangles += p.triangle_count;
  }
  if (portal_triangles != triangles.size() - SurfaceTriangleCount()) {
    return Status::Corruption(who + ": a portal triangle belongs to no portal");
  }
  for (const Material& m : materials) {
    for (int c = 0; c < 3; ++c) {
      if (!(m.albedo[c] >= 0.0f && m.albedo[c] < 1.0f)) {
        return Status::Corruption(who + ": material '" + m.name + "' has albedo outside [0, 1)");
      }
      if (!(std::isfinite(m.emission[c]) && m.emission[c] >= 0.0f)) {
        return Status::Corruption(who + ": material '" + m.name +
                                  "' has an emission that is not finite and >= 0");
      }
    }
  }
  if (!std::isfinite(origin.x) || !std::isfinite(origin.y) || !std::isfinite(origin.z)) {
    return Status::Corruption(who + ": origin is not finite");
  }
  for (const Light& l : lights) {
    const std::string light = who + ": light " + std::to_string(l.id);
    if (!FiniteVec(l.position) || !FiniteVec(l.edge_u) || !FiniteVec(l.edge_v)) {
      return Status::Corruption(light + " has a non-finite position or edge");
    }
    if (!(FiniteVec(l.power) && l.power.x >= 0.0f && l.power.y >= 0.0f && l.power.z >= 0.0f)) {
      return Status::Corruption(light + " has a power that is not finite and >= 0");
    }
    if (l.kind == LightKind::kRect &&
        !HasArea(l.position, l.position + l.edge_u, l.position + l.edge_v)) {
      return Status::Corruption(light + " is a rectangle of zero area");
    }
  }
  return Status::OK();
}

// ---------------------------------------------------------------------------------------------
// Stats helpers

NeighbourFlow& RoomStats::Neighbour(uint32_t room) {
  auto it = std::lower_bound(neighbours.begin(), neighbours.end(), room,
                             [](const NeighbourFlow& f, uint32_t r) { return f.room < r; });
  if (it == neighbours.end() || it->room != room) {
    it = neighbours.insert(it, NeighbourFlow{room, 0, 0, 0});
  }
  return *it;
}

void RoomStats::Add(const RoomStats& o) {
  loads += o.loads;
  disk_loads += o.disk_loads;
  emitted_paths += o.emitted_paths;
  photons_in += o.photons_in;
  photons_out += o.photons_out;
  impacts += o.impacts;
  absorbed_paths += o.absorbed_paths;
  escaped_paths += o.escaped_paths;
  capped_paths += o.capped_paths;
  for (int c = 0; c < 3; ++c) stored_power[c] += o.stored_power[c];
  for (int i = 0; i < kBounceHistogramSize; ++i) bounce_histogram[i] += o.bounce_histogram[i];
  for (int i = 0; i < kPathHitsHistogramSize; ++i) {
    path_hits_histogram[i] += o.path_hits_histogram[i];
  }
  for (const NeighbourFlow& f : o.neighbours) {
    NeighbourFlow& mine = Neighbour(f.room);
    mine.photons_in += f.photons_in;
    mine.photons_out += f.photons_out;
  }
}

// ---------------------------------------------------------------------------------------------
// Encoders and decoders

void EncodeBuildingMeta(const BuildingMeta& m, std::string* out) {
  ByteWriter w(out);
  w.U32(m.format_version);
  w.String(m.units);
  PutVec3d(w, m.bounds_lo);
  PutVec3d(w, m.bounds_hi);
  w.U32(m.room_count);
  w.U32(m.light_count);
  w.U32(m.floor_count);
  w.U64(m.triangle_count);
  w.U64(m.largest_room_triangles);
  w.U32(m.largest_room);
  w.U64(m.uncompressed_room_bytes);
  w.U64(m.compressed_room_bytes);
  w.String(m.generator);
  w.String(m.generator_params);
  w.U64(m.seed);
}

Status DecodeBuildingMeta(ByteView payload, BuildingMeta* m) {
  ByteReader r(payload);
  m->format_version = r.U32();
  m->units = r.String();
  m->bounds_lo = GetVec3d(r);
  m->bounds_hi = GetVec3d(r);
  m->room_count = r.U32();
  m->light_count = r.U32();
  m->floor_count = r.U32();
  m->triangle_count = r.U64();
  m->largest_room_triangles = r.U64();
  m->largest_room = r.U32();
  m->uncompressed_room_bytes = r.U64();
  m->compressed_room_bytes = r.U64();
  m->generator = r.String();
  m->generator_params = r.String();
  m->seed = r.U64();
  if (!r.Done()) return Malformed("building meta");
  return Status::OK();
}

void EncodeRoom(const Room& room, std::string* out) {
  ByteWriter w(out);
  w.U32(room.id);
  w.String(room.name);
  w.U32(room.floor);
  PutVec3d(w, room.origin);
  WriteVertexColumns(w, room.vertices);
  if (NarrowVertexIndices(room.vertices.size())) {
    WriteIndexDifferences<uint16_t>(w, room.triangles);
  } else {
    WriteIndexDifferences<uint32_t>(w, room.triangles);
  }
  w.Array(room.triangle_material);
  w.U32(uint32_t(room.materials.size()));
  for (const Material& m : room.materials) {
    w.U8(uint8_t(m.kind));
    PutVec3f(w, m.albedo);
    PutVec3f(w, m.emission);
    w.String(m.name);
  }
  w.Array(room.portals);
  w.U32(uint32_t(room.lights.size()));
  for (const Light& l : room.lights) PutLight(w, l);
}

Status DecodeRoom(ByteView payload, Room* room, uint16_t version) {
  CELLAR_RETURN_IF_ERROR(DecodeRoomFields(payload, room, version));
  return room->Validate();
}

RoomFingerprint FingerprintOf(const Room& room) {
  RoomFingerprint f;
  Xxh3Stream hash;
  hash.Update(room.vertices.data(), room.vertices.size() * sizeof(Vec3f));
  hash.Update(room.triangles.data(), room.triangles.size() * sizeof(Triangle));
  f.geometry_hash = hash.Digest();
  for (const Vec3f& v : room.vertices) f.bounds.Extend(v);
  if (f.bounds.Empty()) f.bounds.lo = f.bounds.hi = Vec3f{0, 0, 0};
  return f;
}

Status DecodeRoomFields(ByteView payload, Room* room, uint16_t version) {
  ByteReader r(payload);
  room->id = r.U32();
  room->name = r.String();
  room->floor = r.U32();
  room->origin = GetVec3d(r);
  if (version >= 4) {
    ReadVertexColumns(r, &room->vertices);
  } else {
    r.Array(&room->vertices);
  }
  const bool differences = version >= 3;
  if (version >= 2 && NarrowVertexIndices(room->vertices.size())) {
    ReadIndices<uint16_t>(r, differences, &room->triangles);
  } else if (differences) {
    ReadIndices<uint32_t>(r, differences, &room->triangles);
  } else {
    r.Array(&room->triangles);
  }
  r.Array(&room->triangle_material);
  uint32_t materials = r.U32();
  if (!r.ok() || materials > r.remaining()) return Malformed("room");
  room->materials.resize(materials);
  bool kinds_ok = true;
  for (Material& m : room->materials) {
    uint8_t kind = r.U8();
    kinds_ok &= kind <= uint8_t(MaterialKind::kMirror);
    m.kind = MaterialKind(kind);
    m.albedo = GetVec3f(r);
    m.emission = GetVec3f(r);
    m.name = r.String();
  }
  r.Array(&room->portals);
  uint32_t lights = r.U32();
  if (!r.ok() || lights > r.remaining()) return Malformed("room");
  room->lights.resize(lights);
  for (Light& l : room->lights) kinds_ok &= GetLight(r, &l);
  if (!r.Done() || !kinds_ok) return Malformed("room");
  return Status::OK();
}

void EncodeLightVisibility(const std::vector<VisibleLight>& v, std::string* out) {
  ByteWriter w(out);
  w.U32(uint32_t(v.size()));
  for (const VisibleLight& l : v) {
    w.U32(l.room);
    PutVec3d(w, l.room_origin);
    PutLight(w, l.light);
  }
}

Status DecodeLightVisibility(ByteView payload, std::vector<VisibleLight>* v) {
  ByteReader r(payload);
  uint32_t n = r.U32();
  if (!r.ok() || n > r.remaining()) return Malformed("light visibility");
  v->resize(n);
  bool ok = true;
  for (VisibleLight& l : *v) {
    l.room = r.U32();
    l.room_origin = GetVec3d(r);
    ok &= GetLight(r, &l.light);
  }
  if (!r.Done() || !ok) return Malformed("light visibility");
  return Status::OK();
}

void EncodeRoomStats(const RoomStats& s, std::string* out) {
  ByteWriter w(out);
  w.U64(s.loads);
  w.U64(s.emitted_paths);
  w.U64(s.photons_in);
  w.U64(s.photons_out);
  w.U64(s.impacts);
  w.U64(s.absorbed_paths);
  w.U64(s.escaped_paths);
  w.U64(s.capped_paths);
  for (double p : s.stored_power) w.F64(p);
  w.U32(kBounceHistogramSize);
  for (uint64_t b : s.bounce_histogram) w.U64(b);
  w.U32(kPathHitsHistogramSize);
  for (uint64_t b : s.path_hits_histogram) w.U64(b);
  w.Array(s.neighbours);
  w.U64(s.disk_loads);
}

Status DecodeRoomStats(ByteView payload, RoomStats* s, uint16_t version) {
  ByteReader r(payload);
  s->loads = r.U64();
  s->emitted_paths = r.U64();
  s->photons_in = r.U64();
  s->photons_out = r.U64();
  s->impacts = r.U64();
  s->absorbed_paths = r.U64();
  s->escaped_paths = r.U64();
  s->capped_paths = r.U64();
  for (double& p : s->stored_power) p = r.F64();
  if (r.U32() != kBounceHistogramSize) return Malformed("room statistics");
  for (uint64_t& b : s->bounce_histogram) b = r.U64();
  if (version >= 2) {
    if (r.U32() != kPathHitsHistogramSize) return Malformed("room statistics");
    for (uint64_t& b : s->path_hits_histogram) b = r.U64();
  }
  r.Array(&s->neighbours);
  s->disk_loads = version >= 3 ? r.U64() : s->loads;
  if (!r.Done()) return Malformed("room statistics");
  return Status::OK();
}

void EncodeTraceConfig(const TraceConfig& c, std::string* out) {
  ByteWriter w(out);
  w.U64(c.seed);
  w.U32(c.photons_per_light);
  w.U32(c.max_bounces);
  w.U32(c.pending_block_photons);
  w.U32(c.portal_rows);
  w.U64(c.next_sequence);
  w.U8(uint8_t(c.impact_layout));
  w.U8(uint8_t(c.impact_codec));
  w.U16(0);
}

Status DecodeTraceConfig(ByteView payload, TraceConfig* c, uint16_t version) {
  ByteReader r(payload);
  c->seed = r.U64();
  c->photons_per_light = r.U32();
  c->max_bounces = r.U32();
  c->pending_block_photons = r.U32();
  c->portal_rows = r.U32();
  c->next_sequence = r.U64();
  c->impact_layout = ImpactLayout::kCellar24;
  c->impact_codec = Codec::kRaw;
  if (version >= 2) {
    const uint8_t layout = r.U8(), codec = r.U8();
    const uint16_t zero = r.U16();
    if (layout >= kImpactLayoutCount || codec > uint8_t(Codec::kLz4) || zero != 0) {
      return Status::Corruption("trace configuration names impact layout " +
                                std::to_string(layout) + " and codec " + std::to_string(codec) +
                                ", which this build does not know");
    }
    c->impact_layout = ImpactLayout(layout);
    c->impact_codec = Codec(codec);
  }
  if (!r.Done()) return Malformed("trace configuration");
  return Status::OK();
}

void EncodeEmissionProgress(const EmissionProgress& e, std::string* out) {
  ByteWriter(out).Array(e.emitted);
}

Status DecodeEmissionProgress(ByteView payload, EmissionProgress* e) {
  ByteReader r(payload);
  r.Array(&e->emitted);
  if (!r.Done()) return Malformed("emission progress");
  return Status::OK();
}

RoomFacts FactsOfRoom(const Room& room) {
  RoomFacts f;
  f.id = room.id;
  f.name = room.name;
  f.lights = uint32_t(room.lights.size());
  for (const Light& l : room.lights) {
    f.emitting_lights += l.power.x > 0 || l.power.y > 0 || l.power.z > 0 ? 1 : 0;
  }
  for (const Portal& p : room.portals) f.portal_neighbours.push_back(p.neighbour);
  for (uint16_t m : room.triangle_material) {
    if (m == kPortalMaterial || m >= room.materials.size()) continue;
    const Material& mat = room.materials[m];
    const bool reflects = MaxComponent(mat.albedo) > 0;
    f.reflects |= reflects;
    if (mat.kind == MaterialKind::kMirror) {
      f.mirror_triangles++;
      f.reflecting_mirror |= reflects;
    }
  }
  return f;
}

void EncodeRoomFacts(const RoomFacts& f, std::string* out) {
  ByteWriter w(out);
  w.U32(f.id);
  w.String(f.name);
  w.U32(f.lights);
  w.U32(f.emitting_lights);
  w.U64(f.mirror_triangles);
  w.U8(uint8_t((f.reflects ? 1 : 0) | (f.reflecting_mirror ? 2 : 0)));
  w.Array(f.portal_neighbours);
}

Status DecodeRoomFacts(ByteView payload, RoomFacts* f) {
  ByteReader r(payload);
  f->id = r.U32();
  f->name = r.String();
  f->lights = r.U32();
  f->emitting_lights = r.U32();
  f->mirror_triangles = r.U64();
  const uint8_t flags = r.U8();
  f->reflects = (flags & 1) != 0;
  f->reflecting_mirror = (flags & 2) != 0;
  r.Array(&f->portal_neighbours);
  if (!r.Done() || flags > 3 || f->emitting_lights > f->lights ||
      (f->reflecting_mirror && (f->mirror_triangles == 0 || !f->reflects))) {
    return Malformed("room facts");
  }
  return Status::OK();
}

void EncodeView(const View& v, std::string* out) {
  ByteWriter w(out);
  w.String(v.name);
  w.U32(v.room);
  PutVec3d(w, v.eye);
  PutVec3d(w, v.target);
  PutVec3f(w, v.up);
  w.F32(v.vertical_fov_degrees);
}

Status DecodeView(ByteView payload, View* v) {
  ByteReader r(payload);
  v->name = r.String();
  v->room = r.U32();
  v->eye = GetVec3d(r);
  v->target = GetVec3d(r);
  v->up = GetVec3f(r);
  v->vertical_fov_degrees = r.F32();
  if (!r.Done()) return Malformed("view");
  return Status::OK();
}

void RoomGrid::SetCells(const std::vector<uint32_t>& offsets,
                        const std::vector<uint32_t>& indices) {
  index_bytes_ = NarrowGridIndices(triangle_count) ? 2 : 4;
  bytes_.resize(offsets.size() * sizeof(uint32_t) + indices.size() * index_bytes_);
  offsets_at_ = 0;
  offsets_count_ = offsets.size();
  indices_at_ = offsets.size() * sizeof(uint32_t);
  indices_count_ = indices.size();
  std::copy(offsets.begin(), offsets.end(), cell_offsets().begin());
  if (index_bytes_ == 4) {
    std::copy(indices.begin(), indices.end(), triangle_indices<uint32_t>().begin());
    return;
  }
  std::transform(indices.begin(), indices.end(), triangle_indices<uint16_t>().begin(), NarrowIndex);
}

DecodeScratch RoomGrid::ReleaseCells() {
  DecodeScratch out = std::move(bytes_);
  bytes_ = DecodeScratch();
  offsets_at_ = offsets_count_ = indices_at_ = indices_count_ = 0;
  index_bytes_ = 4;
  return out;
}

void EncodeRoomGrid(const RoomGrid& g, std::string* out) {
  ByteWriter w(out);
  w.U32(g.room);
  w.U32(g.triangle_count);
  w.U64(g.geometry_hash);
  PutVec3f(w, g.bounds_lo);
  PutVec3f(w, g.bounds_hi);
  for (uint32_t r : g.resolution) w.U32(r);
  // Format 3: each offset and each index as its difference from the one before it (modulo 2^32
  // or the indices' width; see StoreDifferences), the indices at the width format 2 gives the
  // room's triangle count, whatever the grid holds (format 1's u32 when read from it).
  const std::span<const uint32_t> offsets = g.cell_offsets();
  std::vector<uint32_t> offset_differences(offsets.begin(), offsets.end());
  StoreDifferences(std::span<uint32_t>(offset_differences));
  w.U32(uint32_t(offsets.size()));
  w.Raw(offset_differences.data(), offset_differences.size() * sizeof(uint32_t));
  w.U32(uint32_t(g.reference_count()));
  auto write_indices = [&](auto index) {
    using Index = decltype(index);
    std::vector<Index> differences(g.reference_count());
    for (size_t i = 0; i < differences.size(); ++i) {
      differences[i] =
          Index(sizeof(Index) == 2 ? NarrowIndex(g.triangle_index(i)) : g.triangle_index(i));
    }
    StoreDifferences(std::span<Index>(differences));
    w.Raw(differences.data(), differences.size() * sizeof(Index));
  };
  if (NarrowGridIndices(g.triangle_count)) {
    write_indices(uint16_t{});
  } else {
    write_indices(uint32_t{});
  }
}

Status RoomGrid::Parse(uint16_t version) {
  RoomGrid* g = this;
  const ByteView payload(g->bytes_.data(), g->bytes_.size());
  ByteReader r(payload);
  g->room = r.U32();
  g->triangle_count = r.U32();
  g->geometry_hash = r.U64();
  g->bounds_lo = GetVec3f(r);
  g->bounds_hi = GetVec3f(r);
  uint64_t cells = 1;
  for (uint32_t& res : g->resolution) {
    res = r.U32();
    cells *= std::max<uint32_t>(res, 1);
  }
  // Each array: its u32 count, then its elements, which lie at 4-byte offsets of the payload.
  auto array = [&](size_t element_bytes, size_t* at, size_t* count) {
    const uint32_t n = r.U32();
    const ByteView elements = r.View(size_t(n) * element_bytes);
    *at = r.ok() ? size_t(elements.data() - payload.data()) : 0;
    *count = r.ok() ? n : 0;
  };
  g->index_bytes_ = version >= 2 && NarrowGridIndices(g->triangle_count) ? 2 : 4;
  array(sizeof(uint32_t), &g->offsets_at_, &g->offsets_count_);
  array(g->index_bytes_, &g->indices_at_, &g->indices_count_);
  if (!r.Done()) return Malformed("grid");
  if (version >= 3) {
    // Back from differences to values, in place; the checks below then see what format 2 stored.
    RestoreDifferences(g->cell_offsets());
    if (g->index_bytes_ == 2) {
      RestoreDifferences(g->triangle_indices<uint16_t>());
    } else {
      RestoreDifferences(g->triangle_indices<uint32_t>());
    }
  }
  for (uint32_t res : g->resolution) {
    if (res == 0 || res > kMaxGridResolution) {
      return Status::Corruption("grid of room " + std::to_string(g->room) + ": resolution " +
                                std::to_string(res) + " outside [1, " +
                                std::to_string(kMaxGridResolution) + "]");
    }
  }
  // Every grid load runs these checks over the whole grid (a tail visit of a few photons too), so
  // they are branch-free passes the compiler vectorizes; only a failure looks for the culprit.
  const std::span<const uint32_t> offsets = std::as_const(*g).cell_offsets();
  const size_t references = g->indices_count_;
  bool descending = false;
  for (size_t i = 1; i < offsets.size(); ++i) descending |= offsets[i - 1] > offsets[i];
  if (offsets.size() != cells + 1 || offsets.front() != 0 || offsets.back() != references ||
      descending) {
    return Status::Corruption("grid of room " + std::to_string(g->room) +
                              ": cell offsets do not describe " + std::to_string(cells) +
                              " cells of " + std::to_string(references) + " triangle references");
  }
  auto check_indices = [g](auto indices) {
    uint32_t largest = 0;
    for (uint32_t t : indices) largest = std::max(largest, t);
    if (indices.empty() || largest < g->triangle_count) return Status::OK();
    for (uint32_t t : indices) {
      if (t >= g->triangle_count) {
        return Status::Corruption("grid of room " + std::to_string(g->room) + ": triangle index " +
                                  std::to_string(t) + " of " + std::to_string(g->triangle_count));
      }
    }
    return Status::OK();
  };
  CELLAR_RETURN_IF_ERROR(g->index_bytes_ == 2
                             ? check_indices(std::as_const(*g).triangle_indices<uint16_t>())
                             : check_indices(std::as_const(*g).triangle_indices<uint32_t>()));
  for (int a = 0; a < 3; ++a) {
    if (!(g->bounds_lo[a] <= g->bounds_hi[a]) || !std::isfinite(g->bounds_lo[a]) ||
        !std::isfinite(g->bounds_hi[a])) {
      return Status::Corruption("grid of room " + std::to_string(g->room) + ": empty bounds");
    }
  }
  return Status::OK();
}

Status DecodeRoomGrid(ByteView payload, RoomGrid* g, uint16_t version) {
  DecodeScratch copy(payload.data(), payload.data() + payload.size());
  return DecodeRoomGrid(&copy, g, version);
}

Status DecodeRoomGrid(DecodeScratch* payload, RoomGrid* g, uint16_t version) {
  *g = RoomGrid();
  g->bytes_ = std::move(*payload);
  *payload = DecodeScratch();
  Status s = g->Parse(version);
  if (!s.ok()) *g = RoomGrid();
  return s;
}

std::array<ByteView, 2> PhotonMapPayload(const PhotonMapHeader& h, const PhotonImpact* nodes) {
  return {ByteView(&h, sizeof(h)), ByteView(nodes, size_t(h.count) * sizeof(PhotonImpact))};
}

void EncodePhotonMap(const PhotonMapHeader& h, const PhotonImpact* nodes, std::string* out) {
  ByteWriter w(out);
  for (ByteView part : PhotonMapPayload(h, nodes)) w.Raw(part.data(), part.size());
}

}  // namespace cellar
