#include "schema/photon_packing.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace cellar {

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

PhotonFrame FrameOverBounds(const float lo[3], const float hi[3]) {
  PhotonFrame f;
  for (int a = 0; a < 3; ++a) {
    f.lo[a] = lo[a];
    f.step[a] = 0.0f;
    if (!(hi[a] > lo[a])) continue;
    // The smallest step whose top (NodeCoord of kNodeCoordMax) reaches hi: the frame covers the
    // bounds, and a frame over the bounds of decoded nodes (lo, and that top) is the same frame,
    // so building a map again from its own photons gives the same bytes. The double quotient is
    // within an ulp or two of it; the loops walk the last ulps.
    float step = float((double(hi[a]) - double(lo[a])) / kNodeCoordMax);
    auto top = [&](float s) {
      PhotonFrame t = f;
      t.step[a] = s;
      return NodeCoord(t, a, kNodeCoordMax);
    };
    while (top(step) < hi[a]) step = std::nextafter(step, INFINITY);
    while (step > 0 && top(std::nextafter(step, 0.0f)) >= hi[a]) {
      step = std::nextafter(step, 0.0f);
    }
    f.step[a] = step;
  }
  return f;
}

bool FrameIsValid(const PhotonFrame& f) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(f.lo[a]) || !std::isfinite(f.step[a]) || !(f.step[a] >= 0)) return false;
  }
  return true;
}

namespace {

// i16 octahedral coordinate (+-32767) to i8 (+-127), rounded to nearest (halves away from zero),
// in integers: |v| * 127 / 32767 + 1/2 = (2 * 127 |v| + 32767) / (2 * 32767).
int8_t NarrowOctahedral(int16_t v) {
  const int m = (254 * std::abs(int(v)) + 32767) / 65534;
  return int8_t(v < 0 ? -m : m);
}
// i8 -> i16: |v| * 32767 / 127 rounded to nearest, in integers. Never a tie (2 * 32767 |v| is even,
// 127 (2k + 1) odd), so this is lround's value without its cost (it runs for every decoded photon).
int16_t WidenOctahedral(int8_t v) {
  const int m = (2 * 32767 * std::abs(int(v)) + 127) / 254;
  return int16_t(v < 0 ? -m : m);
}

}  // namespace

NodeEncoder::NodeEncoder(const PhotonFrame& f) : frame_(f) {
  for (int a = 0; a < 3; ++a) inv_step_[a] = f.step[a] > 0 ? 1.0 / double(f.step[a]) : 0.0;
}

PhotonNode NodeEncoder::Encode(const PhotonImpact& p) const {
  PhotonNode n;
  uint64_t word = 0;
  for (int a = 0; a < 3; ++a) {
    // Rounded to nearest (a half rounds up), clamped to the frame; 0 on an axis without extent.
    const double t = (double(p.position[a]) - double(frame_.lo[a])) * inv_step_[a] + 0.5;
    const uint64_t q = t <= 0 ? 0 : t >= double(kNodeCoordMax) ? kNodeCoordMax : uint64_t(t);
    word |= q << (kNodeCoordBits * a);
  }
  word |= uint64_t(kKdLeaf) << 60;
  word |= uint64_t(std::min(p.bounce, kNodeMaxBounce)) << 62;
  n.bits[0] = uint32_t(word);
  n.bits[1] = uint32_t(word >> 32);
  std::memcpy(n.power, p.power, 4);
  n.theta = p.theta;
  n.phi = p.phi;
  if (HasNormal(p)) {
    n.normal[0] = NarrowOctahedral(p.normal[0]);
    n.normal[1] = NarrowOctahedral(p.normal[1]);
  } else {
    n.normal[0] = n.normal[1] = kNoNormal8;
  }
  return n;
}

PhotonNode EncodeNode(const PhotonFrame& f, const PhotonImpact& p) {
  return NodeEncoder(f).Encode(p);
}

PhotonImpact DecodeNode(const PhotonFrame& f, const PhotonNode& n) {
  PhotonImpact p;
  const Vec3f x = NodePosition(f, n);
  p.position[0] = x.x;
  p.position[1] = x.y;
  p.position[2] = x.z;
  std::memcpy(p.power, n.power, 4);
  p.theta = n.theta;
  p.phi = n.phi;
  p.kd_axis = n.kd_axis();
  p.bounce = n.bounce();
  if (NodeHasNormal(n)) {
    p.normal[0] = WidenOctahedral(n.normal[0]);
    p.normal[1] = WidenOctahedral(n.normal[1]);
  } else {
    p.normal[0] = p.normal[1] = kNoNormal;
  }
  return p;
}

Vec3f DecodeNodeNormal(const PhotonNode& n) {
  const float u = n.normal[0] / 127.0f, v = n.normal[1] / 127.0f;
  Vec3f d{u, v, 1.0f - std::abs(u) - std::abs(v)};
  if (d.z < 0) {
    const float nx = (1 - std::abs(v)) * (u >= 0 ? 1.0f : -1.0f);
    const float ny = (1 - std::abs(u)) * (v >= 0 ? 1.0f : -1.0f);
    d.x = nx;
    d.y = ny;
  }
  return Normalize(d);
}

}  // namespace cellar
