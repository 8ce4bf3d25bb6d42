#include "tracer/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "schema/pending_records.h"

namespace cellar {
namespace {

TEST(PathRandom, IsAPureFunctionOfItsCounters) {
  PathRandom a(7, MakePathId(3, 99), 4), b(7, MakePathId(3, 99), 4);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.NextU64(), b.NextU64());
  PathRandom c(7, MakePathId(3, 99), 5), d(8, MakePathId(3, 99), 4);
  PathRandom e(7, MakePathId(3, 99), 4);
  const uint64_t first = e.NextU64();
  EXPECT_NE(c.NextU64(), first);
  EXPECT_NE(d.NextU64(), first);
}

// The tracer starts each reflection's numbers from the path's key: they must be the numbers of
// the three-argument form, or a resumed run (and every digest) would change with the code path.
TEST(PathRandom, KeyedNumbersAreThoseOfTheSeedAndPath) {
  for (uint64_t seed : {uint64_t(1), uint64_t(7), ~uint64_t(0)}) {
    for (uint32_t event : {0u, 1u, 63u, PathRandom::kEmission}) {
      const uint64_t path = MakePathId(3, 99);
      PathRandom plain(seed, path, event), keyed(PathKey(seed, path), event);
      for (int i = 0; i < 8; ++i) EXPECT_EQ(plain.NextU64(), keyed.NextU64());
    }
  }
}

// Chi-square test of uniformity over 64 bins, on the first draw of many distinct paths (the draws
// the tracer actually uses). With 63 degrees of freedom the statistic has mean 63 and standard
// deviation sqrt(126) ~ 11.2; 63 + 6 * 11.2 ~ 130 is exceeded by a uniform source with
// probability well below 1e-6.
TEST(PathRandom, FirstDrawsAcrossPathsAreUniform) {
  constexpr int kBins = 64;
  constexpr int kDraws = 640000;
  std::vector<int> bins(kBins, 0);
  for (int i = 0; i < kDraws; ++i) {
    PathRandom r(1, uint64_t(i), 0);
    float u = r.Uniform();
    ASSERT_GE(u, 0.0f);
    ASSERT_LT(u, 1.0f);
    bins[int(u * kBins)]++;
  }
  const double expected = double(kDraws) / kBins;
  double chi2 = 0;
  for (int b : bins) chi2 += (b - expected) * (b - expected) / expected;
  EXPECT_LT(chi2, 130.0);
}

}  // namespace
}  // namespace cellar
