// XXH3-64, the hash of every checksum and content hash Cellar computes (record checksums, grid
// geometry hashes, `cellar digest`). One place calls libxxhash, so that every caller gets its
// fastest code: see hash.cc.
#pragma once

#include <cstddef>
#include <cstdint>

struct XXH3_state_s;

namespace cellar {

// XXH3-64 of data[0..size) with `seed`: the values of libxxhash's XXH3_64bits_withSeed.
uint64_t Xxh3(const void* data, size_t size, uint64_t seed = 0);

// XXH3-64 of the concatenation of every Update's bytes (XXH3_64bits_reset, _update, _digest).
class Xxh3Stream {
 public:
  Xxh3Stream();
  ~Xxh3Stream();
  Xxh3Stream(const Xxh3Stream&) = delete;
  Xxh3Stream& operator=(const Xxh3Stream&) = delete;

  void Update(const void* data, size_t size);
  uint64_t Digest() const;

 private:
  XXH3_state_s* state_;
};

}  // namespace cellar
