// Tests of engine/record.h: the record header, codecs, and every way a stored record can be wrong.
#include "engine/record.h"

#include <gtest/gtest.h>
#include <lz4.h>
#include <xxhash.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "engine/coding.h"
#include "tests/support/status_matchers.h"

namespace cellar {
namespace {

constexpr uint16_t kType = 42;
constexpr uint16_t kVersion = 3;
// Accepts versions 2..3 of type 42, so that a changed version byte can land inside the range and
// only the checksum catches it.
const RecordExpectation kExpect{kType, 2, 3, "widget"};
const char* const kWhere = "widgets key 00000007";

std::string RandomBytes(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = char(rng());
  return s;
}

// Text-like bytes LZ4 compresses well.
std::string CompressibleBytes(size_t n) {
  std::string s;
  for (size_t i = 0; s.size() < n; ++i) s += "photon " + std::to_string(i % 17) + " lands; ";
  s.resize(n);
  return s;
}

std::string Encode(Codec codec, const std::string& payload, uint16_t version = kVersion,
                   uint16_t type = kType) {
  std::string out;
  EncodeRecord(type, version, codec, payload, &out);
  return out;
}

Status Decode(const std::string& record, std::string* payload_out = nullptr,
              uint16_t* version = nullptr) {
  DecodeScratch scratch;
  ByteView payload;
  Status s = DecodeRecord(record, kExpect, kWhere, &scratch, &payload, version);
  if (s.ok() && payload_out) *payload_out = payload.ToString();
  return s;
}

// Rewrites the checksum of a record exactly as record.cc computes it: XXH3-64 of the stored
// payload, seeded with XXH3-64 of header bytes 0..15.
void FixChecksum(std::string* record) {
  const XXH64_hash_t seed = XXH3_64bits(record->data(), 16);
  const uint64_t sum = XXH3_64bits_withSeed(record->data() + kRecordHeaderSize,
                                            record->size() - kRecordHeaderSize, seed);
  std::memcpy(record->data() + 16, &sum, 8);
}

template <typename T>
T FieldAt(const std::string& record, size_t offset) {
  T v;
  std::memcpy(&v, record.data() + offset, sizeof(T));
  return v;
}
template <typename T>
void SetField(std::string* record, size_t offset, T v) {
  std::memcpy(record->data() + offset, &v, sizeof(T));
}

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// A damaged record must never decode: the status is Corruption or VersionMismatch, and names where.
void ExpectRejected(const std::string& record, const std::string& what) {
  std::string payload;
  Status s = Decode(record, &payload);
  ASSERT_FALSE(s.ok()) << what << " decoded to " << payload.size() << " bytes";
  EXPECT_TRUE(s.code() == StatusCode::kCorruption || s.code() == StatusCode::kVersionMismatch)
      << what << ": " << s.ToString();
  EXPECT_TRUE(StartsWith(s.message(), kWhere)) << what << ": " << s.message();
}

TEST(Engine, RecordHeaderLayoutIsAsDocumented) {
  const std::string payload = "0123456789";
  const std::string r = Encode(Codec::kRaw, payload);
  ASSERT_EQ(r.size(), kRecordHeaderSize + payload.size());
  EXPECT_EQ(FieldAt<uint16_t>(r, 0), kType);
  EXPECT_EQ(FieldAt<uint16_t>(r, 2), kVersion);
  EXPECT_EQ(FieldAt<uint8_t>(r, 4), uint8_t(Codec::kRaw));
  EXPECT_EQ(FieldAt<uint8_t>(r, 5), 0);
  EXPECT_EQ(FieldAt<uint16_t>(r, 6), 0);
  EXPECT_EQ(FieldAt<uint32_t>(r, 8), payload.size());
  EXPECT_EQ(FieldAt<uint32_t>(r, 12), payload.size());
  std::string fixed = r;
  FixChecksum(&fixed);
  EXPECT_EQ(fixed, r) << "the checksum is not XXH3-64(payload, seed = XXH3-64(header[0..16)))";
  EXPECT_EQ(r.substr(kRecordHeaderSize), payload);

  RecordHeader h;
  ASSERT_OK(DecodeRecordHeader(r, kExpect, kWhere, &h));
  EXPECT_EQ(h.type, kType);
  EXPECT_EQ(h.version, kVersion);
  EXPECT_EQ(h.codec, Codec::kRaw);
  EXPECT_EQ(h.raw_size, payload.size());
  EXPECT_EQ(h.stored_size, payload.size());
  EXPECT_EQ(h.checksum, FieldAt<uint64_t>(r, 16));
}

TEST(Engine, RawRecordRoundTripsInPlace) {
  for (size_t n : {size_t(0), size_t(1), size_t(7), size_t(100), size_t(4096), size_t(100000)}) {
    const std::string payload = RandomBytes(n, n);
    const std::string r = Encode(Codec::kRaw, payload);
    ASSERT_EQ(r.size(), kRecordHeaderSize + n);
    DecodeScratch scratch;
    ByteView out;
    uint16_t version = 0;
    ASSERT_OK(DecodeRecord(r, kExpect, kWhere, &scratch, &out, &version));
    EXPECT_EQ(out, ByteView(payload)) << n;
    EXPECT_EQ(version, kVersion);
    EXPECT_TRUE(scratch.empty());
    if (n) {
      EXPECT_EQ(out.data(), reinterpret_cast<const uint8_t*>(r.data()) + kRecordHeaderSize);
    }
  }
  // Every accepted version decodes and is reported.
  uint16_t version = 0;
  ASSERT_OK(Decode(Encode(Codec::kRaw, "x", 2), nullptr, &version));
  EXPECT_EQ(version, 2);
}

TEST(Engine, Lz4RecordRoundTripsCompressed) {
  for (size_t n : {size_t(64), size_t(1000), size_t(65536), size_t(3 << 20)}) {
    const std::string payload = CompressibleBytes(n);
    const std::string r = Encode(Codec::kLz4, payload);
    RecordHeader h;
    ASSERT_OK(DecodeRecordHeader(r, kExpect, kWhere, &h));
    EXPECT_EQ(h.codec, Codec::kLz4) << n;
    EXPECT_EQ(h.raw_size, n);
    EXPECT_LT(h.stored_size, n);
    EXPECT_EQ(r.size(), kRecordHeaderSize + h.stored_size);
    DecodeScratch scratch;
    ByteView out;
    ASSERT_OK(DecodeRecord(r, kExpect, kWhere, &scratch, &out));
    EXPECT_EQ(out, ByteView(payload)) << n;
    EXPECT_EQ(out.data(), scratch.data());  // decompressed into the caller's scratch
  }
}

TEST(Engine, IncompressibleLz4RecordIsStoredRaw) {
  for (size_t n : {size_t(1), size_t(16), size_t(4096), size_t(200000)}) {
    const std::string payload = RandomBytes(n, 1000 + n);
    const std::string r = Encode(Codec::kLz4, payload);
    EXPECT_EQ(r, Encode(Codec::kRaw, payload)) << n;
    EXPECT_EQ(FieldAt<uint8_t>(r, 4), uint8_t(Codec::kRaw));
    std::string out;
    ASSERT_OK(Decode(r, &out));
    EXPECT_EQ(out, payload);
  }
  // So is an empty payload.
  const std::string empty = Encode(Codec::kLz4, "");
  EXPECT_EQ(empty.size(), kRecordHeaderSize);
  EXPECT_EQ(FieldAt<uint8_t>(empty, 4), uint8_t(Codec::kRaw));
  std::string out = "not empty";
  ASSERT_OK(Decode(empty, &out));
  EXPECT_EQ(out, "");
}

TEST(Engine, EveryFlippedByteOfASmallRecordIsDetected) {
  const std::vector<std::string> records = {
      Encode(Codec::kRaw, RandomBytes(40, 5)),
      Encode(Codec::kRaw, ""),
      Encode(Codec::kLz4, CompressibleBytes(300)),
  };
  ASSERT_EQ(FieldAt<uint8_t>(records[2], 4), uint8_t(Codec::kLz4));
  for (size_t k = 0; k < records.size(); ++k) {
    ASSERT_OK(Decode(records[k]));
    for (size_t i = 0; i < records[k].size(); ++i) {
      for (uint8_t mask : {0x01, 0x02, 0x10, 0x80, 0xff}) {
        std::string bad = records[k];
        bad[i] = char(bad[i] ^ mask);
        ExpectRejected(bad, "record " + std::to_string(k) + " byte " + std::to_string(i) + " ^ " +
                                std::to_string(mask));
      }
    }
  }
}

TEST(Engine, FlippedBytesOfALargeRecordAreDetected) {
  for (Codec codec : {Codec::kRaw, Codec::kLz4}) {
    const std::string record = codec == Codec::kRaw ? Encode(codec, RandomBytes(1 << 20, 9))
                                                    : Encode(codec, CompressibleBytes(1 << 20));
    ASSERT_EQ(FieldAt<uint8_t>(record, 4), uint8_t(codec));
    ASSERT_OK(Decode(record));
    std::vector<size_t> positions;
    for (size_t i = 0; i < kRecordHeaderSize; ++i) positions.push_back(i);
    for (size_t i = kRecordHeaderSize; i < record.size(); i += 4093) positions.push_back(i);
    positions.push_back(record.size() - 1);
    std::string bad = record;
    for (size_t i : positions) {
      bad[i] = char(bad[i] ^ 0x04);
      ExpectRejected(bad, "byte " + std::to_string(i));
      bad[i] = record[i];
    }
  }
}

TEST(Engine, TruncatedOrExtendedRecordIsRejected) {
  for (const std::string& record :
       {Encode(Codec::kRaw, RandomBytes(100, 3)), Encode(Codec::kLz4, CompressibleBytes(500))}) {
    for (size_t n = 0; n < record.size(); ++n) {
      ExpectRejected(record.substr(0, n), "truncated to " + std::to_string(n));
    }
    ExpectRejected(record + '\0', "one byte appended");
  }
  Status s = Decode("short");
  EXPECT_TRUE(s.IsCorruption());
  EXPECT_NE(s.message().find("shorter than its 24-byte header"), std::string::npos) << s.message();
}

TEST(Engine, CorruptLz4StreamWithAValidChecksumIsRejected) {
  const std::string payload = CompressibleBytes(20000);
  const std::string good = Encode(Codec::kLz4, payload);
  ASSERT_EQ(FieldAt<uint8_t>(good, 4), uint8_t(Codec::kLz4));
  const uint32_t stored = FieldAt<uint32_t>(good, 12);

  std::vector<std::pair<std::string, std::string>> cases;
  {  // The stream is garbage: every byte 0xff (the literal length never ends).
    std::string r = good;
    std::memset(r.data() + kRecordHeaderSize, 0xff, stored);
    cases.emplace_back("all 0xff", r);
  }
  {  // The stream is cut short; the header's stored size says so, consistently.
    std::string r = good.substr(0, kRecordHeaderSize + stored / 2);
    SetField<uint32_t>(&r, 12, uint32_t(stored / 2));
    cases.emplace_back("truncated stream", r);
  }
  {  // The stream is whole but decodes to fewer bytes than the header's raw size.
    std::string r = good;
    SetField<uint32_t>(&r, 8, uint32_t(payload.size() + 1));
    cases.emplace_back("raw size one more", r);
  }
  {  // ... or to more.
    std::string r = good;
    SetField<uint32_t>(&r, 8, uint32_t(payload.size() - 1));
    cases.emplace_back("raw size one less", r);
  }
  {  // A match offset that points before the start of the output.
    std::string r = Encode(Codec::kLz4, std::string(1000, 'a'));
    ASSERT_EQ(FieldAt<uint8_t>(r, 4), uint8_t(Codec::kLz4));
    // The first sequence: token, literal 'a', then the 2-byte offset (1 for a run of 'a').
    ASSERT_EQ(FieldAt<uint16_t>(r, kRecordHeaderSize + 2), 1);
    SetField<uint16_t>(&r, kRecordHeaderSize + 2, 500);
    cases.emplace_back("offset before the output", r);
  }
  for (auto& [what, r] : cases) {
    FixChecksum(&r);
    std::string out;
    Status s = Decode(r, &out);
    ASSERT_TRUE(s.IsCorruption()) << what << ": " << s.ToString();
    EXPECT_TRUE(StartsWith(s.message(), kWhere)) << s.message();
    EXPECT_NE(s.message().find("LZ4 payload of widget record does not decode"), std::string::npos)
        << what << ": " << s.message();
  }
}

TEST(Engine, WrongRecordTypeIsRejected) {
  const std::string r = Encode(Codec::kRaw, "payload", kVersion, kType + 1);
  Status s = Decode(r);
  ASSERT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_EQ(s.message(),
            std::string(kWhere) + ": record type 43 where a widget record (type 42) was expected");
}

TEST(Engine, NewerOrOlderVersionIsAVersionMismatch) {
  Status s = Decode(Encode(Codec::kRaw, "payload", kVersion + 1));
  ASSERT_EQ(s.code(), StatusCode::kVersionMismatch) << s.ToString();
  EXPECT_TRUE(StartsWith(s.message(), kWhere)) << s.message();
  EXPECT_NE(s.message().find("format version 4, newer than this build reads (up to 3)"),
            std::string::npos)
      << s.message();

  s = Decode(Encode(Codec::kLz4, CompressibleBytes(1000), 1));
  ASSERT_EQ(s.code(), StatusCode::kVersionMismatch) << s.ToString();
  EXPECT_TRUE(StartsWith(s.message(), kWhere)) << s.message();
  EXPECT_NE(s.message().find("old format version 1"), std::string::npos) << s.message();
}

TEST(Engine, HeaderFieldsAreCheckedBeforeTheChecksum) {
  // Each damage comes with a recomputed checksum, so only the field check can catch it.
  auto expect_corrupt = [](std::string r, const std::string& message_part) {
    FixChecksum(&r);
    Status s = Decode(r);
    ASSERT_TRUE(s.IsCorruption()) << message_part << ": " << s.ToString();
    EXPECT_TRUE(StartsWith(s.message(), kWhere)) << s.message();
    EXPECT_NE(s.message().find(message_part), std::string::npos) << s.message();
  };
  const std::string raw = Encode(Codec::kRaw, RandomBytes(64, 1));
  const std::string lz4 = Encode(Codec::kLz4, CompressibleBytes(4096));
  {
    std::string r = raw;
    r[4] = 2;
    expect_corrupt(r, "unknown codec 2");
  }
  for (size_t i : {5, 6, 7}) {
    std::string r = raw;
    r[i] = 1;
    expect_corrupt(r, "reserved header bytes are not zero");
  }
  {
    std::string r = raw;
    SetField<uint32_t>(&r, 8, 65);
    expect_corrupt(r, "raw record with raw size 65 != stored size 64");
  }
  {
    std::string r = raw;
    SetField<uint32_t>(&r, 12, 63);
    expect_corrupt(r, "header says 63 payload bytes, record has 64");
  }
  {
    std::string r = lz4;
    SetField<uint32_t>(&r, 8, kMaxRecordRawSize + 1);
    expect_corrupt(r, "exceeds the record limit");
  }
  {
    // A raw record relabelled LZ4: its bytes are not a valid LZ4 block of 64 bytes.
    std::string r = raw;
    r[4] = char(Codec::kLz4);
    expect_corrupt(r, "LZ4 payload");
  }
}

TEST(Engine, DecodeRecordHeaderDoesNotCheckTheChecksum) {
  std::string r = Encode(Codec::kRaw, "abc");
  r[16] = char(r[16] ^ 1);
  RecordHeader h;
  EXPECT_OK(DecodeRecordHeader(r, kExpect, kWhere, &h));
  Status s = Decode(r);
  ASSERT_TRUE(s.IsCorruption());
  EXPECT_EQ(s.message(), std::string(kWhere) + ": checksum mismatch in widget record (27 bytes)");
}

}  // namespace
}  // namespace cellar
