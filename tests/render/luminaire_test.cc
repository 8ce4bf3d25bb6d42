// A luminaire from an IES LM-63 file (modeler/ies.h, modeler/luminaires.h) in a black 16 x 16 x
// 3 m room, hung 2.9 m over the floor, aimed down with its C0 plane along +y (so C90 is -x):
// the direct illuminance by shadow rays and by the renderer's light sampler is I(theta, phi)
// cos(theta) / d^2 from its candela table; the photons it emits carry the file's flux; and the
// photon map's illuminance is the same within the photon count's Poisson noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "base/math.h"
#include "modeler/ies.h"
#include "modeler/luminaires.h"
#include "render/direct_light.h"
#include "render/irradiance.h"
#include "render/light_sampler.h"
#include "render/map_builder.h"
#include "render/probe.h"
#include "render/room_lights.h"
#include "schema/photon_packing.h"
#include "schema/room_stats.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

constexpr double kDeg = kPi / 180;
constexpr double kH = 2.9;                 // the luminaire's height over the floor
constexpr double kLx = 8, kLy = 8;         // and its position over it
constexpr double kMultiplier = 1.5;        // the file's candela multiplier
constexpr uint32_t kPhotons = 1'000'000;

// Bilateral (0-180) type C: the planes C0, C60, C90, C180 at 0, 20, 40, 65, 90 degrees.
constexpr double kTheta[5] = {0, 20, 40, 65, 90};
constexpr double kPhi[4] = {0, 60, 90, 180};
constexpr double kCandela[4][5] = {{900, 850, 600, 200, 0},
                                   {900, 700, 450, 120, 0},
                                   {900, 650, 300, 60, 0},
                                   {900, 800, 700, 400, 0}};

std::string IesText() {
  std::string s =
      "IESNA:LM-63-2002\n[TEST] cellar luminaire test\n[LUMINAIRE] bilateral test\nTILT=NONE\n"
      "1 -1 1.5 5 4 1 2 0.6 0.6 0.1\n1.0 1.0 35\n0 20 40 65 90\n0 60 90 180\n";
  for (const auto& plane : kCandela) {
    for (double c : plane) s += std::to_string(int(c)) + " ";
    s += "\n";
  }
  return s;
}

// The file's intensity (candela) at a tabulated (theta, phi), phi in [0, 360): the bilateral
// table mirrored about the C0-C180 plane.
double FileCandela(int t, double phi) {
  if (phi > 180) phi = 360 - phi;
  for (int p = 0; p < 4; ++p) {
    if (std::abs(phi - kPhi[p]) < 1e-9) return kMultiplier * kCandela[p][t];
  }
  ADD_FAILURE() << "phi " << phi << " is not tabulated";
  return 0;
}

// The floor point under direction (theta, phi) of the luminaire: C0 along +y, C90 along -x.
Vec3d FloorPoint(double theta, double phi) {
  const double h = kH * std::tan(theta * kDeg);
  return {kLx - h * std::sin(phi * kDeg), kLy + h * std::cos(phi * kDeg), 0};
}

struct Lit {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db;
  LuminaireSchedule schedule;
};

std::unique_ptr<Lit> LitRoom() {
  auto s = std::make_unique<Lit>();
  {
    std::ofstream(s->tmp.Sub("test.ies")) << IesText();
    std::ofstream(s->tmp.Sub("schedule.json"))
        << R"({"luminaires": [{"name": "test", "position": [8, 8, 2.9], "aim": [0, 0, -1],
              "c0": [0, 1, 0], "ies": "test.ies", "cct": 4000}]})";
  }
  EXPECT_OK(ReadLuminaireSchedule(s->tmp.Sub("schedule.json"), &s->schedule));
  test_building::RoomBuilder b(0, {0, 0, 0});
  const uint16_t black = b.AddMaterial({0, 0, 0});
  b.Box({0, 0, 0}, {16, 16, 3}, black);
  test_building::BuildingContents c;
  c.validate = true;
  c.bounds_hi = {16, 16, 3};
  const std::string dir = s->tmp.Sub("db");
  s->db = test_building::WriteBuilding(dir, {b.room()}, c);
  if (!s->db) return s;
  LuminairePlacement placed;
  EXPECT_OK(PlaceLuminaires(s->db.get(), s->schedule, false, &placed));
  EXPECT_EQ(placed.lights, 1u);
  s->db.reset();
  BuildingOpenOptions o;
  o.sync = SyncMode::kNone;
  EXPECT_OK(BuildingDb::Open(dir, o, &s->db));
  return s;
}

// The points at tabulated angles: under the luminaire, and at 20, 40 and 65 degrees in six C
// planes (C270 and C300 are the mirror images of C90 and C60).
struct Tabulated {
  Vec3d p;
  double lux;  // I cos(theta) / d^2 = I cos^3(theta) / H^2
};
std::vector<Tabulated> TabulatedPoints() {
  std::vector<Tabulated> out = {{FloorPoint(0, 0), FileCandela(0, 0) / (kH * kH)}};
  for (int t = 1; t <= 3; ++t) {
    for (double phi : {0.0, 60.0, 90.0, 180.0, 270.0, 300.0}) {
      const double c = std::cos(kTheta[t] * kDeg);
      out.push_back({FloorPoint(kTheta[t], phi), FileCandela(t, phi) * c * c * c / (kH * kH)});
    }
  }
  return out;
}

// Shadow rays (DirectLightTracer) and the renderer's every-light sample (LightSampler): both the
// table's value, to float rounding: the direction's cos theta and phi come from float vectors
// (about 1e-7 relative), well within 2e-4.
TEST(Luminaire, DirectIlluminanceIsTheCandelaTableTimesCosOverR2) {
  auto s = LitRoom();
  ASSERT_TRUE(s->db);
  ReadTransaction txn;
  ASSERT_OK(s->db->env().BeginRead(&txn));
  Room room;
  ASSERT_OK(ReadRoom(txn, s->db->tables(), 0, &room));
  ASSERT_EQ(room.lights.size(), 1u);
  ASSERT_EQ(room.lights[0].kind, LightKind::kGoniometric);
  DirectLightTracer tracer(txn, s->db->tables(), AccelKind::kEmbree, 1);
  LightSampler sampler;
  sampler.Reset({PlaceLight(room.lights[0], {0, 0, 0})}, {0, 0, 0}, {16, 16, 3}, 0);
  for (const Tabulated& t : TabulatedPoints()) {
    SCOPED_TRACE(testing::Message() << "(" << t.p.x << ", " << t.p.y << ")");
    Vec3f e;
    ASSERT_OK(tracer.Irradiance(0, t.p, {0, 0, 1}, &e, nullptr));
    EXPECT_NEAR(Illuminance(e) / t.lux, 1, 2e-4) << Illuminance(e) << " lux";
    Vec3f w{0, 0, 0};
    sampler.Sample(t.p.ToFloat(), {0, 0, 1}, 0, [&](Vec3f, float, Vec3f weight, const ShadingLight&) {
      w += weight;
    });
    EXPECT_NEAR(Illuminance(w) / t.lux, 1, 2e-4);
  }
  // Between the tabulated angles: the file's values interpolated linearly in cos theta and phi.
  const Vec3d p = FloorPoint(30, 75);
  const double f = (std::cos(20 * kDeg) - std::cos(30 * kDeg)) /
                   (std::cos(20 * kDeg) - std::cos(40 * kDeg));
  const double i = 0.5 * ((1 - f) * FileCandela(1, 60) + f * FileCandela(2, 60)) +
                   0.5 * ((1 - f) * FileCandela(1, 90) + f * FileCandela(2, 90));
  const double c = std::cos(30 * kDeg);
  Vec3f e;
  ASSERT_OK(tracer.Irradiance(0, p, {0, 0, 1}, &e, nullptr));
  EXPECT_NEAR(Illuminance(e) / (i * c * c * c / (kH * kH)), 1, 2e-4);
  // A wall facing away from the luminaire (its normal along +x, the light at -x of it) gets none;
  // nor does the ceiling above it (theta > 90, where the table is 0).
  ASSERT_OK(tracer.Irradiance(0, {12, 8, 1}, {1, 0, 0}, &e, nullptr));
  EXPECT_EQ(Illuminance(e), 0);
  ASSERT_OK(tracer.Irradiance(0, {10, 8, 3}, {0, 0, -1}, &e, nullptr));
  EXPECT_EQ(Illuminance(e), 0);
}

// The photons: a closed black room stores each once, at its first hit, with power Phi / N: the
// stored power is the light's, whose luminous flux is the file's (its table's integral, times the
// multiplier). The probe with k above any disc's count and a fixed 0.2 m radius counts the n
// photons in the disc, Binomial(N, p) with p the disc's share of the flux: the estimate's mean is
// the disc's mean illuminance (quadrature of the table's I cos / d^2 over the disc; the RGBE
// rounding of Phi / N applied), its relative standard deviation 1 / sqrt(n); each point within
// 5 sigma, and the mean of the z-scores of the 19 independent discs within 5 / sqrt(19).
TEST(Luminaire, PhotonMapIlluminanceMatchesTheTableWithinPoissonNoise) {
  auto s = LitRoom();
  ASSERT_TRUE(s->db);
  TraceOptions t;
  t.photons_per_light = kPhotons;
  TraceSummary ts;
  ASSERT_OK(TraceBuilding(*s->db, t, &ts));
  ReadTransaction txn;
  ASSERT_OK(s->db->env().BeginRead(&txn));
  Room room;
  ASSERT_OK(ReadRoom(txn, s->db->tables(), 0, &room));
  const Light& light = room.lights[0];
  const double file_lumens = light.intensity->total();
  RoomStats stats;
  ASSERT_OK(ReadRoomStats(txn, s->db->tables(), 0, &stats));
  EXPECT_EQ(stats.emitted_paths, kPhotons);
  EXPECT_EQ(stats.escaped_paths, 0u);
  const Vec3f stored{float(stats.stored_power[0]), float(stats.stored_power[1]),
                     float(stats.stored_power[2])};
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(stored[c] / light.power[c], 1, 1e-5);
  EXPECT_NEAR(LuminousFlux(stored) / file_lumens, 1, 1e-5);
  // The table's total (IntensityTable's closed form) is the file's candela integrated by this
  // test's own midpoint quadrature on a 1-degree grid aligned with the tabulated angles (error
  // O(h^2), about 1e-5), within 1e-4.
  double quad = 0;
  for (double th = 0.5; th < 90; th += 1) {
    for (double ph = 0.5; ph < 360; ph += 1) {
      quad += light.intensity->IntensityAt(th, ph) * std::sin(th * kDeg) * kDeg * kDeg;
    }
  }
  EXPECT_NEAR(quad / file_lumens, 1, 1e-4);
  txn.Close();

  MapBuildSummary ms;
  ASSERT_OK(BuildPhotonMaps(*s->db, MapBuildOptions(), &ms));
  std::vector<ProbePoint> points;
  for (const Tabulated& p : TabulatedPoints()) points.push_back({p.p, {0, 0, 1}});
  constexpr double kR = 0.2;
  ProbeOptions o;
  o.irradiance.k = kMaxIrradianceK;
  o.irradiance.max_radius = float(kR);
  o.direct = DirectMethod::kPhotons;
  std::vector<ProbeResult> r;
  ASSERT_OK(ProbeRoom(*s->db, 0, points, o, &r));
  // RGBE: the stored photon's luminance over its exact one.
  const Vec3f each = light.power / float(kPhotons);
  uint8_t rgbe[4];
  EncodeRgbe(each, rgbe);
  const double q = LuminousFlux(DecodeRgbe(rgbe)) / LuminousFlux(each);
  const Vec3f lum = light.power / float(light.intensity->total());  // W per cd
  double z_sum = 0, z_max = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    SCOPED_TRACE(testing::Message() << "(" << points[i].position.x << ", " << points[i].position.y
                                    << ")");
    ASSERT_LT(r[i].photons.photons, kMaxIrradianceK);
    EXPECT_FLOAT_EQ(r[i].photons.radius, float(kR));
    // The disc's mean illuminance: a polar midpoint grid of 48 x 96.
    double sum = 0, area = 0;
    for (int a = 0; a < 48; ++a) {
      const double rr = kR * (a + 0.5) / 48;
      for (int b = 0; b < 96; ++b) {
        const double ang = 2 * kPi * (b + 0.5) / 96;
        const Vec3d x{points[i].position.x + rr * std::cos(ang),
                      points[i].position.y + rr * std::sin(ang), 0};
        const Vec3f to{float(x.x - kLx), float(x.y - kLy), float(-kH)};
        const double d2 = double(Dot(to, to));
        const double cd = light.intensity->Intensity(
            WorldToLuminaire(Normalize(to), light.edge_u, light.edge_v));
        sum += cd * kH / std::sqrt(d2) / d2 * rr;
        area += rr;
      }
    }
    const double expected = LuminousFlux(lum * float(sum / area)) * q;  // lux
    const double got = Illuminance(r[i].total);
    const double n = r[i].photons.photons;
    // The expected count: the expected illuminance over one photon's (its stored luminous flux
    // over the disc's area); enough for the normal approximation of the z-score.
    const double per_photon = LuminousFlux(DecodeRgbe(rgbe)) / (kPi * kR * kR);
    ASSERT_GT(expected / per_photon, 30) << "too few photons expected to test";
    const double sigma = std::sqrt(expected / per_photon) * per_photon;
    const double z = (got - expected) / sigma;
    EXPECT_LT(std::abs(z), 5) << got << " lux against " << expected << " (" << n << " photons)";
    EXPECT_EQ(Illuminance(r[i].indirect), 0) << "black walls";
    z_sum += z;
    z_max = std::max(z_max, std::abs(z));
    std::printf("(%.3f, %.3f): %.3f lux, expected %.3f, %.0f photons, z %+.2f\n",
                points[i].position.x, points[i].position.y, got, expected, n, z);
  }
  EXPECT_LT(std::abs(z_sum / double(points.size())), 5 / std::sqrt(double(points.size())));
}

}  // namespace
}  // namespace cellar
