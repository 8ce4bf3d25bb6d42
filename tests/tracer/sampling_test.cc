// tracer/sampling.h: the azimuth polynomials against libm in double, on a dense grid of u, at the
// quadrant boundaries and at random points, and the directions' lengths and hemisphere.
#include "tracer/sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace cellar {
namespace {

// CirclePoint's error: the Taylor remainders (below 2.5e-8), the rounding of a (half an ulp of
// pi / 4, 3e-8, passed on with a derivative of at most 1) and of the polynomials' Horner steps in
// float (a few ulps of values up to 1, 6e-8 each): 3e-7 bounds the sum. Measured on 2^24 values
// of u: 9.3e-8 at most, where libm's sincosf of the float 2 pi u (what the tracer used before)
// is off by up to 4.1e-7, the rounding of 2 pi u near 2 pi.
constexpr double kCircleError = 3e-7;

double MaxCircleError(const std::vector<float>& us) {
  double worst = 0;
  for (float u : us) {
    float c, s;
    CirclePoint(u, &c, &s);
    const double phi = 2 * M_PI * double(u) - M_PI / 4;
    worst =
        std::max({worst, std::abs(double(c) - std::cos(phi)), std::abs(double(s) - std::sin(phi))});
  }
  return worst;
}

TEST(Sampling, CirclePointIsTheCircleAtTwoPiUMinusAQuarterPi) {
  std::vector<float> us;
  for (int i = 0; i < (1 << 20); ++i) us.push_back(float(i) / float(1 << 20));
  for (int q = 0; q <= 4; ++q) {  // the 64 floats on either side of every quadrant boundary
    float up = float(q) / 4, down = up;
    for (int k = 0; k < 64; ++k) {
      if (up < 1.0f) us.push_back(up);
      if (down >= 0.0f && down < 1.0f) us.push_back(down);
      up = std::nextafter(up, 2.0f);
      down = std::nextafter(down, -1.0f);
    }
  }
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  for (int i = 0; i < 1000000; ++i) us.push_back(uni(rng));
  EXPECT_LT(MaxCircleError(us), kCircleError);
}

TEST(Sampling, DirectionsAreUnitAndOnTheNormalsSide) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  std::normal_distribution<float> g(0, 1);
  for (int i = 0; i < 200000; ++i) {
    const Vec3f n = Normalize(Vec3f{g(rng), g(rng), g(rng)});
    const Vec3f d = CosineHemisphere(n, uni(rng), uni(rng));
    EXPECT_NEAR(Length(d), 1.0f, 1e-6f);
    EXPECT_GE(Dot(d, n), -1e-6f);
    const Vec3f s = UniformSphere(uni(rng), uni(rng));
    EXPECT_NEAR(Length(s), 1.0f, 1e-6f);
  }
}

// The mean of cos(theta) about the normal is 2/3 for a cosine-weighted hemisphere; its standard
// error over N draws is sqrt(1/2 - 4/9) / sqrt(N) (E[cos^2] = 1/2), and 5 of them is the bound.
TEST(Sampling, CosineHemisphereHasTheCosineMean) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  const Vec3f n = Normalize(Vec3f{0.3f, -0.5f, 0.8f});
  Vec3f t, b;
  OrthonormalBasis(n, &t, &b);
  const int kDraws = 1000000;
  double sum = 0, sum_x = 0;
  for (int i = 0; i < kDraws; ++i) {
    const Vec3f d = CosineHemisphere(n, uni(rng), uni(rng));
    sum += Dot(d, n);
    sum_x += Dot(d, t);  // 0 on average: the azimuth is uniform
  }
  const double se = std::sqrt(0.5 - 4.0 / 9.0) / std::sqrt(double(kDraws));
  EXPECT_NEAR(sum / kDraws, 2.0 / 3.0, 5 * se);
  // E[(d.t)^2] = E[sin^2 theta] E[cos^2 phi] = (1/2)(1/2) = 1/4.
  EXPECT_NEAR(sum_x / kDraws, 0.0, 5 * std::sqrt(0.25 / kDraws));
}

}  // namespace
}  // namespace cellar
