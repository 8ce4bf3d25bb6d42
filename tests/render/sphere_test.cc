// The integrating sphere (generate --preset sphere), traced, mapped and probed: the irradiance
// estimate against the closed form. With the light of power Phi at the centre of a sphere of
// radius R and albedo rho, every point of the wall receives Phi / (4 pi R^2) directly and
// rho Phi / (4 pi R^2 (1 - rho)) after one or more reflections (each reflection spreads its
// power uniformly over the sphere); with the light off centre the indirect part is still that.
//
// Tolerances. P points on a Fibonacci spiral, their discs (r ~ 4.5 cm) far apart (spacing
// ~25 cm), so the estimates are independent. Each estimate takes the k nearest photons; with
// lambda the photon density, lambda pi r_k^2 is Gamma(k, 1) and each photon of the k is direct
// with probability f (the direct share of the density), independently:
//   constant kernel, total:   mean T k / (k - 1), relative variance 1 / (k - 2);
//   cone, Epanechnikov total: mean T,            relative variance 1.5 / (k - 2), (4/3) / (k - 2);
//   constant, one part of share f (n ~ Binomial(k, f) photons): mean f T k / (k - 1), relative
//     variance (1 - f)(k - 1) / (f k (k - 2)) + 1 / (k - 2).
// Every photon carries Phi / N exactly (grey albedo: Russian roulette keeps the power), quantized
// once by RGBE: the expectation is multiplied by that quantization factor, computed. Curvature:
// the photons within chord distance r of a point of a sphere cover a cap of area exactly pi r^2
// (Archimedes), so there is no curvature bias. Faceting: the mesh lies inside the sphere by at
// most its sagitta s; its area deficit 1 - A / (4 pi R^2) (measured here, < 1e-3) and the
// variation of cos / d^2 over a facet are both of order s / R; the bias allowance is 3 times the
// deficit. The mean over P points is tested at 5 sigma (sqrt(var / P)) plus the faceting
// allowance, each point at 6 sigma of its own (P(|z| > 6) ~ 2e-9 per point).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "base/math.h"
#include "base/mix.h"
#include "modeler/generate.h"
#include "render/map_builder.h"
#include "render/probe.h"
#include "render/renderer.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

constexpr double kR = 1.0, kPhi = 100.0, kRho = 0.5;
constexpr uint32_t kPhotons = 200'000, kK = 200;
constexpr int kPoints = 256;

struct Sphere {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db;
  double facet_deficit = 0;  // 1 - mesh area / (4 pi R^2)
};

std::unique_ptr<Sphere> TracedSphere(double light_offset) {
  auto s = std::make_unique<Sphere>();
  GenerateOptions g;
  g.preset = "sphere";
  g.albedo = float(kRho);
  g.light_offset = light_offset;
  s->db = GeneratedBuilding(s->tmp.Sub("sphere"), g);
  TraceOptions t;
  t.photons_per_light = kPhotons;
  t.max_bounces = 1000;  // rho^1000: no path is capped
  TraceSummary ts;
  EXPECT_OK(TraceBuilding(*s->db, t, &ts));
  MapBuildSummary ms;
  EXPECT_OK(BuildPhotonMaps(*s->db, MapBuildOptions(), &ms));
  ReadTransaction txn;
  EXPECT_OK(s->db->env().BeginRead(&txn));
  Room room;
  EXPECT_OK(ReadRoom(txn, s->db->tables(), 0, &room));
  double area = 0;
  for (const Triangle& tri : room.triangles) {
    const Vec3d a(room.vertices[tri.v[0]]), b(room.vertices[tri.v[1]]), c(room.vertices[tri.v[2]]);
    const Vec3d u = b - a, v = c - a;
    const Vec3d x{u.y * v.z - u.z * v.y, u.z * v.x - u.x * v.z, u.x * v.y - u.y * v.x};
    area += 0.5 * std::sqrt(x.x * x.x + x.y * x.y + x.z * x.z);
  }
  s->facet_deficit = 1 - area / (4 * kPi * kR * kR);
  return s;
}

// Points on the sphere (a Fibonacci spiral), normals inward.
std::vector<ProbePoint> SpherePoints() {
  std::vector<ProbePoint> out;
  const double golden = kPi * (3 - std::sqrt(5.0));
  for (int i = 0; i < kPoints; ++i) {
    const double z = 1 - 2 * (i + 0.5) / kPoints, rho = std::sqrt(1 - z * z);
    const double phi = golden * i;
    const Vec3d u{rho * std::cos(phi), rho * std::sin(phi), z};
    out.push_back({{kR * u.x, kR * u.y, kR * u.z}, {float(-u.x), float(-u.y), float(-u.z)}});
  }
  return out;
}

// The stored power of one photon over its exact value.
double RgbeFactor() {
  const float p = float(kPhi / kPhotons);
  uint8_t rgbe[4];
  EncodeRgbe({p, p, p}, rgbe);
  return double(DecodeRgbe(rgbe).x) / (kPhi / kPhotons);
}

double PartRelVar(double f) {
  const double k = kK;
  return (1 - f) * (k - 1) / (f * k * (k - 2)) + 1 / (k - 2);
}

std::vector<ProbeResult> Probe(BuildingDb& db, IrradianceFilter filter, DirectMethod direct) {
  ProbeOptions o;
  o.irradiance.k = kK;
  o.irradiance.max_radius = 0.3f;
  o.irradiance.filter = filter;
  o.direct = direct;
  std::vector<ProbeResult> r;
  EXPECT_OK(ProbeRoom(db, 0, SpherePoints(), o, &r));
  for (const ProbeResult& x : r) EXPECT_EQ(x.photons.photons, kK) << "k sets the radius";
  return r;
}

TEST(Sphere, LightAtTheCentreGivesPhiOver4PiR2OneMinusRhoEverywhere) {
  auto s = TracedSphere(0);
  ASSERT_LT(s->facet_deficit, 1e-3);
  ASSERT_GT(s->facet_deficit, 0);
  const double faceting = 3 * s->facet_deficit;
  const double q = RgbeFactor();
  const double total = kPhi / (4 * kPi * kR * kR * (1 - kRho)) * q;
  const double direct = kPhi / (4 * kPi * kR * kR) * q;
  const double indirect = total - direct;
  const double k = kK, bias = k / (k - 1);
  const IrradianceFilter filters[] = {IrradianceFilter::kConstant, IrradianceFilter::kCone,
                                      IrradianceFilter::kEpanechnikov};
  const double mean_factor[] = {bias, 1, 1};
  const double rel_var[] = {1 / (k - 2), 1.5 / (k - 2), 4 / (3 * (k - 2))};
  for (int fi = 0; fi < 3; ++fi) {
    SCOPED_TRACE(IrradianceFilterName(filters[fi]));
    const std::vector<ProbeResult> r = Probe(*s->db, filters[fi], DirectMethod::kPhotons);
    double sum = 0;
    for (const ProbeResult& x : r) {
      const double ratio = x.total.x / (total * mean_factor[fi]);
      EXPECT_NEAR(ratio, 1, 6 * std::sqrt(rel_var[fi]) + faceting);
      sum += ratio;
    }
    EXPECT_NEAR(sum / kPoints, 1, 5 * std::sqrt(rel_var[fi] / kPoints) + faceting);
  }
  // The parts apart (constant kernel), each a share f = 1 - rho and rho of the photons.
  const std::vector<ProbeResult> r =
      Probe(*s->db, IrradianceFilter::kConstant, DirectMethod::kPhotons);
  double d_sum = 0, i_sum = 0;
  for (const ProbeResult& x : r) {
    const double d = x.direct.x / (direct * bias), i = x.indirect.x / (indirect * bias);
    EXPECT_NEAR(d, 1, 6 * std::sqrt(PartRelVar(1 - kRho)) + faceting);
    EXPECT_NEAR(i, 1, 6 * std::sqrt(PartRelVar(kRho)) + faceting);
    d_sum += d;
    i_sum += i;
  }
  EXPECT_NEAR(d_sum / kPoints, 1, 5 * std::sqrt(PartRelVar(1 - kRho) / kPoints) + faceting);
  EXPECT_NEAR(i_sum / kPoints, 1, 5 * std::sqrt(PartRelVar(kRho) / kPoints) + faceting);
  // Shadow rays: Phi / (4 pi d^2) cos, with d and cos those of the facet under the point, so the
  // faceting allowance is the whole tolerance.
  const std::vector<ProbeResult> rays =
      Probe(*s->db, IrradianceFilter::kConstant, DirectMethod::kRays);
  for (const ProbeResult& x : rays) {
    EXPECT_NEAR(x.direct.x, direct / q, (faceting + 1e-5) * direct);
  }
}

// The light 0.5 R off centre: the direct part ranges from Phi / (4 pi (0.5 R)^2) to
// Phi / (4 pi (1.5 R)^2) (times the cosine), the indirect part stays rho Phi / (4 pi R^2 (1 -
// rho)). Its share of the photons at a point is f = I / (D(x) + I), with D(x) the direct irradiance
// there, checked against shadow rays.
TEST(Sphere, LightOffCentreLeavesTheIndirectPartUniform) {
  const double offset = 0.5 * kR;
  auto s = TracedSphere(offset);
  const double faceting = 3 * s->facet_deficit;
  const double q = RgbeFactor();
  const double indirect = kRho * kPhi / (4 * kPi * kR * kR * (1 - kRho)) * q;
  const double bias = double(kK) / (kK - 1);
  const std::vector<ProbeResult> r =
      Probe(*s->db, IrradianceFilter::kConstant, DirectMethod::kRays);
  double z_sum = 0;
  for (const ProbeResult& x : r) {
    // D(x) = Phi / (4 pi) cos / d^2, cos = (R^2 - L.x) / (R d) for the inward normal.
    const Vec3d p = x.point.position;
    const double dx = p.x - offset, d2 = dx * dx + p.y * p.y + p.z * p.z, d = std::sqrt(d2);
    const double cos = (kR * kR - offset * p.x) / (kR * d);
    const double exact_direct = kPhi / (4 * kPi) * cos / d2;
    EXPECT_NEAR(x.direct.x, exact_direct, (faceting + 1e-5) * exact_direct);
    const double f = indirect / (exact_direct * q + indirect);
    const double sd = std::sqrt(PartRelVar(f));
    const double ratio = x.indirect.x / (indirect * bias);
    EXPECT_NEAR(ratio, 1, 6 * sd + faceting);
    z_sum += (ratio - 1) / sd;
  }
  // Standardised errors: their mean is within 5 / sqrt(P), plus the faceting allowance in units
  // of the smallest sd.
  EXPECT_NEAR(z_sum / kPoints, 0,
              5 / std::sqrt(double(kPoints)) + faceting / std::sqrt(PartRelVar(1.0)));
}

// Hemisphere gathering at interior points (render/probe.h, IndirectMethod::kGather): every point
// inside the sphere, whatever its normal, sees walls of uniform radiance rho E / pi, E the walls'
// irradiance Phi / (4 pi R^2 (1 - rho)), so its indirect irradiance is rho E, and the centre
// light adds Phi / (4 pi d^2) cos directly (by shadow rays, exact). The gather's radiance at a
// hit is the Epanechnikov estimate (unbiased for a uniform density: render/irradiance.h) of all
// photons there, so the expectation is rho E times the RGBE factor, with the faceting allowance
// of the tests above. Noise: the probe's own standard error, from the spread of its rays' values;
// the rays' discs (r ~ 4.5 cm) barely overlap (256 discs cover 13% of the wall), so the rays are
// nearly independent samples and the error is fair. Each point at 6 of its standard errors.
TEST(Sphere, GatherAtInteriorPointsGivesRhoPhiOver4PiR2OneMinusRhoAnyOrientation) {
  auto s = TracedSphere(0);
  const double faceting = 3 * s->facet_deficit;
  const double q = RgbeFactor();
  const double indirect = kRho * kPhi / (4 * kPi * kR * kR * (1 - kRho)) * q;
  std::vector<ProbePoint> points;
  uint64_t h = 12345;
  auto next = [&h] {
    h = SplitMix64Next(h);
    return double(h >> 11) * 0x1p-53;
  };
  for (int i = 0; i < 24; ++i) {
    // Inside a ball of radius 0.6 R, at least 0.1 R from the light; a normal on the unit sphere.
    Vec3d p;
    do {
      p = {1.2 * next() - 0.6, 1.2 * next() - 0.6, 1.2 * next() - 0.6};
    } while (p.x * p.x + p.y * p.y + p.z * p.z > 0.36 || p.x * p.x + p.y * p.y + p.z * p.z < 0.01);
    const double z = 2 * next() - 1, phi = 2 * kPi * next(), rxy = std::sqrt(1 - z * z);
    points.push_back({p, Vec3d(rxy * std::cos(phi), rxy * std::sin(phi), z).ToFloat()});
  }
  ProbeOptions o;
  o.irradiance.k = kK;
  o.irradiance.max_radius = 0.3f;
  o.irradiance.filter = IrradianceFilter::kEpanechnikov;
  o.indirect = IndirectMethod::kAuto;  // every point is off the wall: gathered
  o.gather_rays = 256;
  std::vector<ProbeResult> r;
  ASSERT_OK(ProbeRoom(*s->db, 0, points, o, &r));
  double worst = 0;
  for (const ProbeResult& x : r) {
    ASSERT_TRUE(x.gathered);
    const Vec3d p = x.point.position;
    const double d2 = p.x * p.x + p.y * p.y + p.z * p.z, d = std::sqrt(d2);
    const Vec3d to{-p.x / d, -p.y / d, -p.z / d};
    const double cos = to.x * x.point.normal.x + to.y * x.point.normal.y + to.z * x.point.normal.z;
    const double exact_direct = kPhi / (4 * kPi) * std::max(0.0, cos) / d2;
    EXPECT_NEAR(x.direct.x, exact_direct, 1e-4 * exact_direct + 1e-9);
    ASSERT_GT(x.gather_std_error, 0);
    const double z = std::abs(x.indirect.x - indirect) / (x.gather_std_error + faceting * indirect);
    worst = std::max(worst, z);
    EXPECT_LT(z, 6) << "at (" << p.x << ", " << p.y << ", " << p.z << "): " << x.indirect.x
                    << " against " << indirect << ", standard error " << x.gather_std_error;
  }
  std::printf("sphere gather: 24 interior points, worst %.2f standard errors\n", worst);
}

// Final gathering inside the sphere (render/renderer.h): every wall point reflects
// rho / pi times Phi / (4 pi R^2 (1 - rho)), whatever the view. Direct light by shadow rays (exact
// up to faceting); indirect by gather rays, each reading the precomputed irradiance of the
// nearest photon: the constant kernel's estimate, mean k / (k - 1) times the truth (the same
// photons carry the RGBE factor q), relative deviation 1 / sqrt(k - 2) per photon value. The
// image mean averages 64 x 48 x 4 x 16 gather rays landing all over the sphere: at least its
// 4 pi R^2 / (pi r^2) ~ 2000 disjoint discs (r ~ 4.5 cm) are independent, so the mean's
// relative deviation is below 1 / sqrt(2000 (k - 2)); allowed 5 of them plus the faceting
// allowance of the tests above. Pixel by pixel the final-gather image is smooth: no pixel
// deviates from the mean by more than 5 of its own deviations (1 / sqrt(16 x 4) of the gather
// plus the photon values').
TEST(Sphere, FinalGatherRendersTheWallRadianceEverywhere) {
  auto s = TracedSphere(0);
  const double faceting = 3 * s->facet_deficit;
  const double q = RgbeFactor();
  const double e_direct = kPhi / (4 * kPi * kR * kR);
  const double e_indirect = kRho * kPhi / (4 * kPi * kR * kR * (1 - kRho));
  const double bias = double(kK) / (kK - 1);
  const double expected = kRho / kPi * (e_direct + e_indirect * q * bias);
  RenderOptions o;
  o.camera.room = 0;
  o.camera.eye = {0.1, 0.05, 0.0};
  o.camera.target = {1.0, 0.2, 0.1};
  o.width = 64;
  o.height = 48;
  o.spp = 4;
  o.k_nearest = kK;
  o.final_gather_rays = 16;
  Image image;
  RenderSummary summary;
  ASSERT_OK(RenderImage(*s->db, o, &image, &summary));
  EXPECT_GT(summary.gather_rays, uint64_t(o.width) * o.height * o.spp * 16 - 1);
  double sum = 0;
  for (size_t i = 0; i < image.rgb.size(); i += 3) sum += image.rgb[i];
  const double pixels = double(image.rgb.size() / 3), mean = sum / pixels;
  const double sd_mean = 1 / std::sqrt(2000.0 * (kK - 2));
  EXPECT_NEAR(mean / expected, 1, 5 * sd_mean + faceting)
      << "mean " << mean << " against " << expected;
  const double sd_pixel = std::sqrt(1.0 / (16 * 4) + 1.0 / (kK - 2));
  int rough = 0;
  for (size_t i = 0; i < image.rgb.size(); i += 3) {
    rough += std::abs(image.rgb[i] / mean - 1) > 5 * sd_pixel;
  }
  EXPECT_EQ(rough, 0);
  std::printf("sphere final gather: mean %.5g against %.5g (%.2f%%)\n", mean, expected,
              100 * (mean / expected - 1));
}

}  // namespace
}  // namespace cellar
