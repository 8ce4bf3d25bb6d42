// Byte views.
//
// ByteView is a non-owning (pointer, size) view of bytes, like LevelDB's Slice; it is valid as
// long as the memory it points at.
//
// MappedBytes and MappedArray<T> are views into LMDB's memory map, returned by a transaction. They
// are valid only until the end of the transaction that returned them, or until the next write in
// that transaction (LMDB's rule for mdb_get values); the transaction's name is in the type to keep
// that in sight. They are never freed by their holder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

namespace cellar {

class ByteView {
 public:
  ByteView() = default;
  ByteView(const void* data, size_t size) : data_(static_cast<const uint8_t*>(data)), size_(size) {}
  ByteView(const std::string& s) : ByteView(s.data(), s.size()) {}  // NOLINT: implicit by design
  ByteView(std::string_view s) : ByteView(s.data(), s.size()) {}    // NOLINT: implicit by design

  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  uint8_t operator[](size_t i) const { return data_[i]; }
  ByteView substr(size_t pos, size_t n) const { return ByteView(data_ + pos, n); }
  ByteView substr(size_t pos) const { return ByteView(data_ + pos, size_ - pos); }
  std::string ToString() const { return std::string(reinterpret_cast<const char*>(data_), size_); }
  bool operator==(const ByteView& o) const {
    return size_ == o.size_ && (size_ == 0 || std::memcmp(data_, o.data_, size_) == 0);
  }

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

// Lowercase hex of the bytes, with a '.' after every group of `group` bytes when group > 0.
std::string HexString(ByteView bytes, size_t group = 0);

// A view of bytes inside the memory map of one transaction. See the file comment for its lifetime.
class MappedBytes {
 public:
  MappedBytes() = default;
  explicit MappedBytes(ByteView bytes) : bytes_(bytes) {}
  const uint8_t* data() const { return bytes_.data(); }
  size_t size() const { return bytes_.size(); }
  ByteView bytes() const { return bytes_; }

 private:
  ByteView bytes_;
};

// A typed, read-only array in the memory map. Construction checks that the bytes are a whole number
// of T and aligned for T, so a T is never read through a misaligned pointer. Same lifetime as
// MappedBytes.
template <typename T>
class MappedArray {
  static_assert(std::is_trivially_copyable_v<T>, "MappedArray holds plain structs only");

 public:
  MappedArray() = default;

  // Returns false (and leaves *out empty) when the size or the alignment does not fit T.
  static bool FromBytes(ByteView bytes, MappedArray* out) {
    if (bytes.size() % sizeof(T) != 0 ||
        reinterpret_cast<uintptr_t>(bytes.data()) % alignof(T) != 0) {
      *out = MappedArray();  // never a stale view of earlier bytes
      return false;
    }
    out->data_ = reinterpret_cast<const T*>(bytes.data());
    out->size_ = bytes.size() / sizeof(T);
    return true;
  }

  const T* data() const { return data_; }
  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const T& operator[](size_t i) const { return data_[i]; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }

 private:
  const T* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace cellar
