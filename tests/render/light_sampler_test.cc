// LightSampler (render/light_sampler.h): drawing a few lights per hit in proportion to an
// estimate is unbiased. The mean of the sampled shadow-ray weights over many hits' keys equals
// the exact unshadowed irradiance (every light, rect lights integrated), in rooms that see many
// lights, with the per-hit estimate and with the per-room one.
#include "render/light_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "base/math.h"
#include "base/mix.h"

namespace cellar {
namespace {

struct Rng {
  uint64_t s;
  float Next() {
    s += kSplitMix64Gamma;
    return float(SplitMix64Finalize(s) >> 40) * 0x1p-24f;
  }
};

// Lights scattered in and around the box [0,4]x[0,4]x[0,3]: point lights and ceiling panels
// facing down, some outside the box (lights of other rooms), powers over two decades.
std::vector<ShadingLight> ManyLights(int count, uint64_t seed) {
  Rng r{seed};
  std::vector<ShadingLight> out;
  for (int i = 0; i < count; ++i) {
    Light l;
    l.id = uint32_t(i);
    const float power = 10.0f * std::pow(10.0f, 2 * r.Next());
    l.power = {power, power * 0.8f, power * 0.6f};
    l.position = {-6 + 16 * r.Next(), -6 + 16 * r.Next(), 0.5f + 2.4f * r.Next()};
    if (i % 3 == 0) {
      l.kind = LightKind::kRect;
      l.position.z = 2.9f;
      l.edge_u = {0.6f, 0, 0};
      l.edge_v = {0, -0.6f, 0};  // Cross(u, v) points down
    }
    out.push_back(PlaceLight(l, {0, 0, 0}));
  }
  return out;
}

// Unshadowed irradiance at x (normal n) from every light, a rect by a 64 x 64 midpoint rule (the
// every-light estimator's expectation, to about 1e-4).
double Exact(const std::vector<ShadingLight>& lights, Vec3f x, Vec3f n) {
  double sum = 0;
  for (const ShadingLight& l : lights) {
    const int m = l.rect ? 64 : 1;
    double g = 0;
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < m; ++j) {
        Vec3f p = l.position;
        if (l.rect) p += l.edge_u * ((i + 0.5f) / m) + l.edge_v * ((j + 0.5f) / m);
        const Vec3f to = p - x;
        const double d2 = Dot(to, to), d = std::sqrt(d2);
        const double cs = Dot(n, to) / d, cl = l.rect ? -Dot(l.normal, to) / d : 1.0;
        if (cs > 0 && cl > 0) g += cs * cl / d2;
      }
    }
    sum += g / (m * m) * (double(l.scale.x) + l.scale.y + l.scale.z);
  }
  return sum;
}

void ExpectUnbiased(int lights_count, uint32_t rays_per_hit, bool expect_every_light,
                    bool per_hit) {
  const std::vector<ShadingLight> lights = ManyLights(lights_count, 7 + lights_count);
  LightSampler sampler;
  sampler.Reset(lights, {0, 0, 0}, {4, 4, 3}, rays_per_hit);
  ASSERT_EQ(sampler.every_light(), expect_every_light);
  const struct {
    Vec3f x, n;
  } points[] = {{{2, 2, 0}, {0, 0, 1}},      {{0.5f, 3.5f, 0}, {0, 0, 1}},
                {{0, 2, 1.5f}, {1, 0, 0}},   {{4, 1, 2.5f}, {-1, 0, 0}},
                {{1, 0, 0.3f}, {0, 1, 0}},   {{3, 3, 2.99f}, {0, 0, -1}}};
  constexpr int kHits = 40000;
  for (const auto& pt : points) {
    const double exact = Exact(lights, pt.x, pt.n);
    double sum = 0, sum2 = 0;
    uint64_t rays = 0;
    for (int k = 0; k < kHits; ++k) {
      double e = 0;
      sampler.Sample(pt.x, pt.n, SplitMix64Finalize(uint64_t(k) + 99), [&](Vec3f, float, Vec3f w, const ShadingLight&) {
        e += double(w.x) + w.y + w.z;
        ++rays;
      });
      sum += e;
      sum2 += e * e;
    }
    const double mean = sum / kHits;
    const double sd = std::sqrt(std::max(0.0, sum2 / kHits - mean * mean));
    // The mean of kHits independent draws is within 4 standard errors of its expectation with
    // probability 0.99994; the midpoint rule adds its own ~1e-4 of the exact value.
    const double tolerance = 4 * sd / std::sqrt(double(kHits)) + 2e-4 * exact;
    std::printf("%d lights, %u rays per hit (%s): %.4f against %.4f (+- %.4f), %.2f rays per hit\n",
                lights_count, rays_per_hit,
                expect_every_light ? "every light" : per_hit ? "per hit" : "per room", mean,
                exact, tolerance, double(rays) / kHits);
    EXPECT_NEAR(mean, exact, tolerance);
    if (!expect_every_light) {
      EXPECT_LE(double(rays) / kHits, double(rays_per_hit));
    }
  }
  (void)per_hit;
}

TEST(LightSampler, EveryLightModeIsTheAverageOfOneRayPerLight) { ExpectUnbiased(40, 0, true, false); }

TEST(LightSampler, DrawsFromThePerHitEstimateAreUnbiased) { ExpectUnbiased(60, 2, false, true); }

TEST(LightSampler, DrawsFromThePerRoomEstimateAreUnbiased) {
  ExpectUnbiased(300, 4, false, false);
}

// A corridor 40 m long under 300 lights: its box is cut into cells, each weighing its near
// lights more; the draws stay unbiased at both ends and in the middle.
TEST(LightSampler, DrawsInACorridorsCellsAreUnbiased) {
  Rng r{3};
  std::vector<ShadingLight> lights;
  for (uint32_t i = 0; i < 300; ++i) {
    Light l;
    l.id = i;
    const float p = 5 + 20 * r.Next();
    l.power = {p, p, p};
    l.position = {40 * r.Next(), 1 + 2 * r.Next(), 2.8f};
    lights.push_back(PlaceLight(l, {0, 0, 0}));
  }
  LightSampler sampler;
  sampler.Reset(lights, {0, 0, 0}, {40, 4, 3}, 4);
  ASSERT_FALSE(sampler.every_light());
  constexpr int kHits = 40000;
  for (float x : {0.5f, 20.0f, 39.5f}) {
    const Vec3f at{x, 2, 0}, n{0, 0, 1};
    const double exact = Exact(lights, at, n);
    double sum = 0, sum2 = 0;
    for (int k = 0; k < kHits; ++k) {
      double e = 0;
      sampler.Sample(at, n, SplitMix64Finalize(uint64_t(k) + 7), [&](Vec3f, float, Vec3f w, const ShadingLight&) {
        e += double(w.x) + w.y + w.z;
      });
      sum += e;
      sum2 += e * e;
    }
    const double mean = sum / kHits, sd = std::sqrt(std::max(0.0, sum2 / kHits - mean * mean));
    std::printf("corridor x = %.1f: %.4f against %.4f (sd of a hit %.4f)\n", x, mean, exact, sd);
    EXPECT_NEAR(mean, exact, 4 * sd / std::sqrt(double(kHits)));  // as ExpectUnbiased
  }
}

TEST(LightSampler, ARoomWithNoMoreLightsThanRaysShadesEveryLight) {
  ExpectUnbiased(3, 4, true, false);
}

// Only the lights that can light a point are drawn: a panel the point is behind, or that lies
// wholly behind the point's surface, has estimate 0.
TEST(LightSampler, EstimateIsZeroOnlyWhereALightCannotContribute) {
  Light l;
  l.kind = LightKind::kRect;
  l.position = {0, 0, 3};
  l.edge_u = {1, 0, 0};
  l.edge_v = {0, -1, 0};
  l.power = {100, 100, 100};
  const ShadingLight s = PlaceLight(l, {0, 0, 0});
  EXPECT_GT(LightSampler::Estimate(s, {0.5f, -0.5f, 0}, {0, 0, 1}), 0);
  EXPECT_EQ(LightSampler::Estimate(s, {0.5f, -0.5f, 4}, {0, 0, -1}), 0);  // above the panel
  // A wall whose plane cuts the panel: the centre is behind it, a corner in front.
  EXPECT_GT(LightSampler::Estimate(s, {0.9f, -0.5f, 2}, {-1, 0, 0}), 0);
  EXPECT_EQ(LightSampler::Estimate(s, {1.1f, -0.5f, 2}, {1, 0, 0}), 0);
}

}  // namespace
}  // namespace cellar
