// IntensityTable (schema/intensity_table.h): its total against quadrature, its sampling against
// the distribution it samples, its frame, the colour conventions, and the goniometric light in
// the room and light-visibility records.
#include "schema/intensity_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/math.h"
#include "schema/room.h"
#include "schema/room_codec.h"
#include "schema/trace_records.h"
#include "tests/schema/sample_records.h"
#include "tests/support/status_matchers.h"

namespace cellar {
namespace {

constexpr double kDeg = kPi / 180;

// A table of strong theta and phi dependence, symmetric about no plane (so that a mirrored or
// rotated frame or draw shows), zero beyond 90.
std::shared_ptr<const IntensityTable> Table() {
  const std::vector<float> theta = {0, 20, 40, 65, 90};
  const std::vector<float> phi = {0, 60, 90, 180, 270, 300, 360};
  const float planes[7][5] = {{900, 850, 600, 200, 0}, {900, 700, 450, 120, 0},
                              {900, 650, 300, 60, 0},  {900, 800, 700, 400, 0},
                              {900, 500, 200, 30, 0},  {900, 600, 350, 90, 0},
                              {900, 850, 600, 200, 0}};
  std::vector<float> candela;
  for (const auto& p : planes) candela.insert(candela.end(), p, p + 5);
  std::shared_ptr<const IntensityTable> t;
  EXPECT_OK(IntensityTable::Make(theta, phi, candela, &t));
  return t;
}

// The integral of IntensityAt sin(theta) over [t0, t1] x [p0, p1] (degrees), by the midpoint
// rule on a grid of m x m: the integrand is smooth inside a cell (bilinear in cos theta and phi,
// times sin theta), so the error is O(h^2) relative: 1e-5 at 64 points a cell of 25 degrees,
// 16 times less at 256.
double Integral(const IntensityTable& t, double t0, double t1, double p0, double p1, int m) {
  double sum = 0;
  const double ht = (t1 - t0) / m, hp = (p1 - p0) / m;
  for (int i = 0; i < m; ++i) {
    const double th = t0 + (i + 0.5) * ht;
    for (int j = 0; j < m; ++j) {
      sum += t.IntensityAt(th, p0 + (j + 0.5) * hp) * std::sin(th * kDeg);
    }
  }
  return sum * ht * hp * kDeg * kDeg;
}

TEST(IntensityTable, TotalIsTheIntegralOverTheSphere) {
  auto t = Table();
  double q = 0;
  const auto& th = t->theta_deg();
  const auto& ph = t->phi_deg();
  for (size_t a = 0; a + 1 < th.size(); ++a) {
    for (size_t b = 0; b + 1 < ph.size(); ++b) q += Integral(*t, th[a], th[a + 1], ph[b], ph[b + 1], 256);
  }
  EXPECT_NEAR(t->total() / q, 1, 1e-5);
  // An isotropic table of 1 cd integrates to 4 pi exactly (up to rounding).
  std::shared_ptr<const IntensityTable> iso;
  ASSERT_OK(IntensityTable::Make({0, 180}, {0, 360}, {1, 1, 1, 1}, &iso));
  EXPECT_NEAR(iso->total(), 4 * kPi, 1e-12);
}

TEST(IntensityTable, IntensityIsTheTableAtItsAnglesAndFollowsTheFrame) {
  auto t = Table();
  EXPECT_FLOAT_EQ(t->IntensityAt(40, 90), 300);
  EXPECT_FLOAT_EQ(t->IntensityAt(65, 180), 400);
  // Between the angles: linear in cos theta.
  const double f = (std::cos(20 * kDeg) - std::cos(30 * kDeg)) / (std::cos(20 * kDeg) - std::cos(40 * kDeg));
  EXPECT_NEAR(t->IntensityAt(30, 60), (1 - f) * 700 + f * 450, 1e-3);
  EXPECT_NEAR(t->IntensityAt(30, 75), 0.5 * ((1 - f) * 700 + f * 450) + 0.5 * ((1 - f) * 650 + f * 300), 1e-3);
  EXPECT_EQ(t->IntensityAt(120, 0), 0);  // beyond the last vertical angle
  // Aim straight down, C0 along +x: C90 is +y (Cross(C0, aim)), seen from above counter-clockwise.
  const Vec3f c0{1, 0, 0}, aim{0, 0, -1};
  EXPECT_TRUE(Cross(c0, aim) == Vec3f(0, 1, 0));
  const float s = float(std::sin(40 * kDeg)), c = float(std::cos(40 * kDeg));
  EXPECT_NEAR(t->Intensity(WorldToLuminaire({0, s, -c}, c0, aim)), 300, 0.05);
  EXPECT_NEAR(t->Intensity(WorldToLuminaire({0, -s, -c}, c0, aim)), 200, 0.05);  // C270
  EXPECT_NEAR(t->Intensity(WorldToLuminaire({-s, 0, -c}, c0, aim)), 700, 0.05);
  const Vec3f w = LuminaireToWorld({0.3f, -0.4f, 0.866f}, c0, aim);
  const Vec3f back = WorldToLuminaire(w, c0, aim);
  EXPECT_NEAR(back.x, 0.3f, 1e-6);
  EXPECT_NEAR(back.y, -0.4f, 1e-6);
  EXPECT_NEAR(back.z, 0.866f, 1e-6);
}

// N directions drawn; every table cell cut into 2 x 2 bins (so the draw inside a cell is tested
// as well as the choice of cell). A bin's count is Binomial(N, p), p its quadrature integral over
// the total: each within 5 sigma (+1 for the discreteness of a count), about 1e-4 for all bins
// together to fail by chance were the draws truly random; the seed is fixed.
TEST(IntensityTable, SamplesFollowTheIntensity) {
  auto t = Table();
  const auto& th = t->theta_deg();
  const auto& ph = t->phi_deg();
  constexpr int kN = 400000;
  const size_t nt = (th.size() - 1) * 2, np = (ph.size() - 1) * 2;
  std::vector<double> edges_t, edges_p;
  for (size_t a = 0; a + 1 < th.size(); ++a) edges_t.push_back(th[a]), edges_t.push_back(0.5 * (th[a] + th[a + 1]));
  edges_t.push_back(th.back());
  for (size_t b = 0; b + 1 < ph.size(); ++b) edges_p.push_back(ph[b]), edges_p.push_back(0.5 * (ph[b] + ph[b + 1]));
  edges_p.push_back(ph.back());
  std::vector<int> count(nt * np, 0);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  int beyond = 0;
  for (int i = 0; i < kN; ++i) {
    const Vec3f d = t->Sample(u(rng), u(rng), u(rng));
    ASSERT_NEAR(Length(d), 1, 1e-5);
    const double theta = std::acos(std::clamp(double(d.z), -1.0, 1.0)) / kDeg;
    double phi = std::atan2(double(d.y), double(d.x)) / kDeg;
    if (phi < 0) phi += 360;
    if (theta > th.back() + 1e-3) {
      ++beyond;
      continue;
    }
    const size_t a = std::min(nt - 1, size_t(std::upper_bound(edges_t.begin(), edges_t.end(), theta) - edges_t.begin()) - 1);
    const size_t b = std::min(np - 1, size_t(std::upper_bound(edges_p.begin(), edges_p.end(), phi) - edges_p.begin()) - 1);
    ++count[b * nt + a];
  }
  EXPECT_EQ(beyond, 0) << "no direction where the intensity is 0";
  for (size_t b = 0; b < np; ++b) {
    for (size_t a = 0; a < nt; ++a) {
      const double p = Integral(*t, edges_t[a], edges_t[a + 1], edges_p[b], edges_p[b + 1], 32) /
                       t->total();
      const double mean = kN * p, sigma = std::sqrt(kN * p * (1 - p));
      EXPECT_NEAR(count[b * nt + a], mean, 5 * sigma + 1) << "theta bin " << a << " phi bin " << b;
    }
  }
}

TEST(IntensityTable, MakeNamesTheProblem) {
  std::shared_ptr<const IntensityTable> t;
  EXPECT_TRUE(IntensityTable::Make({0}, {0, 360}, {1, 1}, &t).code() == StatusCode::kInvalidArgument);
  EXPECT_TRUE(IntensityTable::Make({0, 90}, {0, 180}, {1, 1, 1, 1}, &t).code() == StatusCode::kInvalidArgument);
  EXPECT_TRUE(IntensityTable::Make({90, 0}, {0, 360}, {1, 1, 1, 1}, &t).code() == StatusCode::kInvalidArgument);
  EXPECT_TRUE(IntensityTable::Make({0, 90}, {0, 360}, {1, -1, 1, -1}, &t).code() == StatusCode::kInvalidArgument);
  EXPECT_TRUE(IntensityTable::Make({0, 90}, {0, 360}, {1, 1, 2, 1}, &t).code() == StatusCode::kInvalidArgument);
  EXPECT_TRUE(IntensityTable::Make({0, 90}, {0, 360}, {0, 0, 0, 0}, &t).code() == StatusCode::kInvalidArgument);
  EXPECT_TRUE(IntensityTable::Make({0, 90}, {0, 360}, {1, 1, 1}, &t).code() == StatusCode::kInvalidArgument);
  Status s = IntensityTable::Make({0, 90}, {0, 360}, {1, NAN, 1, NAN}, &t);
  EXPECT_NE(s.message().find("not finite"), std::string::npos) << s.ToString();
}

TEST(IntensityTable, BlackBodyColoursHaveLuminanceOneAndTheirTemperature) {
  for (double k : {1700.0, 2700.0, 3000.0, 4000.0, 5000.0, 6504.0, 10000.0, 25000.0}) {
    const Vec3f c = BlackBodyRgb(k);
    EXPECT_NEAR(LuminousFlux(c) / kLumensPerWatt, 1, 1e-6) << k;
    EXPECT_GE(std::min({c.x, c.y, c.z}), 0) << k;
  }
  // Warm light is red before blue, daylight about white.
  const Vec3f warm = BlackBodyRgb(3000);
  EXPECT_GT(warm.x, warm.y);
  EXPECT_GT(warm.y, warm.z);
  // CIE illuminant A is a black body at 2856 K, chromaticity (0.44757, 0.40745): back to xy
  // through the sRGB matrix, within the cubic fit's accuracy (about 1e-4 in x and y).
  const Vec3f a = BlackBodyRgb(2856);
  const double X = 0.4124564 * a.x + 0.3575761 * a.y + 0.1804375 * a.z;
  const double Y = 0.2126729 * a.x + 0.7151522 * a.y + 0.0721750 * a.z;
  const double Z = 0.0193339 * a.x + 0.1191920 * a.y + 0.9503041 * a.z;
  EXPECT_NEAR(X / (X + Y + Z), 0.44757, 5e-4);
  EXPECT_NEAR(Y / (X + Y + Z), 0.40745, 5e-4);
  // McCamy's formula, within 1% of the locus' temperature (its own error is a few kelvin there).
  for (double k : {2700.0, 3000.0, 3500.0, 4000.0, 5000.0, 6500.0, 8000.0}) {
    EXPECT_NEAR(CorrelatedColourTemperature(BlackBodyRgb(k)) / k, 1, 0.01) << k;
  }
  EXPECT_NEAR(CorrelatedColourTemperature({1, 1, 1}), 6504, 30);
  EXPECT_EQ(CorrelatedColourTemperature({0, 0, 0}), 0);
}

Light GoniometricLight(uint32_t id) {
  Light l;
  l.id = id;
  l.kind = LightKind::kGoniometric;
  l.position = {2, 1.5f, 2.9f};
  l.edge_u = {1, 0, 0};
  l.edge_v = {0, 0, -1};
  l.power = {5, 4.5f, 3.25f};
  l.intensity = Table();
  return l;
}

// Room format 5 stores the table after the light; format 4 (and light visibility 1) has no such
// kind and refuses it as malformed.
TEST(IntensityTable, GoniometricLightsRoundTripInRoomsAndLightVisibility) {
  Room room = SampleRoom();
  room.lights.push_back(GoniometricLight(6));
  ASSERT_OK(room.Validate());
  std::string p;
  EncodeRoom(room, &p);
  Room out;
  ASSERT_OK(DecodeRoom(p, &out));
  ExpectRoomEq(room, out);
  ASSERT_TRUE(out.lights[2].intensity);
  EXPECT_TRUE(*out.lights[2].intensity == *room.lights[2].intensity);
  EXPECT_DOUBLE_EQ(out.lights[2].intensity->total(), room.lights[2].intensity->total());
  EXPECT_TRUE(DecodeRoom(p, &out, 4).IsCorruption());
  for (size_t cut = 1; cut < 200; cut += 7) {
    EXPECT_FALSE(DecodeRoom(ByteView(p.data(), p.size() - cut), &out).ok()) << cut;
  }
  std::vector<VisibleLight> v = {VisibleLight{3, {1, 2, 3}, GoniometricLight(6)}};
  p.clear();
  EncodeLightVisibility(v, &p);
  std::vector<VisibleLight> vout;
  ASSERT_OK(DecodeLightVisibility(p, &vout));
  ASSERT_EQ(vout.size(), 1u);
  EXPECT_TRUE(*vout[0].light.intensity == *v[0].light.intensity);
  EXPECT_TRUE(DecodeLightVisibility(p, &vout, 1).IsCorruption());
  // Facts carry the lights' powers.
  const RoomFacts f = FactsOfRoom(room);
  ASSERT_EQ(f.light_powers.size(), 3u);
  EXPECT_TRUE(f.light_powers[2] == room.lights[2].power);
  // Without its table, or with an aim that is not unit, the light is refused.
  Room bad = room;
  bad.lights[2].intensity.reset();
  EXPECT_TRUE(bad.Validate().IsCorruption());
  bad = room;
  bad.lights[2].edge_v = {0, 0, -2};
  EXPECT_TRUE(bad.Validate().IsCorruption());
}

}  // namespace
}  // namespace cellar
