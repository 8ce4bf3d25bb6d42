// Xxh3 and Xxh3Stream give libxxhash's XXH3-64 values (the record checksums on disk depend on
// them), whichever vector code the dispatch runs.
#include "engine/hash.h"

#include <gtest/gtest.h>
#include <xxhash.h>

#include <cstdint>
#include <random>
#include <vector>

namespace cellar {
namespace {

std::vector<uint8_t> RandomBytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> b(n);
  for (uint8_t& x : b) x = uint8_t(rng());
  return b;
}

TEST(Hash, Xxh3IsTheLibrarysXxh3ForEverySizeClass) {
  // XXH3 has separate code for 0, 1-3, 4-8, 9-16, 17-128, 129-240 bytes and the long loop.
  for (size_t n : {0, 1, 3, 4, 8, 9, 16, 17, 128, 129, 240, 241, 1000, 4096, 1 << 20}) {
    const std::vector<uint8_t> b = RandomBytes(n, uint32_t(n));
    for (uint64_t seed : {uint64_t(0), uint64_t(0x9E3779B97F4A7C15)}) {
      EXPECT_EQ(Xxh3(b.data(), n, seed), XXH3_64bits_withSeed(b.data(), n, seed)) << n;
    }
  }
}

TEST(Hash, StreamIsTheHashOfTheConcatenation) {
  const std::vector<uint8_t> b = RandomBytes(3 << 20, 1);
  for (size_t split : {size_t(0), size_t(1), size_t(250), size_t(1) << 20}) {
    Xxh3Stream s;
    s.Update(b.data(), split);
    s.Update(b.data() + split, b.size() - split);
    EXPECT_EQ(s.Digest(), XXH3_64bits(b.data(), b.size())) << split;
  }
  Xxh3Stream empty;
  EXPECT_EQ(empty.Digest(), XXH3_64bits(nullptr, 0));
}

}  // namespace
}  // namespace cellar
