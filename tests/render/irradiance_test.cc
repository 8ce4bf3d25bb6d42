// The irradiance estimate (render/irradiance.h) against a brute-force scan and against photon
// densities known in closed form. Photons are drawn with a fixed seed, so every run sees the same
// numbers; the tolerances are still derived from the statistics of the estimate (stated at each
// test), at 5 standard deviations, so a correct estimator passes for any seed and a wrong
// normalisation (a factor pi, 2, 3, or k/(k-1) where none belongs) fails.
#include "render/irradiance.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "base/math.h"

namespace cellar {
namespace {

constexpr IrradianceFilter kFilters[] = {IrradianceFilter::kConstant, IrradianceFilter::kCone,
                                         IrradianceFilter::kEpanechnikov};

// Equal photon powers of 2^-10 W per channel: a power of two is exact in RGBE, so the stored
// power adds no error of its own.
constexpr float kPhotonPower = 1.0f / 1024.0f;

PhotonImpact Photon(Vec3f p, Vec3f normal, float power, uint8_t bounce) {
  PhotonImpact ph{};
  ph.position[0] = p.x;
  ph.position[1] = p.y;
  ph.position[2] = p.z;
  EncodeRgbe({power, power, power}, ph.power);
  ph.bounce = bounce;
  EncodeOctahedral(normal, ph.normal);
  return ph;
}

// A built map that owns its nodes.
struct OwnedMap {
  std::vector<PhotonNode> nodes;
  PhotonMapHeader header;
  PhotonMap map() const { return PhotonMap(nodes.data(), nodes.size(), header.frame); }
};

OwnedMap Build(const std::vector<PhotonImpact>& photons) {
  OwnedMap m;
  BuildLeftBalancedKdTree(photons, &m.nodes, &m.header);
  return m;
}

// Photons on the plane z = 0 over [0, side]^2, facing +z, with density lambda(x) = lambda0 (1 + g
// (x - side/2)) (g = 0: uniform), drawn by inverting the CDF in x. `direct_fraction` of them are
// bounce 0, the rest bounce 1.
std::vector<PhotonImpact> PlanePhotons(size_t n, float side, double g, double direct_fraction,
                                       uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<PhotonImpact> out;
  out.reserve(n);
  const double c = side / 2;
  for (size_t i = 0; i < n; ++i) {
    // The density in s = x - c is proportional to 1 + g s on [-c, c]; its CDF is quadratic.
    double x = u(rng) * side;
    if (g != 0) {
      const double v = u(rng);
      // (s + c) + g (s^2 - c^2) / 2 = 2 c v, solved for s.
      const double a = g / 2, b = 1, cc = c - g * c * c / 2 - 2 * c * v;
      const double s = (-b + std::sqrt(b * b - 4 * a * cc)) / (2 * a);
      x = s + c;
    }
    const double y = u(rng) * side;
    const uint8_t bounce = u(rng) < direct_fraction ? 0 : 1;
    out.push_back(Photon({float(x), float(y), 0}, {0, 0, 1}, kPhotonPower, bounce));
  }
  return out;
}

// Probe points on a grid of `step` inside [margin, side - margin]^2 (step > 2 r keeps the discs
// apart, so the estimates are independent up to the fixed photon total).
std::vector<Vec3f> GridPoints(float side, float margin, float step) {
  std::vector<Vec3f> out;
  for (float x = margin; x <= side - margin + 1e-4f; x += step) {
    for (float y = margin; y <= side - margin + 1e-4f; y += step) out.push_back({x, y, 0});
  }
  return out;
}

TEST(Irradiance, KernelsIntegrateToOneOverTheDisc) {
  // Midpoint rule in the radius over 10^5 rings: error O(h^2) for the smooth kernels and O(h) at
  // the cone's kink at d = 0, both far below 1e-4.
  for (IrradianceFilter f : kFilters) {
    const float r2 = 0.09f;
    const double r = std::sqrt(double(r2));
    const int steps = 100000;
    double sum = 0;
    for (int i = 0; i < steps; ++i) {
      const double d = (i + 0.5) * r / steps;
      sum += double(IrradianceKernel(f, float(d * d), r2)) * 2 * kPi * d * (r / steps);
    }
    EXPECT_NEAR(sum, 1.0, 1e-4) << IrradianceFilterName(f);
    EXPECT_EQ(IrradianceKernel(f, 0.1f, r2), 0.0f) << "outside the disc";
  }
}

TEST(Irradiance, FilterNamesParse) {
  for (IrradianceFilter f : kFilters) {
    IrradianceFilter parsed = IrradianceFilter::kConstant;
    ASSERT_TRUE(ParseIrradianceFilter(IrradianceFilterName(f), &parsed).ok());
    EXPECT_EQ(parsed, f);
  }
  IrradianceFilter f;
  EXPECT_FALSE(ParseIrradianceFilter("gauss", &f).ok());
  EXPECT_FALSE(CheckIrradianceOptions({.k = 0}).ok());
  EXPECT_FALSE(CheckIrradianceOptions({.max_radius = 0}).ok());
  EXPECT_FALSE(CheckIrradianceOptions({.max_radius = NAN}).ok());
  EXPECT_TRUE(CheckIrradianceOptions({}).ok());
}

// Random photons in a cube, random powers, bounces and normals: the estimate equals the sum a
// brute-force scan computes in double from the contract (the k accepted photons first in
// (d2, index), the kernel of the farthest one's distance), to float rounding.
TEST(Irradiance, EqualsBruteForce) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 2.0f);
  const Vec3f normals[] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0.6f, 0, 0.8f}};
  std::vector<PhotonImpact> photons;
  for (int i = 0; i < 20000; ++i) {
    photons.push_back(
        Photon({u(rng), u(rng), u(rng)}, normals[rng() % 4], u(rng) * 0.01f, uint8_t(rng() % 3)));
  }
  const OwnedMap m = Build(photons);
  for (IrradianceFilter f : kFilters) {
    for (uint32_t k : {1u, 10u, 200u}) {
      for (float max_radius : {0.05f, 0.3f}) {
        IrradianceOptions o{.k = k, .max_radius = max_radius, .filter = f};
        IrradianceEstimator est(o);
        for (int trial = 0; trial < 50; ++trial) {
          const Vec3f x{u(rng), u(rng), u(rng)};
          const Vec3f n = normals[rng() % 4];
          const Irradiance e = est.Estimate(m.map(), x, n);
          // Brute force over the built map's nodes (indices are node indices).
          std::vector<std::pair<float, uint32_t>> cand;
          for (uint32_t i = 0; i < m.nodes.size(); ++i) {
            const PhotonNode& p = m.nodes[i];
            const Vec3f d = NodePosition(m.header.frame, p) - x;
            const float d2 = d.x * d.x + d.y * d.y + d.z * d.z;
            if (d2 > max_radius * max_radius) continue;
            if (Dot(DecodeNodeNormal(p), n) < o.min_normal_cos) continue;
            cand.push_back({d2, i});
          }
          std::sort(cand.begin(), cand.end());
          if (cand.size() > k) cand.resize(k);
          ASSERT_EQ(e.photons, cand.size());
          const float r2 = cand.size() == k ? cand.back().first : max_radius * max_radius;
          double direct = 0, indirect = 0;
          uint32_t direct_count = 0;
          for (const auto& [d2, i] : cand) {
            const double w = double(IrradianceKernel(f, d2, r2)) * DecodeRgbe(m.nodes[i].power).x;
            if (m.nodes[i].bounce() == 0) {
              direct += w;
              ++direct_count;
            } else {
              indirect += w;
            }
          }
          EXPECT_EQ(e.direct_photons, direct_count);
          EXPECT_FLOAT_EQ(e.radius, std::sqrt(r2));
          EXPECT_NEAR(e.direct.x, direct, 1e-5 * (direct + indirect) + 1e-12);
          EXPECT_NEAR(e.indirect.x, indirect, 1e-5 * (direct + indirect) + 1e-12);
          EXPECT_EQ(e.total.x, e.direct.x + e.indirect.x);
        }
      }
    }
  }
}

// Photons uniform on a plane, the radius bound binding (k far above the expected count): the
// count in the disc is Poisson with mean n = lambda pi r^2 (binomial, with a variance only
// smaller), and every kernel is unbiased. The relative variance of one estimate is pi r^2 (integral
// of w^2 over the disc) / n: 1/n for the constant kernel, 1.5/n for the cone (9/(pi r^2)^2 * 2 pi
// r^2 * integral (1-u)^2 u du = 1.5 / (pi r^2)), 4/(3n) for Epanechnikov (4/(pi r^2)^2 * 2 pi r^2 *
// integral (1-u^2)^2 u du = (4/3) / (pi r^2)). The mean over P independent points has a standard
// deviation sqrt(that / P); tested at 5 sigma, and each point at 6 sigma of its own.
TEST(Irradiance, UniformPlaneWithTheRadiusBound) {
  const float side = 6, r = 0.1f;
  const size_t n_photons = 229'000;  // lambda = 6361 /m^2, n = 199.8 photons per disc
  const double lambda = double(n_photons) / (side * side);
  const double expected = lambda * kPhotonPower;  // W/m^2
  const double n = lambda * kPi * r * r;
  const OwnedMap m = Build(PlanePhotons(n_photons, side, 0, 0.5, 11));
  const std::vector<Vec3f> points = GridPoints(side, 0.5f, 0.25f);
  ASSERT_GT(points.size(), 300u);
  const double rel_var[] = {1.0 / n, 1.5 / n, 4.0 / (3.0 * n)};
  for (int fi = 0; fi < 3; ++fi) {
    IrradianceEstimator est({.k = 1000, .max_radius = r, .filter = kFilters[fi]});
    double sum = 0;
    for (Vec3f x : points) {
      const Irradiance e = est.Estimate(m.map(), x, {0, 0, 1});
      ASSERT_LT(e.photons, 1000u);
      EXPECT_FLOAT_EQ(e.radius, r);
      const double ratio = e.total.x / expected;
      EXPECT_NEAR(ratio, 1.0, 6 * std::sqrt(rel_var[fi])) << IrradianceFilterName(kFilters[fi]);
      sum += ratio;
    }
    const double mean = sum / double(points.size());
    EXPECT_NEAR(mean, 1.0, 5 * std::sqrt(rel_var[fi] / double(points.size())))
        << IrradianceFilterName(kFilters[fi]);
  }
}

// The same plane, the k-th photon setting the radius (max_radius far above it): lambda pi r_k^2 is
// Gamma(k, 1). The constant kernel sums k photons over pi r_k^2: mean lambda k / (k - 1), relative
// standard deviation 1 / sqrt(k - 2). The cone and Epanechnikov kernels weigh the k-th photon 0
// and the other k - 1, uniform in the disc given r_k, have mean weight 1 / (pi r_k^2): unbiased,
// with relative variance 1.5 / (k - 2) and (4/3) / (k - 2) (E[1/G^2] = 1/((k-1)(k-2)) for
// G ~ Gamma(k)). Tested as above.
TEST(Irradiance, UniformPlaneWithKNearest) {
  const float side = 6;
  const size_t n_photons = 229'000;
  const double lambda = double(n_photons) / (side * side);
  const double expected = lambda * kPhotonPower;
  // k = 10 (r_k about 0.02 m): the constant kernel's bias k/(k-1) = 1.11 is then above the
  // 5-sigma tolerance of the mean (5 sqrt(1/8/441) = 0.084), so the test tells it apart.
  const uint32_t k = 10;
  const OwnedMap m = Build(PlanePhotons(n_photons, side, 0, 0.5, 12));
  const std::vector<Vec3f> points = GridPoints(side, 0.5f, 0.25f);
  const double mean_factor[] = {double(k) / (k - 1), 1, 1};
  const double rel_var[] = {1.0 / (k - 2), 1.5 / (k - 2), 4.0 / (3.0 * (k - 2))};
  for (int fi = 0; fi < 3; ++fi) {
    IrradianceEstimator est({.k = k, .max_radius = 1.0f, .filter = kFilters[fi]});
    double sum = 0;
    for (Vec3f x : points) {
      const Irradiance e = est.Estimate(m.map(), x, {0, 0, 1});
      ASSERT_EQ(e.photons, k);
      ASSERT_LT(e.radius, 0.12f);  // the discs stay apart (P(r_k > 0.12) is ~e^-200)
      sum += e.total.x / expected;
    }
    const double mean = sum / double(points.size());
    EXPECT_NEAR(mean, mean_factor[fi], 5 * std::sqrt(rel_var[fi] / double(points.size())))
        << IrradianceFilterName(kFilters[fi]);
  }
}

// A linear gradient, lambda(x) = lambda0 (1 + g (x - 3)) with g = 0.3 /m (from 0.1 lambda0 to
// 1.9 lambda0 across the plane): a radially symmetric kernel over a disc centred on the point
// integrates the linear term to zero, so with the radius bound binding every estimate is unbiased
// for lambda(x0) at its own point; the variance is the uniform one with n(x0) = lambda(x0) pi r^2.
// The test sums the standardised errors z = (ratio - 1) / sd(x0): their mean over P points is
// within 5 / sqrt(P). A kernel centred off the point, or one that is not symmetric, would show
// the gradient as a bias of g * offset.
TEST(Irradiance, LinearGradientIsUnbiased) {
  const float side = 6, r = 0.1f;
  const double g = 0.3;
  const size_t n_photons = 229'000;
  const double lambda0 = double(n_photons) / (side * side);
  const OwnedMap m = Build(PlanePhotons(n_photons, side, g, 0.5, 13));
  const std::vector<Vec3f> points = GridPoints(side, 0.5f, 0.25f);
  const double rel_var_n[] = {1.0, 1.5, 4.0 / 3.0};  // times 1 / n(x0)
  for (int fi = 0; fi < 3; ++fi) {
    IrradianceEstimator est({.k = 5000, .max_radius = r, .filter = kFilters[fi]});
    double z_sum = 0;
    for (Vec3f x : points) {
      const double lambda_x = lambda0 * (1 + g * (x.x - side / 2));
      const double n = lambda_x * kPi * r * r;
      const Irradiance e = est.Estimate(m.map(), x, {0, 0, 1});
      z_sum += (e.total.x / (lambda_x * kPhotonPower) - 1) / std::sqrt(rel_var_n[fi] / n);
    }
    EXPECT_NEAR(z_sum / double(points.size()), 0.0, 5.0 / std::sqrt(double(points.size())))
        << IrradianceFilterName(kFilters[fi]);
  }
}

// A quarter of the photons are bounce 0: the direct part estimates a quarter of the density, the
// indirect part three quarters, and they add up to the total. The direct photons alone are a
// Poisson process of density lambda / 4, so the direct part's relative variance is 4/n (constant
// kernel, radius bound binding).
TEST(Irradiance, DirectAndIndirectApart) {
  const float side = 6, r = 0.1f;
  const size_t n_photons = 229'000;
  const double lambda = double(n_photons) / (side * side);
  const double n = lambda * kPi * r * r;
  const OwnedMap m = Build(PlanePhotons(n_photons, side, 0, 0.25, 14));
  const std::vector<Vec3f> points = GridPoints(side, 0.5f, 0.25f);
  IrradianceEstimator est({.k = 1000, .max_radius = r});
  double direct = 0, indirect = 0;
  for (Vec3f x : points) {
    const Irradiance e = est.Estimate(m.map(), x, {0, 0, 1});
    EXPECT_EQ(e.total.x, e.direct.x + e.indirect.x);
    EXPECT_LE(e.direct_photons, e.photons);
    direct += e.direct.x / (lambda * kPhotonPower);
    indirect += e.indirect.x / (lambda * kPhotonPower);
  }
  const double p = double(points.size());
  EXPECT_NEAR(direct / p, 0.25, 0.25 * 5 * std::sqrt(4 / n / p));
  EXPECT_NEAR(indirect / p, 0.75, 0.75 * 5 * std::sqrt(4 / (3 * n) / p));
}

// The two sides of a thin wall: photons at z = 0 facing +z and at z = -1 mm facing -z. A query
// facing +z sees only the first; without the normal test it would count both and read double.
TEST(Irradiance, NormalRejectionKeepsTheOtherSideOfAWallOut) {
  std::vector<PhotonImpact> photons;
  for (int i = 0; i < 100; ++i) {
    for (int j = 0; j < 100; ++j) {
      const float x = 0.01f * float(i) + 0.005f, y = 0.01f * float(j) + 0.005f;
      photons.push_back(Photon({x, y, 0}, {0, 0, 1}, kPhotonPower, 0));
      photons.push_back(Photon({x, y, -0.001f}, {0, 0, -1}, kPhotonPower, 0));
    }
  }
  const OwnedMap m = Build(photons);
  // A regular lattice of 10^4 photons/m^2: a disc of radius 0.2 m at the centre holds
  // 0.04 pi / 1e-4 = 1257 +- the lattice's boundary error (about the perimeter in units of the
  // spacing, 2 pi 0.2 / 0.01 = 126 at most, 10%).
  IrradianceEstimator est({.k = 100000, .max_radius = 0.2f});
  const Irradiance up = est.Estimate(m.map(), {0.5f, 0.5f, 0}, {0, 0, 1});
  const double lattice = 1e4 * kPhotonPower;
  EXPECT_NEAR(up.total.x, lattice, 0.1 * lattice);
  EXPECT_EQ(up.indirect.x, 0.0f);
  IrradianceEstimator all({.k = 100000, .max_radius = 0.2f, .min_normal_cos = -2});
  const Irradiance both = all.Estimate(m.map(), {0.5f, 0.5f, 0}, {0, 0, 1});
  EXPECT_EQ(both.photons, 2 * up.photons);
}

TEST(Irradiance, EmptyAndDegenerateNeighbourhoods) {
  IrradianceEstimator est({.k = 10, .max_radius = 0.3f});
  const Irradiance none = est.Estimate(PhotonMap(), {0, 0, 0}, {0, 0, 1});
  EXPECT_EQ(none.photons, 0u);
  EXPECT_EQ(none.total.x, 0.0f);
  EXPECT_FLOAT_EQ(none.radius, 0.3f);
  // Far from every photon: nothing found.
  const OwnedMap one = Build({Photon({0, 0, 0}, {0, 0, 1}, 1, 0)});
  EXPECT_EQ(est.Estimate(one.map(), {5, 5, 5}, {0, 0, 1}).photons, 0u);
  // k coincident photons at the query point: r = 0, no density, no NaN or infinity.
  std::vector<PhotonImpact> same(20, Photon({1, 1, 1}, {0, 0, 1}, 1, 1));
  const OwnedMap m = Build(same);
  const Irradiance e = est.Estimate(m.map(), {1, 1, 1}, {0, 0, 1});
  EXPECT_EQ(e.photons, 10u);
  EXPECT_EQ(e.radius, 0.0f);
  EXPECT_EQ(e.total.x, 0.0f);
  // k larger than the map: every photon, the radius bound.
  IrradianceEstimator big({.k = 1000, .max_radius = 0.3f});
  const Irradiance b = big.Estimate(m.map(), {1, 1, 1.1f}, {0, 0, 1});
  EXPECT_EQ(b.photons, 20u);
  EXPECT_NEAR(b.total.x, 20 / (kPi * 0.09), 1e-4 * 20 / (kPi * 0.09));
}

TEST(Irradiance, IlluminanceOfWhiteLightIs683TimesIrradiance) {
  EXPECT_NEAR(kLuminousWeights.x + kLuminousWeights.y + kLuminousWeights.z, 1.0f, 1e-6f);
  EXPECT_NEAR(Illuminance({2, 2, 2}), 683.0f * 2, 1e-3f);
  EXPECT_NEAR(Illuminance({0, 1, 0}), 683.0f * 0.7152f, 1e-3f);
}

}  // namespace
}  // namespace cellar
