// Tests of the record headers of schema/ (photon_packing.h, room.h, room_codec.h,
// room_grid_record.h and the other codecs): photon packing error bounds, room validation, and every
// payload codec.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "base/math.h"
#include "engine/coding.h"
#include "schema/meta_records.h"
#include "schema/photon_map_record.h"
#include "schema/photon_packing.h"
#include "schema/room.h"
#include "schema/room_codec.h"
#include "schema/room_grid_record.h"
#include "schema/room_stats.h"
#include "schema/trace_records.h"
#include "tests/schema/sample_records.h"
#include "tests/support/status_matchers.h"

namespace cellar {
namespace {

// A direction uniformly distributed on the unit sphere.
Vec3f RandomDirection(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), a(-kPi, kPi);
  const double z = u(rng), phi = a(rng), s = std::sqrt(std::max(0.0, 1.0 - z * z));
  return {float(s * std::cos(phi)), float(s * std::sin(phi)), float(z)};
}

// Angle between two directions, computed in double from the floats as given (normalized first).
double AngleBetween(Vec3f a, Vec3f b) {
  const double ax = a.x, ay = a.y, az = a.z, bx = b.x, by = b.y, bz = b.z;
  const double la = std::sqrt(ax * ax + ay * ay + az * az),
               lb = std::sqrt(bx * bx + by * by + bz * bz);
  // atan2 of |a x b| and a . b stays accurate for small angles, where acos does not.
  const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz) / (la * lb),
                    (ax * bx + ay * by + az * bz) / (la * lb));
}

// Directions worth testing besides random ones: the poles, the axes, the phi = +-pi seam, and
// directions just off them.
std::vector<Vec3f> SpecialDirections() {
  std::vector<Vec3f> d = {{0, 0, 1},  {0, 0, -1},     {1, 0, 0},      {-1, 0, 0},     {0, 1, 0},
                          {0, -1, 0}, {-1, -0.0f, 0}, {-1, 1e-7f, 0}, {-1, -1e-7f, 0}};
  for (float e : {1e-3f, 1e-6f}) {
    d.push_back(Normalize(Vec3f{e, 0, 1}));
    d.push_back(Normalize(Vec3f{0, e, -1}));
    d.push_back(Normalize(Vec3f{1, 1, e}));
    d.push_back(Normalize(Vec3f{-1, e, -e}));
  }
  return d;
}

// ---------------------------------------------------------------------------------------------
// RGBE

// The largest channel m = f 2^e, f in [0.5, 1), is stored as the mantissa round(256 f) in
// [128, 256] (256 moves to 128 with e + 1). Its absolute error is at most half a unit, 2^(e-9),
// and m >= 2^(e-1), so the relative error is at most 2^-8 (reached only in the limit f -> 0.5),
// and strictly below it. Every other channel shares the unit, so its error is at most 2^-8 m.
constexpr double kRgbeBound = 1.0 / 256;

void ExpectRgbeWithinBound(Vec3f rgb) {
  uint8_t e[4];
  EncodeRgbe(rgb, e);
  const Vec3f d = DecodeRgbe(e);
  int largest = 0;
  for (int c = 1; c < 3; ++c) {
    if (rgb[c] > rgb[largest]) largest = c;
  }
  const double m = rgb[largest];
  const double rel = std::abs(double(d[largest]) - m) / m;
  ASSERT_LT(rel, kRgbeBound) << rgb.x << " " << rgb.y << " " << rgb.z;
  for (int c = 0; c < 3; ++c) {
    ASSERT_LE(std::abs(double(d[c]) - double(rgb[c])), kRgbeBound * m)
        << "channel " << c << " of " << rgb.x << " " << rgb.y << " " << rgb.z;
  }
}

TEST(Schema, RgbeRelativeErrorOfTheLargestChannelIsBelow2ToTheMinus8) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> log10(-10.0, 10.0);
  auto draw = [&] { return float(std::pow(10.0, log10(rng))); };
  double worst = 0;
  for (int i = 0; i < 1000000; ++i) {
    Vec3f rgb;
    switch (i % 4) {
      case 0:  // independent magnitudes
        rgb = {draw(), draw(), draw()};
        break;
      case 1: {  // one colour at one brightness, as photon powers are
        const float s = draw();
        rgb = {s, s * 0.8f, s * 0.3f};
        break;
      }
      case 2: {  // just above a power of two: the worst relative error
        const float p = std::ldexp(1.0f, int(rng() % 60) - 30);
        rgb = {p * (1.0f + float(rng() % 1000) * 1e-6f), p * 0.5f, 0.0f};
        break;
      }
      default: {  // just below a power of two: the mantissa rounds up to 256
        const float p = std::ldexp(1.0f, int(rng() % 60) - 30);
        rgb = {0.0f, p * (1.0f - float(rng() % 1000) * 1e-7f), p * 0.01f};
        break;
      }
    }
    ExpectRgbeWithinBound(rgb);
    if (HasFatalFailure()) return;
    uint8_t e[4];
    EncodeRgbe(rgb, e);
    const float m = MaxComponent(rgb);
    worst = std::max(worst, std::abs(double(MaxComponent(DecodeRgbe(e))) - m) / m);
  }
  // The bound is tight: halving it would fail (so 2^-9 is not a valid bound).
  EXPECT_GT(worst, kRgbeBound / 2);
}

TEST(Schema, RgbeZeroAndTinyValuesMapToZero) {
  uint8_t e[4] = {1, 2, 3, 4};
  EncodeRgbe({0, 0, 0}, e);
  EXPECT_EQ(e[0] | e[1] | e[2] | e[3], 0);
  EXPECT_TRUE(DecodeRgbe(e) == Vec3f(0, 0, 0));
  EncodeRgbe({1e-39f, 0, 0}, e);  // below the encoder's threshold of 1e-38
  EXPECT_EQ(e[3], 0);
  EXPECT_TRUE(DecodeRgbe(e) == Vec3f(0, 0, 0));
  const uint8_t zero_exponent[4] = {200, 100, 50, 0};
  EXPECT_TRUE(DecodeRgbe(zero_exponent) == Vec3f(0, 0, 0));
  // Negative and NaN channels store as zero beside a valid one.
  EncodeRgbe({2.0f, std::numeric_limits<float>::quiet_NaN(), -3.0f}, e);
  EXPECT_EQ(e[1], 0);
  EXPECT_EQ(e[2], 0);
  EXPECT_EQ(DecodeRgbe(e).x, 2.0f);
  // A zero channel beside a bright one stays zero.
  EncodeRgbe({0, 5.0f, 0}, e);
  const Vec3f d = DecodeRgbe(e);
  EXPECT_EQ(d.x, 0.0f);
  EXPECT_EQ(d.z, 0.0f);
}

TEST(Schema, RgbeKeepsItsBoundDownToItsThreshold) {
  // Between 1e-38 and 1e-36 the mantissa scale 2^(8-e) is beyond the float range.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> log10(-37.9, -35.0);
  for (int i = 0; i < 10000; ++i) {
    const float m = float(std::pow(10.0, log10(rng)));
    ExpectRgbeWithinBound({m, m * 0.5f, 0.0f});
    if (HasFatalFailure()) return;
  }
}

// ---------------------------------------------------------------------------------------------
// Directions and normals

// theta = acos(z) is quantized to 256 bins over [0, pi], phi = atan2(y, x) to 256 bins over
// [-pi, pi); decoding returns the bin centre, so |d theta| <= pi/512 and |d phi| <= pi/256. Going
// from the original to the decoded direction along its meridian (|d theta|) and then along the
// decoded parallel (sin(theta') |d phi| <= |d phi|) bounds the angle by pi/512 + pi/256 = 3 pi/512
// (1.05 degrees). The encoder works in float on a float vector whose length differs from 1 by a
// few 2^-24; near a pole that moves acos by up to sqrt(2 * 4 * 2^-24) = 7e-4 rad, the slack below.
constexpr double kDirectionBound = 3 * kPi / 512 + 7e-4;

TEST(Schema, DirectionQuantizationStaysWithinItsBinBound) {
  std::mt19937_64 rng(99);
  std::vector<Vec3f> dirs = SpecialDirections();
  for (int i = 0; i < 500000; ++i) dirs.push_back(RandomDirection(rng));
  double worst = 0;
  for (Vec3f d : dirs) {
    uint8_t theta, phi;
    EncodeDirection(d, &theta, &phi);
    const double err = AngleBetween(d, DecodeDirection(theta, phi));
    worst = std::max(worst, err);
    ASSERT_LE(err, kDirectionBound)
        << d.x << " " << d.y << " " << d.z << " -> " << int(theta) << " " << int(phi);
  }
  EXPECT_GT(worst, kPi / 512);  // the test reaches past the theta half-bin alone
}

TEST(Schema, DecodeDirectionReturnsUnitVectorsAtBinCentres) {
  for (int t = 0; t < 256; t += 5) {
    for (int p = 0; p < 256; p += 3) {
      const Vec3f d = DecodeDirection(uint8_t(t), uint8_t(p));
      EXPECT_NEAR(Length(d), 1.0f, 1e-6f);
      uint8_t t2, p2;
      EncodeDirection(d, &t2, &p2);  // a bin centre encodes to its own bin
      EXPECT_EQ(t2, t);
      EXPECT_EQ(p2, p);
    }
  }
}

// Octahedral coordinates are rounded to 1/32767, so each moves by at most h = 0.5/32767 and the
// point (u, v) by at most sqrt(2) h. The decoder maps (u, v) to p = (u, v, 1 - |u| - |v|) (folded
// below the equator, which is an isometry of the square's pieces) and normalizes; the Jacobian of
// p has spectral norm sqrt(3), and since |p|_1 = 1, |p|_2 >= 1/sqrt(3), so normalizing scales
// displacements by at most sqrt(3). The decoded normal is off by at most 3 sqrt(2) h = 6.5e-5,
// plus float rounding of a unit vector (a few 1e-7).
constexpr double kOctahedralBound = 3 * 1.41421356237 * 0.5 / 32767 + 1e-6;

TEST(Schema, OctahedralNormalsRoundTripWithinTheirBound) {
  std::mt19937_64 rng(7);
  std::vector<Vec3f> normals = SpecialDirections();
  for (int i = 0; i < 500000; ++i) normals.push_back(RandomDirection(rng));
  double worst = 0;
  for (Vec3f n : normals) {
    int16_t o[2];
    EncodeOctahedral(n, o);
    const Vec3f d = DecodeOctahedral(o);
    const Vec3f diff = d - Normalize(n);
    const double err = Length(diff);
    worst = std::max(worst, err);
    ASSERT_LE(err, kOctahedralBound) << n.x << " " << n.y << " " << n.z;
    ASSERT_NEAR(Length(d), 1.0f, 1e-6f);
  }
  EXPECT_LT(worst, 1e-4);
}

// Axis-aligned normals come with zeros of either sign (a normal flipped towards the photon turns
// 0 into -0). The sign of a zero must not change the code: the fold of the lower hemisphere takes
// -0 as positive, like +0.
TEST(Schema, OctahedralCodeIgnoresTheSignOfZeros) {
  const Vec3f axes[] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const Vec3f& a : axes) {
    for (float s : {1.0f, -1.0f}) {
      const Vec3f n = a * s;
      int16_t want[2];
      EncodeOctahedral({n.x == 0 ? 0.0f : n.x, n.y == 0 ? 0.0f : n.y, n.z == 0 ? 0.0f : n.z}, want);
      for (int signs = 0; signs < 8; ++signs) {
        auto zero_sign = [&](float c, int bit) {
          return c != 0 ? c : ((signs >> bit) & 1 ? -0.0f : 0.0f);
        };
        const Vec3f z{zero_sign(n.x, 0), zero_sign(n.y, 1), zero_sign(n.z, 2)};
        int16_t got[2];
        EncodeOctahedral(z, got);
        EXPECT_EQ(got[0], want[0]) << z.x << " " << z.y << " " << z.z;
        EXPECT_EQ(got[1], want[1]) << z.x << " " << z.y << " " << z.z;
        const Vec3f d = DecodeOctahedral(got);
        EXPECT_NEAR(Length(d - n), 0.0f, 1e-6f) << z.x << " " << z.y << " " << z.z;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Rooms

void ExpectInvalid(const Room& r, const std::string& message_part) {
  Status s = r.Validate();
  ASSERT_TRUE(s.IsCorruption()) << message_part << ": " << s.ToString();
  EXPECT_NE(s.message().find("room 3 (kitchen 3)"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(message_part), std::string::npos) << s.message();
}

TEST(Schema, RoomValidateAcceptsAValidRoom) {
  const Room r = SampleRoom();
  EXPECT_OK(r.Validate());
  EXPECT_EQ(r.SurfaceTriangleCount(), 13u);
  EXPECT_EQ(r.PortalOfTriangle(11), -1);
  EXPECT_EQ(r.PortalOfTriangle(12), 0);
  EXPECT_EQ(r.PortalOfTriangle(13), 0);
  EXPECT_EQ(r.PortalOfTriangle(14), 1);
  EXPECT_EQ(r.PortalOfTriangle(15), -1);
  EXPECT_EQ(r.PortalOfTriangle(UINT32_MAX), -1);
  EXPECT_OK(Room().Validate());  // an empty room is consistent
}

TEST(Schema, RoomValidateNamesTheFirstProblem) {
  {
    Room r = SampleRoom();
    r.triangles[4].v[1] = uint32_t(r.vertices.size());
    ExpectInvalid(r, "triangle 4 uses vertex 12 of 12");
  }
  {
    Room r = SampleRoom();
    r.triangles[0].v[2] = UINT32_MAX;
    ExpectInvalid(r, "triangle 0 uses vertex 4294967295");
  }
  {
    Room r = SampleRoom();
    r.triangle_material[15] = 3;
    ExpectInvalid(r, "triangle 15 uses material 3 of 3");
  }
  {
    Room r = SampleRoom();
    r.triangle_material.pop_back();
    ExpectInvalid(r, "15 triangle materials for 16 triangles");
  }
  {
    Room r = SampleRoom();
    r.portals[1].triangle_count = 3;  // 14, 15, 16: past the last triangle
    ExpectInvalid(r, "portal to room 9 runs past the last triangle");
  }
  {
    Room r = SampleRoom();
    r.portals[1].first_triangle = UINT32_MAX;  // would wrap in 32 bits
    ExpectInvalid(r, "portal to room 9 runs past the last triangle");
  }
  {
    Room r = SampleRoom();
    r.portals[0].triangle_count = 3;  // 12, 13, 14: 14 is a portal triangle, but of portal 1
    ExpectInvalid(r, "");
  }
  {
    Room r = SampleRoom();
    r.portals[1].first_triangle = 15;  // a surface triangle
    ExpectInvalid(r, "portal triangle 15 is not marked as a portal");
  }
  {
    Room r = SampleRoom();
    r.portals.pop_back();  // triangle 14 leads nowhere
    ExpectInvalid(r, "a portal triangle belongs to no portal");
  }
  {
    Room r = SampleRoom();
    r.triangle_material[3] = kPortalMaterial;
    ExpectInvalid(r, "a portal triangle belongs to no portal");
  }
  for (float bad : {1.0f, 1.5f, -0.01f, std::numeric_limits<float>::quiet_NaN(),
                    std::numeric_limits<float>::infinity()}) {
    for (int c = 0; c < 3; ++c) {
      Room r = SampleRoom();
      r.materials[1].albedo[c] = bad;
      ExpectInvalid(r, "material 'mirror' has albedo outside [0, 1)");
    }
  }
  {
    Room r = SampleRoom();
    r.materials[0].albedo = {0.999999f, 0.0f, 0.5f};  // just inside
    EXPECT_OK(r.Validate());
  }
}

// ---------------------------------------------------------------------------------------------
// Payload codecs

// Encodes a sample, checks it decodes to the same, and that every truncation and an appended byte
// are refused as malformed naming the record type.
template <typename T>
void CheckPayloadCodec(const char* type_name, const T& sample,
                       const std::function<void(const T&, std::string*)>& encode,
                       const std::function<Status(ByteView, T*)>& decode,
                       const std::function<void(const T&, const T&)>& expect_eq) {
  SCOPED_TRACE(type_name);
  std::string payload;
  encode(sample, &payload);
  T back{};
  ASSERT_OK(decode(payload, &back));
  expect_eq(sample, back);
  const std::string malformed = std::string(type_name) + " record payload is malformed";
  for (size_t n = 0; n < payload.size(); ++n) {
    T out{};
    Status s = decode(ByteView(payload.data(), n), &out);
    ASSERT_TRUE(s.IsCorruption()) << "truncated to " << n << ": " << s.ToString();
    EXPECT_NE(s.message().find(malformed), std::string::npos) << s.message();
  }
  T out{};
  Status s = decode(payload + '\0', &out);
  ASSERT_TRUE(s.IsCorruption()) << "one byte appended: " << s.ToString();
  EXPECT_NE(s.message().find(malformed), std::string::npos) << s.message();
}

TEST(Schema, EveryPayloadCodecRoundTripsAndRefusesTruncation) {
  CheckPayloadCodec<BuildingMeta>("building meta", SampleMeta(), EncodeBuildingMeta,
                                  DecodeBuildingMeta, ExpectMetaEq);
  // The room decoder validates after decoding; a truncated room may fail either way, but always
  // as corruption. Checked separately below with its own message.
  CheckPayloadCodec<RoomStats>(
      "room statistics", SampleStats(), EncodeRoomStats,
      [](ByteView p, RoomStats* s) { return DecodeRoomStats(p, s); }, ExpectStatsEq);
  CheckPayloadCodec<TraceConfig>(
      "trace configuration", SampleTraceConfig(), EncodeTraceConfig,
      [](ByteView p, TraceConfig* c) { return DecodeTraceConfig(p, c); },
      [](const TraceConfig& a, const TraceConfig& b) {
        EXPECT_EQ(a.seed, b.seed);
        EXPECT_EQ(a.photons_per_light, b.photons_per_light);
        EXPECT_EQ(a.max_bounces, b.max_bounces);
        EXPECT_EQ(a.pending_block_photons, b.pending_block_photons);
        EXPECT_EQ(a.portal_rows, b.portal_rows);
        EXPECT_EQ(a.next_sequence, b.next_sequence);
        EXPECT_EQ(a.impact_layout, b.impact_layout);
        EXPECT_EQ(a.impact_codec, b.impact_codec);
      });
  CheckPayloadCodec<EmissionProgress>(
      "emission progress", EmissionProgress{{0, 1, 250000, UINT32_MAX}}, EncodeEmissionProgress,
      DecodeEmissionProgress, [](const EmissionProgress& a, const EmissionProgress& b) {
        EXPECT_EQ(a.emitted, b.emitted);
      });
  CheckPayloadCodec<std::vector<VisibleLight>>(
      "light visibility", SampleVisibleLights(), EncodeLightVisibility,
      [](ByteView p, std::vector<VisibleLight>* v) { return DecodeLightVisibility(p, v); },
      [](const std::vector<VisibleLight>& a, const std::vector<VisibleLight>& b) {
        ASSERT_EQ(a.size(), b.size());
        for (size_t i = 0; i < a.size(); ++i) {
          EXPECT_EQ(a[i].room, b[i].room);
          EXPECT_TRUE(a[i].room_origin == b[i].room_origin);
          ExpectLightEq(a[i].light, b[i].light);
        }
      });
  CheckPayloadCodec<View>("view", SampleView(), EncodeView, DecodeView, ExpectViewEq);
  CheckPayloadCodec<RoomFacts>("room facts", FactsOfRoom(SampleRoom()), EncodeRoomFacts,
                               [](ByteView p, RoomFacts* f) { return DecodeRoomFacts(p, f); },
                               [](const RoomFacts& a, const RoomFacts& b) { EXPECT_TRUE(a == b); });
}

// What the plan reads instead of the geometry, counted from the sample room by hand: its lights,
// its portals in order, and its mirror and reflecting triangles.
TEST(Schema, FactsOfRoomCountWhatThePlanNeeds) {
  Room r = SampleRoom();
  RoomFacts f = FactsOfRoom(r);
  EXPECT_EQ(f.id, r.id);
  EXPECT_EQ(f.name, r.name);
  EXPECT_EQ(f.lights, r.lights.size());
  uint32_t emitting = 0;
  for (const Light& l : r.lights) emitting += MaxComponent(l.power) > 0 ? 1 : 0;
  EXPECT_EQ(f.emitting_lights, emitting);
  ASSERT_EQ(f.portal_neighbours.size(), r.portals.size());
  for (size_t i = 0; i < r.portals.size(); ++i) {
    EXPECT_EQ(f.portal_neighbours[i], r.portals[i].neighbour);
  }
  uint64_t mirrors = 0;
  bool reflects = false;
  for (uint16_t m : r.triangle_material) {
    if (m == kPortalMaterial) continue;
    mirrors += r.materials[m].kind == MaterialKind::kMirror ? 1 : 0;
    reflects |= MaxComponent(r.materials[m].albedo) > 0;
  }
  EXPECT_EQ(f.mirror_triangles, mirrors);
  EXPECT_EQ(f.reflects, reflects);
  // Every material black: nothing reflects, not even a mirror.
  for (Material& m : r.materials) m.albedo = {0, 0, 0};
  f = FactsOfRoom(r);
  EXPECT_FALSE(f.reflects);
  EXPECT_FALSE(f.reflecting_mirror);
  EXPECT_EQ(f.mirror_triangles, mirrors);
  // A reflecting mirror triangle.
  r.materials[0] = Material{MaterialKind::kMirror, {0.9f, 0.9f, 0.9f}, {0, 0, 0}, "mirror"};
  for (uint16_t& m : r.triangle_material) {
    if (m != kPortalMaterial) m = 0;
  }
  f = FactsOfRoom(r);
  EXPECT_TRUE(f.reflects);
  EXPECT_TRUE(f.reflecting_mirror);
  EXPECT_EQ(f.mirror_triangles, r.SurfaceTriangleCount());
  // Facts that contradict themselves are refused: more emitting lights than lights, a reflecting
  // mirror without mirror triangles, unknown flag bits.
  std::string p;
  RoomFacts bad = f;
  bad.emitting_lights = bad.lights + 1;
  EncodeRoomFacts(bad, &p);
  RoomFacts out;
  EXPECT_TRUE(DecodeRoomFacts(p, &out).IsCorruption());
  bad = f;
  bad.mirror_triangles = 0;
  p.clear();
  EncodeRoomFacts(bad, &p);
  EXPECT_TRUE(DecodeRoomFacts(p, &out).IsCorruption());
  p.clear();
  EncodeRoomFacts(f, &p);
  const size_t flags_at = 4 + 4 + f.name.size() + 4 + 4 + 8;
  ASSERT_EQ(uint8_t(p[flags_at]), 3u);
  p[flags_at] = char(7);
  EXPECT_TRUE(DecodeRoomFacts(p, &out).IsCorruption());
}

TEST(Schema, EmptyListsRoundTrip) {
  std::string p;
  EncodeEmissionProgress(EmissionProgress{}, &p);
  EmissionProgress e{{1, 2}};
  ASSERT_OK(DecodeEmissionProgress(p, &e));
  EXPECT_TRUE(e.emitted.empty());
  p.clear();
  EncodeLightVisibility({}, &p);
  std::vector<VisibleLight> v(2);
  ASSERT_OK(DecodeLightVisibility(p, &v));
  EXPECT_TRUE(v.empty());
  p.clear();
  EncodeRoomStats(RoomStats(), &p);
  RoomStats s = SampleStats();
  ASSERT_OK(DecodeRoomStats(p, &s));
  ExpectStatsEq(s, RoomStats());
}

TEST(Schema, RoomPayloadRoundTripsAndRefusesDamage) {
  const Room room = SampleRoom();
  std::string payload;
  EncodeRoom(room, &payload);
  Room back;
  ASSERT_OK(DecodeRoom(payload, &back));
  ExpectRoomEq(room, back);
  for (size_t n = 0; n < payload.size(); ++n) {
    Room out;
    Status s = DecodeRoom(ByteView(payload.data(), n), &out);
    ASSERT_TRUE(s.IsCorruption()) << "truncated to " << n << ": " << s.ToString();
  }
  Room out;
  EXPECT_TRUE(DecodeRoom(payload + '\0', &out).IsCorruption());

  // A room that decodes but is inconsistent is refused by validation.
  Room bad = SampleRoom();
  bad.triangles[2].v[0] = 99;
  payload.clear();
  EncodeRoom(bad, &payload);
  Status s = DecodeRoom(payload, &out);
  ASSERT_TRUE(s.IsCorruption());
  EXPECT_NE(s.message().find("uses vertex 99"), std::string::npos) << s.message();

  // Unknown material and light kinds (material kind 2 is an opening to the outside).
  Room odd = SampleRoom();
  odd.materials[0].kind = MaterialKind(3);
  payload.clear();
  EncodeRoom(odd, &payload);
  s = DecodeRoom(payload, &out);
  EXPECT_TRUE(s.IsCorruption());
  EXPECT_NE(s.message().find("room record payload is malformed"), std::string::npos) << s.message();
  odd = SampleRoom();
  odd.lights[1].kind = LightKind(2);
  payload.clear();
  EncodeRoom(odd, &payload);
  EXPECT_TRUE(DecodeRoom(payload, &out).IsCorruption());

  // Counts far beyond the bytes present are refused before anything is allocated for them.
  std::string huge;
  ByteWriter w(&huge);
  w.U32(1);
  w.String("r");
  w.U32(0);
  w.F64(0);
  w.F64(0);
  w.F64(0);
  w.U32(0);           // vertices
  w.U32(0);           // triangles
  w.U32(0);           // triangle materials
  w.U32(UINT32_MAX);  // materials
  EXPECT_TRUE(DecodeRoom(huge, &out).IsCorruption());
}

// Format 2 narrows a small room's vertex indices to u16; format 1 (every index u32) still reads.
TEST(Schema, RoomVerticesAreColumnsIndicesNarrowDifferencesAndEarlierVersionsStillRead) {
  const Room room = SampleRoom();
  ASSERT_TRUE(NarrowVertexIndices(room.vertices.size()));
  std::string v4;
  EncodeRoom(room, &v4);
  // Format 4 stores the vertices as columns: every x, then every y, then every z.
  const size_t vertices_at = 4 + 4 + room.name.size() + 4 + 24 + 4;
  const size_t nv = room.vertices.size();
  for (size_t i = 0; i < nv; ++i) {
    for (size_t k = 0; k < 3; ++k) {
      float stored;
      std::memcpy(&stored, v4.data() + vertices_at + (k * nv + i) * sizeof(float), sizeof(float));
      EXPECT_EQ(stored, room.vertices[i][int(k)]) << i << " " << k;
    }
  }
  // Format 3: the same with the vertices as they lie in memory.
  std::string v3 = v4.substr(0, vertices_at);
  v3.append(reinterpret_cast<const char*>(room.vertices.data()), nv * sizeof(Vec3f));
  v3.append(v4.substr(vertices_at + nv * sizeof(Vec3f)));
  ASSERT_EQ(v3.size(), v4.size());
  const size_t at = vertices_at + nv * sizeof(Vec3f);
  const size_t n = room.triangles.size();
  // Format 3: u16 differences, each index less the one before (the first less 0), modulo 2^16.
  uint16_t last = 0;
  for (size_t i = 0; i < 3 * n; ++i) {
    const uint16_t index = uint16_t(room.triangles[i / 3].v[i % 3]);
    uint16_t stored;
    std::memcpy(&stored, v3.data() + at + 4 + 2 * i, 2);
    EXPECT_EQ(stored, uint16_t(index - last)) << i;
    last = index;
  }
  // The same payload as format 2 wrote it (plain u16 indices) and as format 1 did (plain u32).
  std::string v2 = v3.substr(0, at + 4), v1 = v3.substr(0, at + 4);
  for (const Triangle& t : room.triangles) {
    for (uint32_t v : t.v) {
      const uint16_t narrow = uint16_t(v);
      v2.append(reinterpret_cast<const char*>(&narrow), 2);
    }
  }
  v1.append(reinterpret_cast<const char*>(room.triangles.data()), n * sizeof(Triangle));
  v2.append(v3.substr(at + 4 + n * 6));
  v1.append(v3.substr(at + 4 + n * 6));
  EXPECT_EQ(v2.size(), v3.size());
  EXPECT_EQ(v1.size(), v3.size() + n * 6);

  Room back;
  ASSERT_OK(DecodeRoom(v4, &back));
  ExpectRoomEq(room, back);
  back = Room();
  ASSERT_OK(DecodeRoom(v3, &back, 3));
  ExpectRoomEq(room, back);
  back = Room();
  ASSERT_OK(DecodeRoom(v2, &back, 2));
  ExpectRoomEq(room, back);
  back = Room();
  ASSERT_OK(DecodeRoom(v1, &back, 1));
  ExpectRoomEq(room, back);
  // Read at the wrong width, neither parses.
  EXPECT_TRUE(DecodeRoom(v1, &back, 2).IsCorruption());
  EXPECT_TRUE(DecodeRoom(v2, &back, 1).IsCorruption());

  // An index the encoder cannot narrow stays out of range: the room is refused, not wrapped
  // around to vertex 70,000 - 65,536 = 4464 or to any valid vertex.
  Room bad = SampleRoom();
  bad.triangles[3].v[1] = 70000;
  std::string payload;
  EncodeRoom(bad, &payload);
  Status s = DecodeRoom(payload, &back);
  ASSERT_TRUE(s.IsCorruption());
  EXPECT_NE(s.message().find("uses vertex 65535"), std::string::npos) << s.message();
}

TEST(Schema, RoomOf65536VerticesKeepsU32Indices) {
  Room room = SampleRoom();
  const size_t base = room.vertices.size();
  while (room.vertices.size() < 65536) {
    const float x = float(room.vertices.size() % 1000) * 0.001f;
    const float z = float(room.vertices.size() / 1000) * 0.001f;
    room.vertices.push_back({x, 1.5f, z});
  }
  ASSERT_FALSE(NarrowVertexIndices(room.vertices.size()));
  // A surface triangle on the new vertices, with an index no u16 holds.
  room.triangles.push_back({{uint32_t(base), uint32_t(base) + 1, 65535}});
  room.triangle_material.push_back(0);
  std::string payload;
  EncodeRoom(room, &payload);
  Room back;
  ASSERT_OK(DecodeRoom(payload, &back));
  ExpectRoomEq(room, back);
  EXPECT_EQ(back.triangles.back().v[2], 65535u);
}

TEST(Schema, LightVisibilityRefusesUnknownKindsAndHugeCounts) {
  std::vector<VisibleLight> v = SampleVisibleLights();
  v[1].light.kind = LightKind(9);
  std::string p;
  EncodeLightVisibility(v, &p);
  std::vector<VisibleLight> out;
  EXPECT_TRUE(DecodeLightVisibility(p, &out).IsCorruption());
  p.clear();
  ByteWriter(&p).U32(UINT32_MAX);
  EXPECT_TRUE(DecodeLightVisibility(p, &out).IsCorruption());
}

TEST(Schema, RoomStatsRefusesAnotherHistogramSize) {
  std::string p;
  EncodeRoomStats(SampleStats(), &p);
  const size_t at = 8 * 8 + 3 * 8;  // after the counters and the stored power
  uint32_t n;
  std::memcpy(&n, p.data() + at, 4);
  ASSERT_EQ(n, uint32_t(kBounceHistogramSize));
  n = kBounceHistogramSize + 1;
  std::memcpy(p.data() + at, &n, 4);
  RoomStats s;
  EXPECT_TRUE(DecodeRoomStats(p, &s).IsCorruption());
}

TEST(Schema, RoomStatsNeighbourKeepsOrderAndAddSumsEverything) {
  RoomStats s;
  s.Neighbour(7).photons_in = 1;
  s.Neighbour(3).photons_in = 2;
  s.Neighbour(11).photons_in = 3;
  s.Neighbour(3).photons_out += 5;  // found, not inserted again
  ASSERT_EQ(s.neighbours.size(), 3u);
  EXPECT_EQ(s.neighbours[0].room, 3u);
  EXPECT_EQ(s.neighbours[0].photons_in, 2u);
  EXPECT_EQ(s.neighbours[0].photons_out, 5u);
  EXPECT_EQ(s.neighbours[1].room, 7u);
  EXPECT_EQ(s.neighbours[2].room, 11u);

  RoomStats total = SampleStats();
  total.Add(s);
  total.Add(SampleStats());
  const RoomStats one = SampleStats();
  EXPECT_EQ(total.loads, 2 * one.loads);
  EXPECT_EQ(total.emitted_paths, 2 * one.emitted_paths);
  EXPECT_EQ(total.photons_in, 2 * one.photons_in);
  EXPECT_EQ(total.photons_out, 2 * one.photons_out);
  EXPECT_EQ(total.impacts, 2 * one.impacts);
  EXPECT_EQ(total.absorbed_paths, 2 * one.absorbed_paths);
  EXPECT_EQ(total.escaped_paths, 2 * one.escaped_paths);
  EXPECT_EQ(total.capped_paths, 2 * one.capped_paths);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(total.stored_power[c], 2 * one.stored_power[c]);
  for (int i = 0; i < kBounceHistogramSize; ++i) {
    EXPECT_EQ(total.bounce_histogram[i], 2 * one.bounce_histogram[i]);
  }
  // Rooms 2, 5, 9 from the samples and 3, 7, 11 from s, merged in order.
  std::vector<uint32_t> rooms;
  for (const NeighbourFlow& f : total.neighbours) rooms.push_back(f.room);
  EXPECT_EQ(rooms, (std::vector<uint32_t>{2, 3, 5, 7, 9, 11}));
  EXPECT_EQ(total.Neighbour(5).photons_in, 66u);
  EXPECT_EQ(total.Neighbour(5).photons_out, 88u);
  EXPECT_EQ(total.Neighbour(3).photons_out, 5u);
}

TEST(Schema, PhotonMapPayloadIsHeaderThenNodes) {
  PhotonMapHeader h;
  h.count = 3;
  h.frame = SampleFrame();
  h.flags = kMapConsumedImpacts;
  const PhotonNode nodes[3] = {SampleNode(0), SampleNode(1), SampleNode(2)};
  std::string p;
  EncodePhotonMap(h, nodes, &p);
  ASSERT_EQ(p.size(), sizeof(PhotonMapHeader) + 3 * sizeof(PhotonNode));
  EXPECT_EQ(0, std::memcmp(p.data(), &h, sizeof(h)));
  EXPECT_EQ(0, std::memcmp(p.data() + sizeof(h), nodes, sizeof(nodes)));
}

// A grid's cells lie in a buffer of its own: a decoded grid keeps the payload it was decoded
// from, a built one is laid out into it. Both ways the cells read back as given, a copy of a grid
// does not share its cells, and the cells handed out stay where they were.
TEST(RoomGridRecord, CellsRoundTripAndAreOwnedByEachGrid) {
  RoomGrid g;
  g.room = 4;
  g.triangle_count = 3;
  g.geometry_hash = 0x1234;
  g.bounds_lo = {0, 0, 0};
  g.bounds_hi = {1, 2, 3};
  g.resolution[0] = 2;
  const std::vector<uint32_t> offsets = {0, 2, 3}, indices = {0, 2, 1};
  g.SetCells(offsets, indices);
  auto equal = [](auto a, const std::vector<uint32_t>& b) {
    return std::equal(a.begin(), a.end(), b.begin(), b.end());
  };
  ASSERT_EQ(g.index_bytes(), 2u);
  EXPECT_TRUE(equal(std::as_const(g).cell_offsets(), offsets));
  EXPECT_TRUE(equal(std::as_const(g).triangle_indices<uint16_t>(), indices));

  std::string payload;
  EncodeRoomGrid(g, &payload);
  for (bool in_place : {false, true}) {
    RoomGrid d;
    DecodeScratch bytes(payload.begin(), payload.end());
    ASSERT_OK(in_place ? DecodeRoomGrid(&bytes, &d) : DecodeRoomGrid(ByteView(payload), &d));
    if (in_place) {
      EXPECT_TRUE(bytes.empty());  // taken as the grid's buffer
    }
    EXPECT_EQ(d.room, 4u);
    EXPECT_EQ(d.geometry_hash, 0x1234u);
    EXPECT_EQ(d.resolution[0], 2u);
    EXPECT_TRUE(equal(std::as_const(d).cell_offsets(), offsets));
    EXPECT_TRUE(equal(std::as_const(d).triangle_indices<uint16_t>(), indices));
    RoomGrid copy = d;
    copy.triangle_indices<uint16_t>()[0] = 2;
    EXPECT_EQ(d.triangle_index(0), 0u);
    const uint16_t* first = std::as_const(d).triangle_indices<uint16_t>().data();
    const DecodeScratch cells = d.ReleaseCells();
    EXPECT_TRUE(d.cell_offsets().empty() && d.reference_count() == 0);
    EXPECT_GE(reinterpret_cast<const uint8_t*>(first), cells.data());
    EXPECT_EQ(first[1], 2u);
  }
  // A payload whose cells do not add up is refused and leaves no cells behind.
  RoomGrid bad;
  std::string cut = payload.substr(0, payload.size() - 4);
  EXPECT_TRUE(DecodeRoomGrid(ByteView(cut), &bad).IsCorruption());
  EXPECT_TRUE(bad.cell_offsets().empty() && bad.reference_count() == 0);
}

// Format 2 narrows the triangle indices of a grid of fewer than 65,536 triangles to u16; format 1
// (every index u32) still reads; a larger room's grid keeps u32.
TEST(RoomGridRecord, CellsAreNarrowDifferencesAndVersions1And2StillRead) {
  RoomGrid g;
  g.room = 4;
  g.triangle_count = 3;
  g.bounds_hi = {1, 1, 1};
  g.resolution[0] = 2;
  const std::vector<uint32_t> offsets = {0, 2, 3}, indices = {0, 2, 1};
  g.SetCells(offsets, indices);
  std::string v3;
  EncodeRoomGrid(g, &v3);
  // Format 3 stores each offset and each index less the one before it, modulo the width.
  const size_t cells_at = v3.size() - indices.size() * 2 - 4 - offsets.size() * 4;
  std::vector<uint32_t> stored_offsets(offsets.size());
  std::memcpy(stored_offsets.data(), v3.data() + cells_at, offsets.size() * 4);
  EXPECT_EQ(stored_offsets, (std::vector<uint32_t>{0, 2, 1}));
  std::vector<uint16_t> stored_indices(indices.size());
  std::memcpy(stored_indices.data(), v3.data() + v3.size() - indices.size() * 2,
              indices.size() * 2);
  EXPECT_EQ(stored_indices, (std::vector<uint16_t>{0, 2, 0xFFFF}));
  // Format 2's payload: the values themselves; format 1's: the same, with the indices as u32.
  std::string v2 = v3.substr(0, cells_at);
  v2.append(reinterpret_cast<const char*>(offsets.data()), offsets.size() * 4);
  v2.append(v3.substr(cells_at + offsets.size() * 4, 4));
  std::string v1 = v2;
  for (uint32_t i : indices) {
    const uint16_t narrow = uint16_t(i);
    v2.append(reinterpret_cast<const char*>(&narrow), 2);
  }
  v1.append(reinterpret_cast<const char*>(indices.data()), indices.size() * 4);
  RoomGrid d;
  for (const auto& [payload, version] :
       {std::pair<const std::string&, uint16_t>{v3, 3}, {v2, 2}, {v1, 1}}) {
    ASSERT_OK(DecodeRoomGrid(ByteView(payload), &d, version));
    EXPECT_EQ(d.index_bytes(), version == 1 ? 4u : 2u);
    for (size_t i = 0; i < offsets.size(); ++i) EXPECT_EQ(d.cell_offsets()[i], offsets[i]) << i;
    for (size_t i = 0; i < indices.size(); ++i) EXPECT_EQ(d.triangle_index(i), indices[i]) << i;
    std::string again;
    EncodeRoomGrid(d, &again);  // written back as format 3
    EXPECT_EQ(again, v3) << "version " << version;
  }
  EXPECT_TRUE(DecodeRoomGrid(ByteView(v1), &d, 2).IsCorruption());

  // An index no u16 holds is refused as out of range, not wrapped around.
  RoomGrid wild = g;
  std::vector<uint32_t> out_of_range = indices;
  out_of_range[1] = 70000;
  wild.SetCells(offsets, out_of_range);
  std::string payload;
  EncodeRoomGrid(wild, &payload);
  Status s = DecodeRoomGrid(ByteView(payload), &d);
  ASSERT_TRUE(s.IsCorruption());
  EXPECT_NE(s.message().find("triangle index 65535 of 3"), std::string::npos) << s.ToString();

  RoomGrid large = g;
  large.triangle_count = 65536;
  const std::vector<uint32_t> wide = {0, 65535, 40000};
  large.SetCells(offsets, wide);
  EXPECT_EQ(large.index_bytes(), 4u);
  payload.clear();
  EncodeRoomGrid(large, &payload);
  EXPECT_EQ(payload.size(), v2.size() + wide.size() * 2);
  ASSERT_OK(DecodeRoomGrid(ByteView(payload), &d));
  EXPECT_EQ(d.index_bytes(), 4u);
  for (size_t i = 0; i < wide.size(); ++i) EXPECT_EQ(d.triangle_index(i), wide[i]) << i;
}

}  // namespace
}  // namespace cellar
