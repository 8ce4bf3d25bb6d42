#include "base/mix.h"

#include <gtest/gtest.h>

namespace cellar {
namespace {

// SplitMix64's published outputs for seed 0 (the reference implementation's first numbers): they
// pin both functions, whose outputs every photon path, camera sample and generated building uses.
TEST(MixTest, SplitMix64MatchesTheReferenceSequence) {
  uint64_t state = 0;
  const uint64_t expected[] = {0xe220a8397b1dcdafull, 0x6e789e6aa1b965f4ull, 0x06c45d188009454full};
  for (uint64_t e : expected) {
    EXPECT_EQ(SplitMix64Next(state), e);
    state += kSplitMix64Gamma;
    EXPECT_EQ(SplitMix64Finalize(state), e);
  }
}

TEST(MixTest, FinalizerFixesZero) {
  static_assert(SplitMix64Finalize(0) == 0);
  static_assert(SplitMix64Next(0) == SplitMix64Finalize(kSplitMix64Gamma));
}

}  // namespace
}  // namespace cellar
