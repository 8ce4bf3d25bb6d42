// SplitMix64: a generator whose numbers are the same on every build (the modeler's, for buildings;
// tests that draw reproducible points).
//
// Generated buildings must be the same bytes for the same seed on every build, so the modeler
// uses this generator and its own integer-to-float conversions instead of std:: distributions,
// whose algorithms are left to each standard library.
//
// Thread safety: a SplitMix64 is a value; use one per thread.
#pragma once

#include <cstdint>

#include "base/mix.h"

namespace cellar {

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}

  // A stream for one part of the building (a room, a piece of furniture), independent of how many
  // numbers other parts drew: mixes the seed with the part's number.
  static SplitMix64 ForStream(uint64_t seed, uint64_t stream) {
    SplitMix64 mix(seed ^ (stream * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull));
    return SplitMix64(mix.Next());
  }

  uint64_t Next() {
    state_ += kSplitMix64Gamma;
    return SplitMix64Finalize(state_);
  }

  // Uniform in [0, 1): the top 53 bits, exactly representable.
  double Uniform() { return double(Next() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n); REQUIRES: n > 0. The multiply-shift keeps it portable and
  // unbiased enough for placing furniture.
  uint32_t Below(uint32_t n) { return uint32_t(((Next() >> 32) * uint64_t(n)) >> 32); }
  bool Chance(double p) { return Uniform() < p; }

 private:
  uint64_t state_;
};

}  // namespace cellar
