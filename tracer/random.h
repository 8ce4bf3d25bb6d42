// Counter-based random numbers for photon paths.
//
// Every random number a photon uses is a pure function of (seed, path id, event), where the path
// id names the light and the photon's index and the event is the reflection count (or kEmission).
// So the photons stored never depend on the order rooms are visited, on the number of threads or
// on where a run was interrupted and resumed: a pending photon carries its path id and bounce, and
// continues with exactly the numbers it would have drawn without the interruption.
#pragma once

#include <cstdint>

#include "base/mix.h"

namespace cellar {

// What the numbers of every event of one path share: (seed, path id), mixed. A photon computes it
// once, so that each of its reflections pays one mix to start its numbers instead of three.
struct PathKey {
  uint64_t bits;
  PathKey(uint64_t seed, uint64_t path_id)
      : bits(SplitMix64Finalize(seed ^ 0x5851f42d4c957f2dull) ^ SplitMix64Finalize(path_id)) {}
};

class PathRandom {
 public:
  static constexpr uint32_t kEmission = 0xFFFFFFFFu;

  PathRandom(uint64_t seed, uint64_t path_id, uint32_t event)
      : PathRandom(PathKey(seed, path_id), event) {}
  // The same numbers as PathRandom(seed, path_id, event) for key = PathKey(seed, path_id).
  PathRandom(PathKey key, uint32_t event)
      : state_(SplitMix64Finalize(key.bits ^ (uint64_t(event) * kSplitMix64Gamma))) {}

  uint64_t NextU64() {
    state_ += kSplitMix64Gamma;
    return SplitMix64Finalize(state_);
  }
  // Uniform in [0, 1), 24 random bits (every float in the range is exactly representable).
  float Uniform() { return float(NextU64() >> 40) * (1.0f / 16777216.0f); }

 private:
  uint64_t state_;
};

}  // namespace cellar
