// A pass over many values of one transaction, in an order of the caller's, with their pages asked
// for ahead of it (Transaction::WillNeed).
//
// A database larger than the page cache, read by page faults, reads the disk's whole readahead
// window (8 MiB on this machine) around every page it touches; values written over a long run lie
// scattered in the file, so most of each window is evicted before anything uses it (verify read
// 192 GiB of a 61 GiB Tower_100 that way). Asked for a slice ahead, each value's pages are read
// alone, while the pass works on the slice before. Pair it with EnvOptions::no_readahead, or the
// faults of the B-tree pages still read their windows.

#ifndef CELLAR_ENGINE_READ_AHEAD_H_
#define CELLAR_ENGINE_READ_AHEAD_H_

#include <cstddef>
#include <cstdint>

#include "engine/env.h"

namespace cellar {

// Bytes of values asked for ahead of a pass: enough to keep the disk busy, little enough that
// what was read is still cached when the pass reaches it.
inline constexpr uint64_t kReadAheadBytes = uint64_t(64) << 20;

// Calls fn(begin, end) over consecutive ranges covering [0, n), each holding about `slice_bytes`
// of values (at least one value), having asked `txn` for the pages of value_at(i) for every i of
// the range after the one fn is given. value_at(i) is a ByteView this transaction gave.
template <typename ValueAt, typename Fn>
void ForEachSliceReadAhead(const Transaction& txn, size_t n, const ValueAt& value_at, Fn&& fn,
                           uint64_t slice_bytes = kReadAheadBytes) {
  auto slice_end = [&](size_t begin) {
    uint64_t bytes = 0;
    size_t end = begin;
    while (end < n && (end == begin || bytes < slice_bytes)) bytes += value_at(end++).size();
    return end;
  };
  auto ask = [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) txn.WillNeed(value_at(i));
  };
  size_t begin = 0, end = slice_end(0);
  ask(begin, end);
  while (begin < n) {
    const size_t next_end = slice_end(end);
    ask(end, next_end);
    fn(begin, end);
    begin = end;
    end = next_end;
  }
}

}  // namespace cellar

#endif  // CELLAR_ENGINE_READ_AHEAD_H_
