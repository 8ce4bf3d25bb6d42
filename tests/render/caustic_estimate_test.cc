// The caustic map's sample-point estimate (render/portal_gather.h): an isolated caustic photon
// is a faint spot that fades to zero at its edge, not a bright disc; a dense caustic stays sharp;
// the power adds up.
#include <gtest/gtest.h>

#include <cmath>

#include "base/math.h"
#include "base/mix.h"
#include "render/photon_map.h"
#include "render/portal_gather.h"

namespace cellar {
namespace {

constexpr uint32_t kM = 40;
constexpr float kMaxH = 0.3f;
constexpr uint32_t kCap = 4 * kM;

PhotonImpact Photon(float x, float y, float power) {
  PhotonImpact p{};
  p.position[0] = x;
  p.position[1] = y;
  p.position[2] = 0;
  EncodeRgbe({power, power, power}, p.power);
  EncodeOctahedral({0, 0, 1}, p.normal);
  p.bounce = 1;
  return p;
}

// A caustic on the floor z = 0: 2000 photons uniform in a disc of radius 0.1 m at the origin, and
// four isolated photons more than 2 max_h from everything.
struct Caustic {
  std::vector<PhotonNode> tree;
  std::vector<float> h;
  PhotonMap map;
  double power = 0;  // of every photon, as stored
};

Caustic MakeCaustic() {
  Caustic c;
  uint64_t s = 7;
  auto next = [&s] {
    s = SplitMix64Next(s);
    return float(double(s >> 11) * 0x1p-53);
  };
  std::vector<PhotonImpact> photons;
  while (photons.size() < 2000) {
    const float x = 0.2f * next() - 0.1f, y = 0.2f * next() - 0.1f;
    if (x * x + y * y <= 0.01f) photons.push_back(Photon(x, y, 0.01f));
  }
  for (float x : {1.0f, -1.0f}) {
    for (float y : {1.0f, -1.0f}) photons.push_back(Photon(x, y, 0.01f));
  }
  PhotonMapHeader header;
  BuildLeftBalancedKdTree(photons, &c.tree, &header);
  c.map = PhotonMap(c.tree.data(), c.tree.size(), header.frame);
  std::vector<FoundPhoton> scratch(kCap);
  for (size_t i = 0; i < c.tree.size(); ++i) {
    c.h.push_back(CausticBandwidth(c.map, i, kM, kMaxH, scratch.data()));
    c.power += DecodeRgbe(c.tree[i].power).x;
  }
  return c;
}

double E(const Caustic& c, float x, float y) {
  std::vector<FoundPhoton> scratch(kCap);
  return CausticIrradiance(c.map, c.h.data(), kMaxH, kCap, {x, y, 0}, {0, 0, 1}, scratch.data()).x;
}

TEST(CausticEstimate, IsolatedPhotonFadesToZeroAtItsEdge) {
  const Caustic c = MakeCaustic();
  const double p = DecodeRgbe(Photon(0, 0, 0.01f).power).x;
  const double peak = 2 * p / (kPi * kMaxH * kMaxH);
  for (float x : {1.0f, -1.0f}) {
    for (float y : {1.0f, -1.0f}) {
      EXPECT_NEAR(E(c, x, y), peak, 1e-5 * peak);
      // Epanechnikov: 2 (1 - d^2/h^2) / (pi h^2), continuous at the edge.
      EXPECT_NEAR(E(c, x + 0.99f * kMaxH, y), peak * (1 - 0.99 * 0.99), 1e-3 * peak);
      EXPECT_EQ(E(c, x + 1.01f * kMaxH, y), 0);
    }
  }
  // The old estimate (k nearest within 0.1 m, constant kernel) showed p / (pi 0.1^2), flat to
  // its edge: 4.5 times this peak.
  EXPECT_LT(peak, p / (kPi * 0.01) / 4);
}

TEST(CausticEstimate, DenseCausticStaysSharp) {
  const Caustic c = MakeCaustic();
  // 2000 photons over pi 0.1^2: the 40th neighbour is about sqrt(40 / (pi 63,700)) = 1.4 cm away.
  for (size_t i = 0; i < c.tree.size(); ++i) {
    const Vec3f x = c.map.Position(i);
    const float r = std::hypot(x.x, x.y);
    if (r < 0.08f) {
      EXPECT_LT(c.h[i], 0.03f);
    }
  }
  // Inside, the density 2000 p / (pi 0.1^2); the estimate sums about 40 photons' kernels
  // (relative deviation about 1 / sqrt(40) = 16%; 5 of them allowed).
  const double p = c.power / c.tree.size();
  const double inside = 2000 * p / (kPi * 0.01);
  EXPECT_NEAR(E(c, 0.02f, -0.03f), inside, 5 * 0.16 * inside);
  // 5 cm outside the caustic's edge nothing is left of it.
  EXPECT_EQ(E(c, 0.15f, 0), 0);
}

// Each photon's kernel integrates to 1 over the floor, so the midpoint sum of E over a grid of
// spacing g equals the stored power up to the midpoint rule's error, which for a kernel of radius
// h is of order g^2 / h^2 relative (the Laplacian term g^2 / 24 integrated over the disc and the
// kink at the edge): allowed 2 g^2 / h_min^2 per region.
TEST(CausticEstimate, PowerAddsUp) {
  const Caustic c = MakeCaustic();
  float h_min = kMaxH;
  for (float h : c.h) h_min = std::min(h_min, h);
  ASSERT_GT(h_min, 0.002f);
  double sum = 0;
  const float g = 0.001f;  // the caustic: [-0.15, 0.15]^2
  for (int i = 0; i < 300; ++i) {
    for (int j = 0; j < 300; ++j) sum += E(c, -0.15f + g * (i + 0.5f), -0.15f + g * (j + 0.5f));
  }
  sum *= double(g) * g;
  const double cluster = c.power * 2000 / c.tree.size();
  EXPECT_NEAR(sum, cluster, 2 * (g / h_min) * (g / h_min) * cluster) << "h_min " << h_min;
  // The isolated photons, each over [x - 0.35, x + 0.35]^2 at 1 cm.
  double isolated = 0;
  const float gi = 0.01f;
  for (float x : {1.0f, -1.0f}) {
    for (float y : {1.0f, -1.0f}) {
      for (int i = 0; i < 70; ++i) {
        for (int j = 0; j < 70; ++j) {
          isolated += E(c, x - 0.35f + gi * (i + 0.5f), y - 0.35f + gi * (j + 0.5f));
        }
      }
    }
  }
  isolated *= double(gi) * gi;
  const double four = c.power * 4 / c.tree.size();
  EXPECT_NEAR(isolated, four, 2 * (gi / kMaxH) * (gi / kMaxH) * four);
}

}  // namespace
}  // namespace cellar
