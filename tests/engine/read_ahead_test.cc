// Tests of the read-ahead contract of engine/env.h: Transaction::WillNeed reads a view's pages
// without touching them, and an environment opened with EnvOptions::no_readahead reads only the
// page a fault needs; and of engine/read_ahead.h: a pass covers its values in order, in slices,
// each slice asked for before the pass works on the one before it. Residency is what mincore(2)
// reports of the map's pages, after the file's pages were dropped from the page cache
// (posix_fadvise DONTNEED, once they are on disk).
#include "engine/read_ahead.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "engine/env.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

constexpr size_t kValueBytes = size_t(32) << 20;  // far more than any readahead window

size_t PageBytes() { return size_t(::sysconf(_SC_PAGESIZE)); }

// Pages of `bytes` (whole pages inside it) in the page cache.
size_t ResidentPages(ByteView bytes) {
  const size_t page = PageBytes();
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(bytes.data()) + page - 1) / page * page;
  const uintptr_t end = (reinterpret_cast<uintptr_t>(bytes.data()) + bytes.size()) / page * page;
  std::vector<unsigned char> vec((end - begin) / page);
  if (::mincore(reinterpret_cast<void*>(begin), end - begin, vec.data()) != 0) return SIZE_MAX;
  size_t n = 0;
  for (unsigned char v : vec) n += v & 1;
  return n;
}

size_t WholePages(ByteView bytes) {
  const size_t page = PageBytes();
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(bytes.data()) + page - 1) / page * page;
  const uintptr_t end = (reinterpret_cast<uintptr_t>(bytes.data()) + bytes.size()) / page * page;
  return (end - begin) / page;
}

// Writes one value of kValueBytes under "big" and drops the file's pages from the page cache.
// False (the test skips) where the file system keeps them (tmpfs and the like).
bool WriteAndDrop(const std::string& dir, const EnvOptions& options) {
  std::unique_ptr<Environment> env;
  EXPECT_OK(Environment::Open(dir, options, &env));
  Table t;
  EXPECT_OK(env->GetTable("alpha", &t));
  std::string value(kValueBytes, '\0');
  for (size_t i = 0; i < value.size(); ++i) value[i] = char(i * 2654435761u >> 24);
  EXPECT_OK(env->Update([&](WriteTransaction& w) { return w.Put(t, std::string("big"), value); }));
  env.reset();
  const int fd = ::open((dir + "/data.mdb").c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool dropped = ::fdatasync(fd) == 0 && ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED) == 0;
  ::close(fd);
  return dropped;
}

// The value WriteAndDrop wrote, viewed in a read transaction of a fresh handle on `dir`.
struct BigValue {
  std::unique_ptr<Environment> env;
  ReadTransaction txn;
  ByteView bytes;
};
void ViewBigValue(const std::string& dir, const EnvOptions& options, BigValue* big) {
  ASSERT_OK(Environment::Open(dir, options, &big->env));
  Table t;
  ASSERT_OK(big->env->GetTable("alpha", &t));
  ASSERT_OK(big->env->BeginRead(&big->txn));
  MappedBytes value;
  ASSERT_OK(big->txn.Get(t, std::string("big"), &value));
  big->bytes = value.bytes();
  ASSERT_EQ(big->bytes.size(), kValueBytes);
}

EnvOptions Options() {
  EnvOptions o;
  o.create_if_missing = true;
  o.tables = {"alpha"};
  o.sync = SyncMode::kNone;
  return o;
}

TEST(ReadAhead, WillNeedReadsAViewsPagesWithoutTouchingThem) {
  TempDir dir;
  EnvOptions o = Options();
  o.no_readahead = true;  // so that nothing but WillNeed reads ahead
  ASSERT_TRUE(WriteAndDrop(dir.path(), o));
  BigValue big;
  ASSERT_NO_FATAL_FAILURE(ViewBigValue(dir.path(), o, &big));
  const ByteView bytes = big.bytes;
  const size_t pages = WholePages(bytes);
  if (ResidentPages(bytes) > pages / 8) GTEST_SKIP() << "the file system keeps dropped pages";

  big.txn.WillNeed(bytes);
  // The reads were queued, not waited for: they land within seconds on any disk.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  size_t resident = ResidentPages(bytes);
  while (resident < pages && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    resident = ResidentPages(bytes);
  }
  EXPECT_EQ(resident, pages);
}

TEST(ReadAhead, WithoutReadaheadAFaultReadsNoWindowAroundItsPage) {
  TempDir dir;
  EnvOptions o = Options();
  o.no_readahead = true;
  ASSERT_TRUE(WriteAndDrop(dir.path(), o));
  BigValue big;
  ASSERT_NO_FATAL_FAILURE(ViewBigValue(dir.path(), o, &big));
  const ByteView bytes = big.bytes;
  if (ResidentPages(bytes) > WholePages(bytes) / 8) {
    GTEST_SKIP() << "the file system keeps dropped pages";
  }
  const size_t before = ResidentPages(bytes);
  // One byte in the middle of the value, far from the pages LMDB read to find it.
  volatile uint8_t sink = bytes[bytes.size() / 2];
  (void)sink;
  // The page itself, and at most a large folio the file system reads it in (64 KiB): not a
  // readahead window (128 KiB by default, 8 MiB on some disks).
  EXPECT_LE(ResidentPages(bytes) - before, size_t(65536) / PageBytes());
  EXPECT_GE(ResidentPages(bytes) - before, 1u);
}

// A view outside the map (a write transaction's own page, without write_map) is a hint with
// nothing to read: no error, the value unchanged.
TEST(ReadAhead, WillNeedOnAWriteTransactionsOwnPagesChangesNothing) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  ASSERT_OK(Environment::Open(dir.path(), Options(), &env));
  Table t;
  ASSERT_OK(env->GetTable("alpha", &t));
  ASSERT_OK(env->Update([&](WriteTransaction& w) -> Status {
    CELLAR_RETURN_IF_ERROR(w.Put(t, std::string("k"), std::string(100000, 'x')));
    MappedBytes value;
    CELLAR_RETURN_IF_ERROR(w.Get(t, std::string("k"), &value));
    w.WillNeed(value.bytes());
    EXPECT_EQ(value.bytes().size(), 100000u);
    EXPECT_EQ(value.bytes()[99999], 'x');
    return Status::OK();
  }));
}

// Values of 3, 7, 1, 20, 5, 5, 5, 9 KiB in slices of 10 KiB: [3 7] [1 20] [5 5] [5 9], each
// slice holding at least 10 KiB but the last, and at most one value past it. When the pass is
// given a slice, the values of the next one have been looked up (asked for).
TEST(ReadAhead, APassCoversItsValuesInOrderInSlicesAskedForOneAhead) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  ASSERT_OK(Environment::Open(dir.path(), Options(), &env));
  Table t;
  ASSERT_OK(env->GetTable("alpha", &t));
  const std::vector<size_t> kib = {3, 7, 1, 20, 5, 5, 5, 9};
  ASSERT_OK(env->Update([&](WriteTransaction& w) -> Status {
    for (size_t i = 0; i < kib.size(); ++i) {
      CELLAR_RETURN_IF_ERROR(
          w.Put(t, std::string(1, char('a' + i)), std::string(kib[i] << 10, 'v')));
    }
    return Status::OK();
  }));
  ReadTransaction txn;
  ASSERT_OK(env->BeginRead(&txn));
  std::vector<ByteView> values;
  ASSERT_OK(txn.ForEachWithPrefix(t, ByteView(), [&](ByteView, MappedBytes v, bool*) {
    values.push_back(v.bytes());
    return Status::OK();
  }));
  ASSERT_EQ(values.size(), kib.size());
  size_t looked_up = 0;  // one past the highest index value_at was given
  std::vector<std::pair<size_t, size_t>> slices;
  std::vector<size_t> looked_up_at_slice;
  ForEachSliceReadAhead(
      txn, values.size(),
      [&](size_t i) {
        looked_up = std::max(looked_up, i + 1);
        return values[i];
      },
      [&](size_t begin, size_t end) {
        slices.emplace_back(begin, end);
        looked_up_at_slice.push_back(looked_up);
      },
      uint64_t(10) << 10);
  const std::vector<std::pair<size_t, size_t>> expected = {{0, 2}, {2, 4}, {4, 6}, {6, 8}};
  EXPECT_EQ(slices, expected);
  ASSERT_EQ(looked_up_at_slice.size(), expected.size());
  for (size_t k = 0; k < expected.size(); ++k) {
    const size_t next_end = k + 1 < expected.size() ? expected[k + 1].second : values.size();
    EXPECT_EQ(looked_up_at_slice[k], next_end) << "slice " << k;
  }
}

TEST(ReadAhead, APassOverNoValuesCallsNothing) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  ASSERT_OK(Environment::Open(dir.path(), Options(), &env));
  ReadTransaction txn;
  ASSERT_OK(env->BeginRead(&txn));
  int calls = 0;
  ForEachSliceReadAhead(
      txn, 0, [&](size_t) { return ByteView(); }, [&](size_t, size_t) { calls++; });
  EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace cellar
