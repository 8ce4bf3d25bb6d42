// 64-bit integer mixing: SplitMix64's parts (Steele, Lea and Flood, "Fast splittable
// pseudorandom number generators", 2014), one definition each.
//
// Their outputs are part of Cellar's results (photon paths, camera samples, generated buildings):
// a change to any constant here changes every database and image, so they never change.
#pragma once

#include <cstdint>

namespace cellar {

// SplitMix64's increment: the state of a SplitMix64 generator advances by this per number.
inline constexpr uint64_t kSplitMix64Gamma = 0x9e3779b97f4a7c15ull;

// SplitMix64's finalizer: a bijective 64-bit mix with full avalanche (every input bit flips
// every output bit with probability about 1/2). Finalize(0) == 0.
constexpr uint64_t SplitMix64Finalize(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// The number a SplitMix64 generator in state `state` returns next (its state then being
// state + kSplitMix64Gamma): SplitMix64Finalize(state + kSplitMix64Gamma). Also bijective, and
// unlike the finalizer it maps 0 to a well-mixed value.
constexpr uint64_t SplitMix64Next(uint64_t state) {
  return SplitMix64Finalize(state + kSplitMix64Gamma);
}

}  // namespace cellar
