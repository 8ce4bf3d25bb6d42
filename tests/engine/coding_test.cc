// Tests of engine/coding.h: key byte order, payload writer and reader, and the reader's bounds.
#include "engine/coding.h"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace cellar {
namespace {

int Sign(int v) { return (v > 0) - (v < 0); }
int MemCompare(const std::string& a, const std::string& b) {
  EXPECT_EQ(a.size(), b.size());
  return Sign(std::memcmp(a.data(), b.data(), a.size()));
}
template <typename T>
int NumericCompare(T a, T b) {
  return (a > b) - (a < b);
}

// Bytes placed so that the last one is the last readable byte before an inaccessible page: a read
// one byte too far faults instead of passing unnoticed.
class GuardedBytes {
 public:
  explicit GuardedBytes(const std::string& bytes) {
    page_ = size_t(::sysconf(_SC_PAGESIZE));
    pages_ = (bytes.size() + page_ - 1) / page_ + 1;
    void* p =
        ::mmap(nullptr, pages_ * page_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) {
      ADD_FAILURE() << "mmap failed";
      return;
    }
    base_ = static_cast<uint8_t*>(p);
    uint8_t* guard = base_ + (pages_ - 1) * page_;
    if (::mprotect(guard, page_, PROT_NONE) != 0) ADD_FAILURE() << "mprotect failed";
    data_ = guard - bytes.size();
    if (!bytes.empty()) std::memcpy(data_, bytes.data(), bytes.size());
    size_ = bytes.size();
  }
  ~GuardedBytes() {
    if (base_) ::munmap(base_, pages_ * page_);
  }
  GuardedBytes(const GuardedBytes&) = delete;
  GuardedBytes& operator=(const GuardedBytes&) = delete;
  ByteView view() const { return ByteView(data_, size_); }

 private:
  size_t page_ = 0, pages_ = 0;
  uint8_t* base_ = nullptr;
  uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

TEST(Engine, BigEndianKeysHaveTheDocumentedBytes) {
  std::string k;
  PutBigEndian32(&k, 0x01020304u);
  PutBigEndian64(&k, 0x05060708090a0b0cull);
  ASSERT_EQ(k, std::string("\x01\x02\x03\x04\x05\x06\x07\x08\x09\x0a\x0b\x0c", 12));
  const auto* p = reinterpret_cast<const uint8_t*>(k.data());
  EXPECT_EQ(GetBigEndian32(p), 0x01020304u);
  EXPECT_EQ(GetBigEndian64(p + 4), 0x05060708090a0b0cull);
  std::string top;
  PutBigEndian64(&top, UINT64_MAX);
  EXPECT_EQ(GetBigEndian64(reinterpret_cast<const uint8_t*>(top.data())), UINT64_MAX);
}

TEST(Engine, BigEndianByteOrderIsNumericOrder) {
  std::mt19937_64 rng(12345);
  // Values drawn from every magnitude, so that pairs differ in high bytes, low bytes, or not at
  // all.
  auto draw64 = [&] {
    const int bits = int(rng() % 65);
    uint64_t v = bits == 64 ? rng() : rng() & ((uint64_t(1) << bits) - 1);
    return rng() % 8 == 0 ? UINT64_MAX - v : v;
  };
  for (int i = 0; i < 200000; ++i) {
    uint64_t a = draw64(), b = rng() % 4 == 0 ? a ^ (uint64_t(1) << (rng() % 64)) : draw64();
    if (rng() % 16 == 0) b = a;
    std::string ka, kb;
    PutBigEndian64(&ka, a);
    PutBigEndian64(&kb, b);
    ASSERT_EQ(MemCompare(ka, kb), NumericCompare(a, b)) << a << " vs " << b;
    const uint32_t a32 = uint32_t(a >> (rng() % 33)), b32 = uint32_t(b >> (rng() % 33));
    std::string ka32, kb32;
    PutBigEndian32(&ka32, a32);
    PutBigEndian32(&kb32, b32);
    ASSERT_EQ(MemCompare(ka32, kb32), NumericCompare(a32, b32)) << a32 << " vs " << b32;
  }
}

TEST(Engine, WriterAndReaderRoundTripEveryType) {
  std::string buf;
  ByteWriter w(&buf);
  w.U8(0xab);
  w.U16(0xbeef);
  w.U32(0xdeadbeef);
  w.U64(0x0123456789abcdefull);
  w.I32(-123456);
  w.F32(-1.5f);
  w.F64(std::numeric_limits<double>::denorm_min());
  w.F32(std::numeric_limits<float>::infinity());
  w.String("hello");
  w.String("");
  w.Array(std::vector<uint16_t>{1, 2, 65535});
  w.Array(std::vector<uint64_t>{});
  w.PadTo(8);
  EXPECT_EQ(buf.size() % 8, 0u);
  const size_t aligned_at = buf.size();
  w.Raw("xyz", 3);
  EXPECT_EQ(w.size(), buf.size());
  // Little-endian payloads.
  EXPECT_EQ(buf.substr(1, 2), std::string("\xef\xbe", 2));
  EXPECT_EQ(buf.substr(3, 4), std::string("\xef\xbe\xad\xde", 4));

  ByteReader r(buf);
  EXPECT_EQ(r.U8(), 0xab);
  EXPECT_EQ(r.U16(), 0xbeef);
  EXPECT_EQ(r.U32(), 0xdeadbeefu);
  EXPECT_EQ(r.U64(), 0x0123456789abcdefull);
  EXPECT_EQ(r.I32(), -123456);
  EXPECT_EQ(r.F32(), -1.5f);
  EXPECT_EQ(r.F64(), std::numeric_limits<double>::denorm_min());
  EXPECT_EQ(r.F32(), std::numeric_limits<float>::infinity());
  EXPECT_EQ(r.String(), "hello");
  EXPECT_EQ(r.String(), "");
  std::vector<uint16_t> a16;
  r.Array(&a16);
  EXPECT_EQ(a16, (std::vector<uint16_t>{1, 2, 65535}));
  std::vector<uint64_t> a64 = {9};
  r.Array(&a64);
  EXPECT_TRUE(a64.empty());
  r.SkipTo(8);
  EXPECT_EQ(r.position(), aligned_at);
  ByteView v = r.View(3);
  EXPECT_EQ(v.ToString(), "xyz");
  EXPECT_EQ(v.data(), reinterpret_cast<const uint8_t*>(buf.data()) + aligned_at);  // no copy
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.Done());
  EXPECT_EQ(r.remaining(), 0u);
  // A NaN keeps its bits.
  std::string nan_buf;
  ByteWriter(&nan_buf).U32(0x7fc00123u);
  ByteReader nan_reader(nan_buf);
  const float f = nan_reader.F32();
  EXPECT_TRUE(std::isnan(f));
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  EXPECT_EQ(bits, 0x7fc00123u);
}

TEST(Engine, ReaderPastTheEndFailsAndStaysFailed) {
  // Every fixed-size read on too few bytes: returns zero, sets !ok(), consumes nothing further.
  for (size_t have = 0; have < 8; ++have) {
    const GuardedBytes bytes(std::string(have, '\x7f'));
    auto fresh = [&] { return ByteReader(bytes.view()); };
    {
      ByteReader r = fresh();
      if (have < 2) {
        EXPECT_EQ(r.U16(), 0);
        EXPECT_FALSE(r.ok());
      }
    }
    {
      ByteReader r = fresh();
      if (have < 4) {
        EXPECT_EQ(r.U32(), 0u);
        EXPECT_FALSE(r.ok());
        EXPECT_FALSE(r.Done());
      }
    }
    {
      ByteReader r = fresh();
      if (have < 4) {
        EXPECT_EQ(r.I32(), 0);
        EXPECT_FALSE(r.ok());
      }
      ByteReader r2 = fresh();
      if (have < 4) {
        EXPECT_EQ(r2.F32(), 0.0f);
        EXPECT_FALSE(r2.ok());
      }
    }
    {
      ByteReader r = fresh();
      EXPECT_EQ(r.U64(), 0u);
      EXPECT_EQ(r.F64(), 0.0);
      EXPECT_FALSE(r.ok());
      EXPECT_EQ(r.position(), 0u);
    }
    {
      // Reading byte by byte consumes exactly what is there, then fails.
      ByteReader r = fresh();
      for (size_t i = 0; i < have; ++i) EXPECT_EQ(r.U8(), 0x7f);
      EXPECT_TRUE(r.Done());
      EXPECT_EQ(r.U8(), 0);
      EXPECT_FALSE(r.ok());
      EXPECT_FALSE(r.Done());
      EXPECT_EQ(r.position(), have);
    }
  }
  // The failure is sticky: later reads that would fit return zeros too.
  const GuardedBytes bytes(std::string("\x01\x02\x03\x04\x05\x06", 6));
  ByteReader r(bytes.view());
  EXPECT_EQ(r.U32(), 0x04030201u);
  EXPECT_EQ(r.U32(), 0u);  // 2 left
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.U16(), 0);  // would fit, but the reader has failed
  EXPECT_EQ(r.U8(), 0);
  EXPECT_EQ(r.View(1).size(), 0u);
  EXPECT_EQ(r.position(), 4u);
}

TEST(Engine, ReaderRefusesLengthsPastTheEnd) {
  auto with_prefix = [](uint32_t n, const std::string& rest) {
    std::string s;
    ByteWriter(&s).U32(n);
    return s + rest;
  };
  {  // A string whose length runs one byte past the end.
    const GuardedBytes bytes(with_prefix(6, "hello"));
    ByteReader r(bytes.view());
    EXPECT_EQ(r.String(), "");
    EXPECT_FALSE(r.ok());
  }
  {  // A huge string length.
    const GuardedBytes bytes(with_prefix(UINT32_MAX, "hello"));
    ByteReader r(bytes.view());
    EXPECT_EQ(r.String(), "");
    EXPECT_FALSE(r.ok());
  }
  {  // An exact fit succeeds and ends at the guard.
    const GuardedBytes bytes(with_prefix(5, "hello"));
    ByteReader r(bytes.view());
    EXPECT_EQ(r.String(), "hello");
    EXPECT_TRUE(r.Done());
  }
  {  // An array whose count times the item size overflows 32 bits.
    const GuardedBytes bytes(with_prefix(0x40000001u, std::string(8, '\0')));
    ByteReader r(bytes.view());
    std::vector<uint32_t> out = {1, 2, 3};
    r.Array(&out);
    EXPECT_FALSE(r.ok());
    EXPECT_TRUE(out.empty());
  }
  {  // One item short.
    const GuardedBytes bytes(with_prefix(3, std::string(11, '\0')));
    ByteReader r(bytes.view());
    std::vector<uint32_t> out;
    r.Array(&out);
    EXPECT_FALSE(r.ok());
    EXPECT_TRUE(out.empty());
  }
  {  // A count above the caller's limit, even though the bytes are there.
    const GuardedBytes bytes(with_prefix(3, std::string(12, '\0')));
    ByteReader r(bytes.view());
    std::vector<uint32_t> out;
    r.Array(&out, 2);
    EXPECT_FALSE(r.ok());
    EXPECT_TRUE(out.empty());
    ByteReader r2(bytes.view());
    r2.Array(&out, 3);
    EXPECT_TRUE(r2.Done());
    EXPECT_EQ(out.size(), 3u);
  }
  {  // Views and alignment skips past the end.
    const GuardedBytes bytes(std::string(5, 'v'));
    ByteReader r(bytes.view());
    EXPECT_EQ(r.View(6).size(), 0u);
    EXPECT_FALSE(r.ok());
    ByteReader r2(bytes.view());
    r2.U8();
    r2.SkipTo(8);  // would move to 8 of 5
    EXPECT_FALSE(r2.ok());
    ByteReader r3(bytes.view());
    r3.U8();
    r3.SkipTo(4);
    EXPECT_TRUE(r3.ok());
    EXPECT_EQ(r3.position(), 4u);
    EXPECT_EQ(r3.View(1).ToString(), "v");
    EXPECT_TRUE(r3.Done());
  }
}

TEST(Engine, ReaderNeverReadsOutsideItsView) {
  // Every prefix of a buffer that holds one of each field, read as the full sequence: the reads
  // that fit return the written values, the rest zeros, and nothing touches the guard page.
  std::string full;
  ByteWriter w(&full);
  w.U32(7);
  w.String("room name");
  w.Array(std::vector<uint64_t>{11, 12});
  w.F64(3.25);
  for (size_t n = 0; n <= full.size(); ++n) {
    const GuardedBytes bytes(full.substr(0, n));
    ByteReader r(bytes.view());
    const uint32_t a = r.U32();
    const std::string s = r.String();
    std::vector<uint64_t> v;
    r.Array(&v);
    const double d = r.F64();
    EXPECT_EQ(r.Done(), n == full.size()) << n;
    if (r.ok()) {
      EXPECT_EQ(a, 7u);
      EXPECT_EQ(s, "room name");
      EXPECT_EQ(v, (std::vector<uint64_t>{11, 12}));
      EXPECT_EQ(d, 3.25);
    }
    EXPECT_LE(r.position(), n);
  }
}

}  // namespace
}  // namespace cellar
