// The one place where Cellar turns values into bytes and back.
//
// Record payloads are little-endian (the byte order of every machine Cellar builds on: the build
// refuses a big-endian target). Keys are big-endian, so that LMDB's lexicographic order of the
// bytes is the numeric order of (room id, sequence).
//
// ByteWriter appends to a std::string. ByteReader reads from a ByteView with bounds checks; a read
// past the end sets a sticky failure flag and returns zeros, so a decoder checks ok() once at the
// end instead of after every field.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "engine/bytes.h"

namespace cellar {

static_assert(std::endian::native == std::endian::little,
              "Cellar's record formats are little-endian; big-endian hosts are not supported");

// --- Keys: big-endian -------------------------------------------------------------------------

inline void PutBigEndian32(std::string* dst, uint32_t v) {
  char b[4] = {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
  dst->append(b, 4);
}
inline void PutBigEndian64(std::string* dst, uint64_t v) {
  PutBigEndian32(dst, uint32_t(v >> 32));
  PutBigEndian32(dst, uint32_t(v));
}
inline uint32_t GetBigEndian32(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}
inline uint64_t GetBigEndian64(const uint8_t* p) {
  return (uint64_t(GetBigEndian32(p)) << 32) | GetBigEndian32(p + 4);
}

// --- Payloads: little-endian ------------------------------------------------------------------

class ByteWriter {
 public:
  explicit ByteWriter(std::string* dst) : dst_(dst) {}

  void U8(uint8_t v) { dst_->push_back(char(v)); }
  void U16(uint16_t v) { Raw(&v, 2); }
  void U32(uint32_t v) { Raw(&v, 4); }
  void U64(uint64_t v) { Raw(&v, 8); }
  void I32(int32_t v) { Raw(&v, 4); }
  void F32(float v) { Raw(&v, 4); }
  void F64(double v) { Raw(&v, 8); }
  // A length-prefixed (u32) string.
  void String(const std::string& s) {
    U32(uint32_t(s.size()));
    Raw(s.data(), s.size());
  }
  // Plain structs written as their in-memory layout; their layout is pinned by static_asserts
  // next to their definitions and drawn in docs/record-format.md.
  template <typename T>
  void Array(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    U32(uint32_t(v.size()));
    Raw(v.data(), v.size() * sizeof(T));
  }
  void Raw(const void* p, size_t n) { dst_->append(static_cast<const char*>(p), n); }
  // Pads with zero bytes until the output size is a multiple of `alignment`.
  void PadTo(size_t alignment) {
    while (dst_->size() % alignment != 0) dst_->push_back('\0');
  }
  size_t size() const { return dst_->size(); }

 private:
  std::string* dst_;
};

class ByteReader {
 public:
  explicit ByteReader(ByteView src) : src_(src) {}

  uint8_t U8() { return Fixed<uint8_t>(); }
  uint16_t U16() { return Fixed<uint16_t>(); }
  uint32_t U32() { return Fixed<uint32_t>(); }
  uint64_t U64() { return Fixed<uint64_t>(); }
  int32_t I32() { return Fixed<int32_t>(); }
  float F32() { return Fixed<float>(); }
  double F64() { return Fixed<double>(); }
  std::string String() {
    uint32_t n = U32();
    if (!Need(n)) return {};
    std::string s(reinterpret_cast<const char*>(src_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  // Reads a u32 count then that many T; refuses counts above `max_count` or past the end.
  template <typename T>
  void Array(std::vector<T>* out, uint32_t max_count = UINT32_MAX) {
    static_assert(std::is_trivially_copyable_v<T>);
    uint32_t n = U32();
    if (n > max_count || !Need(uint64_t(n) * sizeof(T))) {
      out->clear();
      ok_ = false;
      return;
    }
    const uint8_t* first = src_.data() + pos_;
    if (reinterpret_cast<uintptr_t>(first) % alignof(T) == 0) {
      // One pass: the elements are copied into the new storage, which is not zeroed first. A
      // room load reads about a megabyte of arrays this way.
      const T* items = reinterpret_cast<const T*>(first);
      out->assign(items, items + n);
    } else {
      out->resize(n);
      if (n) std::memcpy(out->data(), first, size_t(n) * sizeof(T));
    }
    pos_ += size_t(n) * sizeof(T);
  }
  // A view of the next n bytes, without copying.
  ByteView View(size_t n) {
    if (!Need(n)) return {};
    ByteView v = src_.substr(pos_, n);
    pos_ += n;
    return v;
  }
  void SkipTo(size_t alignment) {
    size_t target = (pos_ + alignment - 1) / alignment * alignment;
    if (!Need(target - pos_)) return;
    pos_ = target;
  }

  bool ok() const { return ok_; }
  size_t remaining() const { return src_.size() - pos_; }
  size_t position() const { return pos_; }
  // True when every byte was consumed and no read failed.
  bool Done() const { return ok_ && pos_ == src_.size(); }

 private:
  bool Need(uint64_t n) {
    if (!ok_ || n > src_.size() - pos_) {
      ok_ = false;
      return false;
    }
    return true;
  }
  template <typename T>
  T Fixed() {
    T v{};
    if (!Need(sizeof(T))) return v;
    std::memcpy(&v, src_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }

  ByteView src_;
  size_t pos_ = 0;
  bool ok_ = true;
};

}  // namespace cellar
