// Tests of schema/keys.h: key bytes, parsing, and that byte order is (room, sequence) order.
#include "schema/keys.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "engine/env.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

int Sign(int v) { return (v > 0) - (v < 0); }

// Draws room ids and sequences from every magnitude and both ends of their range.
class KeyDraw {
 public:
  explicit KeyDraw(uint64_t seed) : rng_(seed) {}
  uint64_t Bits(int max_bits) {
    const int bits = int(rng_() % (max_bits + 1));
    const uint64_t v = bits == 64 ? rng_() : rng_() & ((uint64_t(1) << bits) - 1);
    return rng_() % 8 == 0 ? (max_bits == 64 ? UINT64_MAX : (uint64_t(1) << max_bits) - 1) - v : v;
  }
  uint32_t Room() { return uint32_t(Bits(32)); }
  uint64_t Seq() { return Bits(64); }
  uint64_t operator()() { return rng_(); }

 private:
  std::mt19937_64 rng_;
};

TEST(Schema, KeysHaveTheDocumentedBytes) {
  EXPECT_EQ(RoomKey(0x01020304u), std::string("\x01\x02\x03\x04", 4));
  EXPECT_EQ(RoomKey(0).size(), kRoomKeySize);
  const std::string k = RoomSeqKey(0x0a0b0c0du, 0x0102030405060708ull);
  EXPECT_EQ(k, std::string("\x0a\x0b\x0c\x0d\x01\x02\x03\x04\x05\x06\x07\x08", 12));
  EXPECT_EQ(k.size(), kRoomSeqKeySize);
  EXPECT_EQ(ViewKey("entrance"), "view/entrance");
  EXPECT_EQ(EmissionKey(3), std::string("emit/\x00\x00\x00\x03", 9));
  EXPECT_STREQ(kBuildingMetaKey, "building");
  EXPECT_STREQ(kRunConfigKey, "trace-config");
}

TEST(Schema, ParseKeysRoundTripAndRefuseOtherSizes) {
  KeyDraw draw(1);
  for (int i = 0; i < 10000; ++i) {
    const uint32_t room = draw.Room();
    const uint64_t seq = draw.Seq();
    uint32_t r = 0;
    uint64_t s = 0;
    ASSERT_TRUE(ParseRoomKey(RoomKey(room), &r));
    EXPECT_EQ(r, room);
    ASSERT_TRUE(ParseRoomSeqKey(RoomSeqKey(room, seq), &r, &s));
    EXPECT_EQ(r, room);
    EXPECT_EQ(s, seq);
  }
  uint32_t r = 7;
  uint64_t s = 7;
  EXPECT_FALSE(ParseRoomKey(RoomSeqKey(1, 2), &r));
  EXPECT_FALSE(ParseRoomKey(std::string("abc"), &r));
  EXPECT_FALSE(ParseRoomKey(ByteView(), &r));
  EXPECT_FALSE(ParseRoomSeqKey(RoomKey(1), &r, &s));
  EXPECT_FALSE(ParseRoomSeqKey(RoomSeqKey(1, 2) + '\0', &r, &s));
  EXPECT_EQ(r, 7u);  // untouched on refusal
  EXPECT_EQ(s, 7u);
}

TEST(Schema, KeyByteOrderIsRoomThenSequenceOrder) {
  KeyDraw draw(2);
  for (int i = 0; i < 200000; ++i) {
    uint32_t ra = draw.Room(), rb = draw() % 3 == 0 ? ra : draw.Room();
    uint64_t sa = draw.Seq(), sb = draw() % 5 == 0 ? sa : draw.Seq();
    if (draw() % 7 == 0) sb = sa + 1;  // neighbours
    const std::string ka = RoomSeqKey(ra, sa), kb = RoomSeqKey(rb, sb);
    const auto ta = std::make_tuple(ra, sa), tb = std::make_tuple(rb, sb);
    const int expected = (ta > tb) - (ta < tb);
    ASSERT_EQ(Sign(std::memcmp(ka.data(), kb.data(), kRoomSeqKeySize)), expected)
        << ra << "," << sa << " vs " << rb << "," << sb;
    const std::string rka = RoomKey(ra), rkb = RoomKey(rb);
    ASSERT_EQ(Sign(std::memcmp(rka.data(), rkb.data(), kRoomKeySize)), (ra > rb) - (ra < rb));
    // A room key is a prefix of exactly its own room's sequence keys.
    ASSERT_EQ(kb.compare(0, kRoomKeySize, rka) == 0, ra == rb);
  }
}

TEST(Schema, LmdbIteratesRoomSequenceKeysInNumericOrder) {
  TempDir dir;
  EnvOptions o;
  o.create_if_missing = true;
  o.tables = {"blocks"};
  o.sync = SyncMode::kNone;
  std::unique_ptr<Environment> env;
  ASSERT_OK(Environment::Open(dir.path(), o, &env));
  Table t;
  ASSERT_OK(env->GetTable("blocks", &t));

  KeyDraw draw(3);
  std::vector<std::pair<uint32_t, uint64_t>> keys;
  for (int i = 0; i < 5000; ++i) keys.emplace_back(uint32_t(draw() % 8) * 0x01000001u, draw.Seq());
  keys.emplace_back(0, 0);
  keys.emplace_back(UINT32_MAX, UINT64_MAX);
  keys.emplace_back(255, 256);
  keys.emplace_back(256, 255);
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    for (const auto& [room, seq] : keys) {
      CELLAR_RETURN_IF_ERROR(txn.Put(t, RoomSeqKey(room, seq), std::string("x")));
    }
    return Status::OK();
  }));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());

  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));
  std::vector<std::pair<uint32_t, uint64_t>> seen;
  ASSERT_OK(r.ForEachWithPrefix(t, ByteView(), [&](ByteView key, MappedBytes, bool*) {
    uint32_t room = 0;
    uint64_t seq = 0;
    EXPECT_TRUE(ParseRoomSeqKey(key, &room, &seq));
    seen.emplace_back(room, seq);
    return Status::OK();
  }));
  EXPECT_EQ(seen, keys);
}

}  // namespace
}  // namespace cellar
