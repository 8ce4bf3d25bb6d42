#include "engine/hash.h"

#include <xxhash.h>

#include "base/check.h"

#if defined(__x86_64__)
// Redirects the XXH3 entry points to libxxhash's runtime dispatch, which runs the widest vector
// code the CPU has (AVX-512 or AVX2) where the plain entry points run the library's SSE2 build:
// 70 against 17 GB/s on 1 MiB here. The values are the same.
#include <xxh_x86dispatch.h>
#endif

namespace cellar {
namespace {

#if defined(__x86_64__)
// The dispatched code returns with the upper halves of the vector registers in use (no
// vzeroupper). Every legacy SSE instruction that runs after it, ours, LZ4's, glibc's, then pays
// for that state: the library's own SSE2 hash ran at 4 GB/s instead of 17 after one dispatched
// call, and decoding a room took 1.30 ms instead of 0.74. Clearing the state after each call
// costs one instruction.
__attribute__((target("avx"))) void ZeroUpperHalves() { __builtin_ia32_vzeroupper(); }

inline void AfterDispatch() {
  static const bool has_avx = (__builtin_cpu_init(), __builtin_cpu_supports("avx"));
  if (has_avx) ZeroUpperHalves();
}
#else
inline void AfterDispatch() {}
#endif

}  // namespace

uint64_t Xxh3(const void* data, size_t size, uint64_t seed) {
  const uint64_t h = XXH3_64bits_withSeed(data, size, seed);
  AfterDispatch();
  return h;
}

Xxh3Stream::Xxh3Stream() : state_(XXH3_createState()) {
  CELLAR_CHECK_NE(state_, nullptr, "XXH3_createState: out of memory");
  XXH3_64bits_reset(state_);
}

Xxh3Stream::~Xxh3Stream() { XXH3_freeState(state_); }

void Xxh3Stream::Update(const void* data, size_t size) {
  XXH3_64bits_update(state_, data, size);
  AfterDispatch();
}

uint64_t Xxh3Stream::Digest() const {
  const uint64_t h = XXH3_64bits_digest(state_);
  AfterDispatch();
  return h;
}

}  // namespace cellar
