// PageAlias: several page-aligned byte ranges of the memory map seen as one contiguous range.
//
// LMDB keeps a large value in a run of contiguous pages (an overflow run), but two values are
// wherever the allocator found room for each. A record that would need more contiguous pages
// than the freed runs hold can instead be stored as several records, and a reader that needs its
// bytes contiguous (a kd-tree read in place) maps the same file pages again, one range after the
// other, into fresh address space: the same page cache pages, no copy. Each range must start at a
// page boundary of the file and each but the last be a whole number of pages; a value's bytes
// start kLmdbPageHeader bytes into its run's first page, so a writer that wants a range aliased
// puts it at a page boundary inside its value (Transaction::AliasPages checks, never assumes).
//
// Lifetime: the alias shows what the ranges held while the transaction that gave them lives; it
// must not be used after that transaction ends (LMDB may then reuse the pages). Move-only; the
// destructor unmaps.
#pragma once

#include <cstddef>
#include <cstdint>

namespace cellar {

// Where LMDB puts a value kept in an overflow run: this many bytes (the page header) into the
// run's first page.
inline constexpr size_t kLmdbPageHeader = 16;

class PageAlias {
 public:
  PageAlias() = default;
  ~PageAlias() { Reset(); }
  PageAlias(PageAlias&& other) noexcept : data_(other.data_), bytes_(other.bytes_) {
    other.data_ = nullptr;
    other.bytes_ = 0;
  }
  PageAlias& operator=(PageAlias&& other) noexcept {
    if (this != &other) {
      Reset();
      data_ = other.data_;
      bytes_ = other.bytes_;
      other.data_ = nullptr;
      other.bytes_ = 0;
    }
    return *this;
  }
  PageAlias(const PageAlias&) = delete;
  PageAlias& operator=(const PageAlias&) = delete;

  // The ranges end to end (writable only when the alias was made writable).
  uint8_t* data() const { return data_; }
  // Whole pages: the ranges' bytes rounded up to the page after the last.
  size_t bytes() const { return bytes_; }
  bool empty() const { return data_ == nullptr; }
  void Reset();

 private:
  friend class Transaction;
  uint8_t* data_ = nullptr;
  size_t bytes_ = 0;
};

}  // namespace cellar
