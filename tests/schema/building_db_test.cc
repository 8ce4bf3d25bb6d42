// Tests of schema/building_db.h on real building databases: every record through the tables,
// refusals of what is not a (readable) building, damaged records, blocks and photon maps.
#include "schema/building_db.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "engine/env.h"
#include "engine/record.h"
#include "schema/block_scan.h"
#include "schema/keys.h"
#include "schema/meta_records.h"
#include "schema/pending_records.h"
#include "schema/photon_map_record.h"
#include "schema/photon_packing.h"
#include "schema/record_format.h"
#include "schema/room.h"
#include "schema/room_codec.h"
#include "schema/room_stats.h"
#include "schema/trace_records.h"
#include "tests/schema/sample_records.h"
#include "tests/support/files.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

BuildingOpenOptions TestOptions() {
  BuildingOpenOptions o;
  o.sync = SyncMode::kNone;
  o.initial_map_bytes = 1 << 20;
  return o;
}

// A new database in `dir` holding SampleMeta() (or `meta`).
Status CreateWithMeta(const std::string& dir, const BuildingMeta& meta,
                      std::unique_ptr<BuildingDb>* db) {
  CELLAR_RETURN_IF_ERROR(BuildingDb::Create(dir, TestOptions(), db));
  BuildingDb& d = **db;
  return d.env().Update(
      [&](WriteTransaction& txn) { return WriteBuildingMeta(txn, d.tables(), meta); });
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// The names of the entries of a directory.
std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    names.push_back(e.path().filename());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// Opens `dir` writable and read-only; both must fail with `code` and a message containing `part`
// (and the directory, when `names_dir`), and neither may change data.mdb.
void ExpectOpenRefused(const std::string& dir, StatusCode code, const std::string& part,
                       bool names_dir = true) {
  const std::string before = ReadFileBytes(dir + "/data.mdb");
  ASSERT_FALSE(before.empty());
  for (bool read_only : {false, true}) {
    BuildingOpenOptions o = TestOptions();
    o.read_only = read_only;
    std::unique_ptr<BuildingDb> db;
    Status s = BuildingDb::Open(dir, o, &db);
    EXPECT_EQ(s.code(), code) << (read_only ? "read-only: " : "writable: ") << s.ToString();
    EXPECT_TRUE(Contains(s.message(), part)) << s.message();
    if (names_dir) {
      EXPECT_TRUE(Contains(s.message(), dir)) << s.message();
    }
    EXPECT_EQ(db, nullptr);
  }
  EXPECT_TRUE(ReadFileBytes(dir + "/data.mdb") == before) << "data.mdb changed";
}

// ---------------------------------------------------------------------------------------------
// Create and Open

TEST(Schema, CreateThenOpenReadsTheMeta) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(BuildingDb::Create(dir.Sub("b"), TestOptions(), &db));  // creates the directory
  EXPECT_EQ(db->path(), dir.Sub("b"));
  ExpectMetaEq(db->meta(), BuildingMeta());
  ASSERT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return WriteBuildingMeta(txn, db->tables(), SampleMeta()); }));
  db.reset();

  ASSERT_OK(BuildingDb::Open(dir.Sub("b"), TestOptions(), &db));
  ExpectMetaEq(db->meta(), SampleMeta());
  EXPECT_FALSE(db->env().read_only());
  db.reset();

  BuildingOpenOptions ro = TestOptions();
  ro.read_only = true;
  ASSERT_OK(BuildingDb::Open(dir.Sub("b"), ro, &db));
  ExpectMetaEq(db->meta(), SampleMeta());
  EXPECT_TRUE(db->env().read_only());
  Status s = db->env().Update(
      [&](WriteTransaction& txn) { return WriteBuildingMeta(txn, db->tables(), BuildingMeta()); });
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
}

TEST(Schema, CreateRefusesADirectoryHoldingADatabase) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  db.reset();
  const std::string before = ReadFileBytes(dir.Sub("data.mdb"));
  Status s = BuildingDb::Create(dir.path(), TestOptions(), &db);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_TRUE(Contains(s.message(), "already holds a database")) << s.message();
  EXPECT_EQ(db, nullptr);
  EXPECT_TRUE(ReadFileBytes(dir.Sub("data.mdb")) == before);
}

TEST(Schema, OpenRefusesAMissingDirectoryWithoutCreatingIt) {
  TempDir dir;
  for (bool read_only : {false, true}) {
    BuildingOpenOptions o = TestOptions();
    o.read_only = read_only;
    std::unique_ptr<BuildingDb> db;
    Status s = BuildingDb::Open(dir.Sub("nowhere"), o, &db);
    EXPECT_EQ(s.code(), StatusCode::kIOError) << s.ToString();
    EXPECT_TRUE(Contains(s.message(), dir.Sub("nowhere"))) << s.message();
    EXPECT_FALSE(PathExists(dir.Sub("nowhere")));
  }
}

TEST(Schema, OpenRefusesADirectoryWithoutDataFileWithoutWritingInIt) {
  TempDir dir;
  { std::ofstream(dir.Sub("notes.txt")) << "not a database"; }
  for (bool read_only : {false, true}) {
    BuildingOpenOptions o = TestOptions();
    o.read_only = read_only;
    std::unique_ptr<BuildingDb> db;
    Status s = BuildingDb::Open(dir.path(), o, &db);
    EXPECT_EQ(s.code(), StatusCode::kIOError) << s.ToString();
    EXPECT_TRUE(Contains(s.message(), "not a Cellar database (no data.mdb)")) << s.message();
    EXPECT_EQ(Entries(dir.path()), std::vector<std::string>{"notes.txt"});
  }
}

TEST(Schema, OpenRefusesAnLmdbEnvironmentOfAnotherProgram) {
  TempDir dir;
  {
    EnvOptions o;
    o.create_if_missing = true;
    o.tables = {"other"};
    std::unique_ptr<Environment> env;
    ASSERT_OK(Environment::Open(dir.path(), o, &env));
    Table t;
    ASSERT_OK(env->GetTable("other", &t));
    ASSERT_OK(env->Update([&](WriteTransaction& txn) {
      return txn.Put(t, std::string("hello"), std::string("world"));
    }));
  }
  ExpectOpenRefused(dir.path(), StatusCode::kCorruption, "not a Cellar database");
}

TEST(Schema, OpenRefusesADatabaseWithoutMeta) {
  TempDir dir;
  {
    std::unique_ptr<BuildingDb> db;
    ASSERT_OK(BuildingDb::Create(dir.path(), TestOptions(), &db));
    ASSERT_OK(db->env().Update(
        [&](WriteTransaction& txn) { return WriteRoom(txn, db->tables(), SampleRoom()); }));
  }
  ExpectOpenRefused(dir.path(), StatusCode::kCorruption,
                    "not a Cellar database (no building meta)");
}

TEST(Schema, OpenRefusesANewerBuildingFormat) {
  TempDir dir;
  {
    BuildingMeta meta = SampleMeta();
    meta.format_version = kBuildingFormatVersion + 1;
    std::unique_ptr<BuildingDb> db;
    ASSERT_OK(CreateWithMeta(dir.path(), meta, &db));
  }
  ExpectOpenRefused(dir.path(), StatusCode::kVersionMismatch,
                    "building format version " + std::to_string(kBuildingFormatVersion + 1) +
                        " is newer than this build reads");
}

TEST(Schema, OpenRefusesAMetaRecordOfANewerRecordVersion) {
  TempDir dir;
  {
    std::unique_ptr<BuildingDb> db;
    ASSERT_OK(BuildingDb::Create(dir.path(), TestOptions(), &db));
    std::string payload;
    EncodeBuildingMeta(SampleMeta(), &payload);
    ASSERT_OK(db->env().Update([&](WriteTransaction& txn) {
      return txn.PutRecord(db->tables().meta, std::string(kBuildingMetaKey),
                           uint16_t(RecordType::kBuildingMeta), kBuildingMetaFormat.version + 1,
                           Codec::kRaw, payload);
    }));
  }
  // The record names its table and key, not the directory.
  ExpectOpenRefused(dir.path(), StatusCode::kVersionMismatch, "meta key 'building'",
                    /*names_dir=*/false);
}

TEST(Schema, OpenRefusesADataFileThatIsNotLmdb) {
  TempDir dir;
  { std::ofstream(dir.Sub("data.mdb"), std::ios::binary) << std::string(16384, '\x5a'); }
  ExpectOpenRefused(dir.path(), StatusCode::kCorruption, "not a Cellar database");
}

// ---------------------------------------------------------------------------------------------
// Records through the tables

TEST(Schema, EveryRecordRoundTripsThroughADatabase) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));

  const Room kitchen = SampleRoom(3), hall = SampleRoom(70000);
  const RoomStats stats = SampleStats();
  const TraceConfig config = SampleTraceConfig();
  const EmissionProgress progress{{10, 20, 4000000000u}};
  const std::vector<VisibleLight> visible = SampleVisibleLights();
  std::vector<PhotonNode> nodes;
  for (uint32_t i = 0; i < 750; ++i) nodes.push_back(SampleNode(i));
  PhotonMapHeader map_header;
  map_header.count = nodes.size();
  map_header.frame = SampleFrame();
  std::vector<PendingPhoton> pending;
  for (uint32_t i = 0; i < 40; ++i) pending.push_back(SamplePending(i));
  std::vector<PhotonImpact> impacts;
  for (uint32_t i = 0; i < 300; ++i) impacts.push_back(SampleImpact(1000 + i));
  std::vector<QueuedRay> rays;
  for (uint32_t i = 0; i < 70; ++i) rays.push_back(SampleRay(i));

  uint64_t raw_bytes = 0, stored_bytes = 0;
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) {
    const BuildingTables& t = db->tables();
    CELLAR_RETURN_IF_ERROR(WriteRoom(txn, t, kitchen, &raw_bytes, &stored_bytes));
    CELLAR_RETURN_IF_ERROR(WriteRoom(txn, t, hall));
    CELLAR_RETURN_IF_ERROR(WriteRoomStats(txn, t, 3, stats));
    CELLAR_RETURN_IF_ERROR(WriteTraceConfig(txn, t, config));
    CELLAR_RETURN_IF_ERROR(WriteEmissionProgress(txn, t, 3, progress));
    CELLAR_RETURN_IF_ERROR(WriteLightVisibility(txn, t, 3, visible));
    CELLAR_RETURN_IF_ERROR(WriteView(txn, t, SampleView("window")));
    CELLAR_RETURN_IF_ERROR(WriteView(txn, t, SampleView("entrance")));
    CELLAR_RETURN_IF_ERROR(WritePhotonMap(txn, t, 3, map_header, nodes.data()));
    CELLAR_RETURN_IF_ERROR(WritePendingBlock(txn, t, 3, 0, pending.data(), pending.size()));
    CELLAR_RETURN_IF_ERROR(WriteImpactBlock(txn, t, 3, 0, impacts.data(), impacts.size()));
    return WriteRayBlock(txn, t, 3, 0, rays.data(), rays.size());
  }));
  std::string room_payload;
  EncodeRoom(kitchen, &room_payload);
  EXPECT_EQ(raw_bytes, room_payload.size());
  EXPECT_GT(stored_bytes, 0u);
  EXPECT_LE(stored_bytes, raw_bytes);

  // Read back through a new handle, so that everything came from the file.
  db.reset();
  ASSERT_OK(BuildingDb::Open(dir.path(), TestOptions(), &db));
  ExpectMetaEq(db->meta(), SampleMeta());
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  const BuildingTables& t = db->tables();

  BuildingMeta meta;
  ASSERT_OK(ReadBuildingMeta(txn, t, &meta));
  ExpectMetaEq(meta, SampleMeta());
  Room room;
  ASSERT_OK(ReadRoom(txn, t, 3, &room));
  ExpectRoomEq(room, kitchen);
  ASSERT_OK(ReadRoom(txn, t, 70000, &room));
  ExpectRoomEq(room, hall);
  RoomStats s;
  ASSERT_OK(ReadRoomStats(txn, t, 3, &s));
  ExpectStatsEq(s, stats);
  TraceConfig c;
  ASSERT_OK(ReadTraceConfig(txn, t, &c));
  EXPECT_EQ(c.seed, config.seed);
  EXPECT_EQ(c.photons_per_light, config.photons_per_light);
  EXPECT_EQ(c.max_bounces, config.max_bounces);
  EXPECT_EQ(c.pending_block_photons, config.pending_block_photons);
  EXPECT_EQ(c.portal_rows, config.portal_rows);
  EXPECT_EQ(c.next_sequence, config.next_sequence);
  EmissionProgress e;
  ASSERT_OK(ReadEmissionProgress(txn, t, 3, &e));
  EXPECT_EQ(e.emitted, progress.emitted);
  std::vector<VisibleLight> v;
  ASSERT_OK(ReadLightVisibility(txn, t, 3, &v));
  ASSERT_EQ(v.size(), visible.size());
  for (size_t i = 0; i < v.size(); ++i) {
    EXPECT_EQ(v[i].room, visible[i].room);
    EXPECT_TRUE(v[i].room_origin == visible[i].room_origin);
    ExpectLightEq(v[i].light, visible[i].light);
  }
  View view;
  ASSERT_OK(ReadView(txn, t, "window", &view));
  ExpectViewEq(view, SampleView("window"));
  std::vector<std::string> names;
  ASSERT_OK(ListViews(txn, t, &names));
  EXPECT_EQ(names, (std::vector<std::string>{"entrance", "window"}));

  PhotonMapMemory map_fallback;
  PhotonMapView map;
  ASSERT_OK(ReadPhotonMap(txn, t, 3, &map_fallback, &map));
  EXPECT_EQ(map.header.count, nodes.size());
  EXPECT_EQ(0, std::memcmp(&map.header, &map_header, sizeof(map_header)));
  ASSERT_EQ(map.nodes.size(), nodes.size());
  EXPECT_TRUE(SameBytes(map.nodes.data(), nodes.data(), nodes.size()));
  EXPECT_TRUE(map_fallback.copy.empty()) << "a 12 KB map is on overflow pages, read in place";

  auto read_block = [&](const Table& table, auto* fallback, auto* items) {
    MappedBytes raw;
    ASSERT_OK(txn.Get(table, RoomSeqKey(3, 0), &raw));
    ASSERT_OK(DecodeBlock(raw.bytes(),
                          table.name() == "pending"   ? kPendingBlockFormat
                          : table.name() == "impacts" ? kImpactBlockFormat
                                                      : kRayBlockFormat,
                          Transaction::Where(table, RoomSeqKey(3, 0)), fallback, items));
    EXPECT_TRUE(fallback->empty()) << table.name() << ": large blocks are read in place";
    EXPECT_EQ(reinterpret_cast<const uint8_t*>(items->data()), raw.data() + kRecordHeaderSize);
  };
  std::vector<PendingPhoton> pf;
  MappedArray<PendingPhoton> pa;
  read_block(t.pending, &pf, &pa);
  ASSERT_EQ(pa.size(), pending.size());
  EXPECT_TRUE(SameBytes(pa.data(), pending.data(), pending.size()));
  std::vector<PhotonImpact> impf;
  MappedArray<PhotonImpact> impa;
  read_block(t.impacts, &impf, &impa);
  ASSERT_EQ(impa.size(), impacts.size());
  EXPECT_TRUE(SameBytes(impa.data(), impacts.data(), impacts.size()));
  std::vector<QueuedRay> rf;
  MappedArray<QueuedRay> ra;
  read_block(t.rays, &rf, &ra);
  ASSERT_EQ(ra.size(), rays.size());
  EXPECT_TRUE(SameBytes(ra.data(), rays.data(), rays.size()));
}

TEST(Schema, AbsentRecordsReadAsDocumented) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  const BuildingTables& t = db->tables();

  Room room;
  Status s = ReadRoom(txn, t, 41, &room);
  EXPECT_TRUE(s.IsNotFound());
  EXPECT_EQ(s.message(), "room 41 does not exist");
  RoomStats stats = SampleStats();
  ASSERT_OK(ReadRoomStats(txn, t, 41, &stats));
  ExpectStatsEq(stats, RoomStats());
  std::vector<VisibleLight> v = SampleVisibleLights();
  ASSERT_OK(ReadLightVisibility(txn, t, 41, &v));
  EXPECT_TRUE(v.empty());
  TraceConfig c;
  EXPECT_TRUE(ReadTraceConfig(txn, t, &c).IsNotFound());
  EmissionProgress e{{1, 2, 3}};
  ASSERT_OK(ReadEmissionProgress(txn, t, 41, &e));
  EXPECT_TRUE(e.emitted.empty());
  View view;
  s = ReadView(txn, t, "attic", &view);
  EXPECT_TRUE(s.IsNotFound());
  EXPECT_EQ(s.message(), "no view named 'attic'");
  std::vector<std::string> names = {"stale"};
  ASSERT_OK(ListViews(txn, t, &names));
  EXPECT_TRUE(names.empty());
  PhotonMapMemory fallback;
  PhotonMapView map;
  EXPECT_TRUE(ReadPhotonMap(txn, t, 41, &fallback, &map).IsNotFound());
}

TEST(Schema, DamagedRoomRecordIsCorruptionNamingTheRoomsKey) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  const BuildingTables& t = db->tables();
  const Room room = SampleRoom(3);
  std::string payload;
  EncodeRoom(room, &payload);
  std::string framed;
  EncodeRecord(uint16_t(RecordType::kRoom), kRoomFormat.version, kRoomFormat.codec, payload,
               &framed);

  auto expect_corrupt = [&](const std::string& value, const std::string& what,
                            const std::string& part) {
    ASSERT_OK(db->env().Update(
        [&](WriteTransaction& txn) { return txn.Put(t.rooms, RoomKey(3), value); }));
    ReadTransaction txn;
    ASSERT_OK(db->env().BeginRead(&txn));
    Room out;
    Status s = ReadRoom(txn, t, 3, &out);
    ASSERT_TRUE(s.IsCorruption()) << what << ": " << s.ToString();
    EXPECT_TRUE(Contains(s.message(), "rooms key 00000003")) << what << ": " << s.message();
    EXPECT_TRUE(Contains(s.message(), part)) << what << ": " << s.message();
  };
  expect_corrupt(framed.substr(0, framed.size() - 1), "truncated", "truncated?");
  expect_corrupt(framed.substr(0, 10), "shorter than a header", "shorter than its 24-byte header");
  std::string flipped = framed;
  flipped[framed.size() / 2] = char(flipped[framed.size() / 2] ^ 0x20);
  expect_corrupt(flipped, "flipped byte", "checksum mismatch in room record");

  // Framing intact (a checksum computed over the damage), payload truncated.
  std::string short_payload;
  EncodeRecord(uint16_t(RecordType::kRoom), kRoomFormat.version, kRoomFormat.codec,
               ByteView(payload.data(), payload.size() - 3), &short_payload);
  expect_corrupt(short_payload, "truncated payload", "room record payload is malformed");

  // Framing and payload intact, room inconsistent.
  Room bad = room;
  bad.triangle_material[0] = 7;
  std::string bad_payload, bad_framed;
  EncodeRoom(bad, &bad_payload);
  EncodeRecord(uint16_t(RecordType::kRoom), kRoomFormat.version, kRoomFormat.codec, bad_payload,
               &bad_framed);
  expect_corrupt(bad_framed, "invalid room", "triangle 0 uses material 7 of 3");

  // Another record type under a room key.
  std::string stats_framed, stats_payload;
  EncodeRoomStats(SampleStats(), &stats_payload);
  EncodeRecord(uint16_t(RecordType::kRoomStats), 1, Codec::kRaw, stats_payload, &stats_framed);
  expect_corrupt(stats_framed, "wrong type", "where a room record (type 2) was expected");

  // And the intact record still reads.
  ASSERT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return txn.Put(t.rooms, RoomKey(3), framed); }));
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  Room out;
  ASSERT_OK(ReadRoom(txn, t, 3, &out));
  ExpectRoomEq(out, room);
}

// The memo's table grows past its reservation, and each room's entries answer only for the
// checksums last added: a room's record, and the pair of room and grid records.
TEST(Schema, ValidatedRoomsAnswersOnlyForTheChecksumsAdded) {
  ValidatedRooms v;
  v.Reserve(2);
  RoomFingerprint f, got;
  f.geometry_hash = 99;
  f.bounds.Extend(Vec3f{1, 2, 3});
  v.Add(5, 11, f);
  v.AddGrid(7, 11, 22);
  EXPECT_TRUE(v.Contains(5, 11));
  EXPECT_FALSE(v.Contains(5, 12));
  EXPECT_FALSE(v.Contains(7, 11));    // a grid entry says nothing of the room's record
  EXPECT_FALSE(v.Contains(100, 11));  // past the table
  EXPECT_TRUE(v.ContainsGrid(7, 11, 22));
  EXPECT_FALSE(v.ContainsGrid(7, 11, 23));
  EXPECT_FALSE(v.ContainsGrid(7, 12, 22));
  EXPECT_FALSE(v.ContainsGrid(5, 11, 22));
  ASSERT_TRUE(v.Fingerprint(5, 11, &got));
  EXPECT_EQ(got.geometry_hash, 99u);
  EXPECT_TRUE(got.bounds.lo == f.bounds.lo && got.bounds.hi == f.bounds.hi);
  EXPECT_FALSE(v.Fingerprint(5, 12, &got));
  EXPECT_FALSE(v.Fingerprint(7, 11, &got));  // a grid entry says nothing of the room's geometry
  f.geometry_hash = 98;
  v.Add(5, 12, f);  // a new record of room 5 replaces the old
  EXPECT_FALSE(v.Contains(5, 11));
  EXPECT_TRUE(v.Contains(5, 12));
  EXPECT_FALSE(v.Fingerprint(5, 11, &got));
  ASSERT_TRUE(v.Fingerprint(5, 12, &got));
  EXPECT_EQ(got.geometry_hash, 98u);
  v.AddGrid(7, 13, 22);
  EXPECT_FALSE(v.ContainsGrid(7, 11, 22));
  EXPECT_TRUE(v.ContainsGrid(7, 13, 22));
  // A wild id (a record's id is what its bytes say) is not listed, and allocates nothing.
  v.Add(4000000000u, 11, f);
  EXPECT_FALSE(v.Contains(4000000000u, 11));
  EXPECT_TRUE(v.Contains(5, 12));
}

// A ValidatedRooms memo lets a reload skip Room::Validate only for the very bytes that passed it:
// an invalid record of a room the memo lists, with another checksum, is still refused, at every
// read, and a refused record is never listed.
TEST(Schema, ValidatedRoomsSkipsOnlyTheRecordThatPassed) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  const BuildingTables& t = db->tables();
  const Room room = SampleRoom(3);
  Room bad = room;
  bad.triangle_material[0] = 7;
  auto framed = [](const Room& r) {
    FramedRoom f;
    FrameRoom(r, &f);
    return f.room_record;
  };
  auto put = [&](const std::string& value) {
    ASSERT_OK(db->env().Update(
        [&](WriteTransaction& txn) { return txn.Put(t.rooms, RoomKey(3), value); }));
  };
  auto read = [&](ValidatedRooms* memo, Room* out) {
    ReadTransaction txn;
    Status s = db->env().BeginRead(&txn);
    if (!s.ok()) return s;
    return ReadRoom(txn, t, 3, out, memo);
  };
  ValidatedRooms memo;
  const std::string good = framed(room);
  uint64_t good_sum;
  std::memcpy(&good_sum, good.data() + 16, 8);
  EXPECT_FALSE(memo.Contains(3, good_sum));

  put(framed(bad));
  for (int i = 0; i < 2; ++i) {
    Room out;
    Status s = read(&memo, &out);
    ASSERT_TRUE(s.IsCorruption()) << i << ": " << s.ToString();
    EXPECT_TRUE(Contains(s.message(), "triangle 0 uses material 7 of 3")) << s.message();
    EXPECT_TRUE(Contains(s.message(), "rooms key 00000003")) << s.message();
  }

  put(good);
  for (int i = 0; i < 2; ++i) {
    Room out;
    ASSERT_OK(read(&memo, &out));
    ExpectRoomEq(out, room);
    EXPECT_TRUE(memo.Contains(3, good_sum));
    // With the room that passed, its fingerprint, which grids are checked against.
    RoomFingerprint f;
    ASSERT_TRUE(memo.Fingerprint(3, good_sum, &f));
    const RoomFingerprint expected = FingerprintOf(room);
    EXPECT_EQ(f.geometry_hash, expected.geometry_hash);
    EXPECT_TRUE(f.bounds.lo == expected.bounds.lo && f.bounds.hi == expected.bounds.hi);
  }
  // The same room with other bytes: checked again, refused.
  put(framed(bad));
  Room out;
  Status s = read(&memo, &out);
  ASSERT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_TRUE(Contains(s.message(), "triangle 0 uses material 7 of 3")) << s.message();
  // The stored room's decode through StoredRoom takes the memo too.
  put(good);
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  StoredRoom stored;
  ASSERT_OK(ReadStoredRoom(txn, t, 3, &stored));
  Room decoded;
  ASSERT_OK(DecodeStoredRoom(stored, &decoded, &memo));
  ExpectRoomEq(decoded, room);
}

// ---------------------------------------------------------------------------------------------
// Blocks

TEST(Schema, NextBlockSequenceAndForEachRoomBlockAcrossRoomsWithGaps) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  const BuildingTables& t = db->tables();
  // pending: rooms 1 {0, 1, 7}, 2 {3}, 4 {0}, 0xfffffffe {5}, 0xffffffff {2, 9}.
  // impacts: room 2 {0, 4} only, so its last room is not the last possible one.
  const std::vector<std::pair<uint32_t, uint64_t>> pending_keys = {
      {1, 7}, {1, 0}, {2, 3}, {1, 1}, {4, 0}, {0xfffffffe, 5}, {UINT32_MAX, 9}, {UINT32_MAX, 2}};
  auto block_of = [](uint32_t room, uint64_t seq) {
    std::vector<PendingPhoton> b;
    for (uint32_t i = 0; i < 1 + seq % 3; ++i)
      b.push_back(SamplePending(room * 31 + uint32_t(seq) + i));
    return b;
  };
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) {
    for (const auto& [room, seq] : pending_keys) {
      const std::vector<PendingPhoton> b = block_of(room, seq);
      CELLAR_RETURN_IF_ERROR(WritePendingBlock(txn, t, room, seq, b.data(), b.size()));
    }
    const PhotonImpact one = SampleImpact(0);
    CELLAR_RETURN_IF_ERROR(WriteImpactBlock(txn, t, 2, 0, &one, 1));
    return WriteImpactBlock(txn, t, 2, 4, &one, 1);
  }));

  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  auto next = [&](const Table& table, uint32_t room) {
    uint64_t n = 12345;
    EXPECT_OK(NextBlockSequence(txn, table, room, &n));
    return n;
  };
  EXPECT_EQ(next(t.pending, 0), 0u);
  EXPECT_EQ(next(t.pending, 1), 8u);
  EXPECT_EQ(next(t.pending, 2), 4u);
  EXPECT_EQ(next(t.pending, 3), 0u);
  EXPECT_EQ(next(t.pending, 4), 1u);
  EXPECT_EQ(next(t.pending, 5), 0u);
  EXPECT_EQ(next(t.pending, 0xfffffffd), 0u);
  EXPECT_EQ(next(t.pending, 0xfffffffe), 6u);
  EXPECT_EQ(next(t.pending, UINT32_MAX), 10u);
  EXPECT_EQ(next(t.impacts, 1), 0u);  // before the first key
  EXPECT_EQ(next(t.impacts, 2), 5u);  // the table's last room
  EXPECT_EQ(next(t.impacts, 3), 0u);  // past the last key
  EXPECT_EQ(next(t.impacts, UINT32_MAX), 0u);
  EXPECT_EQ(next(t.rays, 0), 0u);  // empty table
  EXPECT_EQ(next(t.rays, UINT32_MAX), 0u);

  auto visit = [&](uint32_t room) {
    std::vector<uint64_t> seqs;
    Status s = ForEachRoomBlock(
        txn, t.pending, room, [&](uint64_t seq, ByteView value, const std::string& where) {
          EXPECT_EQ(where, Transaction::Where(t.pending, RoomSeqKey(room, seq)));
          std::vector<PendingPhoton> fallback;
          MappedArray<PendingPhoton> items;
          CELLAR_RETURN_IF_ERROR(DecodeBlock(value, kPendingBlockFormat, where, &fallback, &items));
          const std::vector<PendingPhoton> want = block_of(room, seq);
          EXPECT_EQ(items.size(), want.size());
          EXPECT_TRUE(items.size() == want.size() &&
                      SameBytes(items.data(), want.data(), want.size()))
              << where;
          seqs.push_back(seq);
          return Status::OK();
        });
    EXPECT_OK(s);
    return seqs;
  };
  using Seqs = std::vector<uint64_t>;
  EXPECT_EQ(visit(0), Seqs{});
  EXPECT_EQ(visit(1), (Seqs{0, 1, 7}));
  EXPECT_EQ(visit(2), (Seqs{3}));
  EXPECT_EQ(visit(3), Seqs{});
  EXPECT_EQ(visit(4), (Seqs{0}));
  EXPECT_EQ(visit(0xfffffffe), (Seqs{5}));
  EXPECT_EQ(visit(UINT32_MAX), (Seqs{2, 9}));
  EXPECT_EQ(Transaction::Where(t.pending, RoomSeqKey(1, 7)),
            "pending key 00000001.00000000.00000007");

  // A callback's failure ends the walk.
  int calls = 0;
  Status s = ForEachRoomBlock(txn, t.pending, 1, [&](uint64_t, ByteView, const std::string& where) {
    ++calls;
    return Status::Corruption(where + ": refused");
  });
  EXPECT_TRUE(s.IsCorruption());
  EXPECT_EQ(s.message(), "pending key 00000001.00000000.00000000: refused");
  EXPECT_EQ(calls, 1);
  txn.Close();

  // A key under the room's prefix that is not a room + sequence key is corruption.
  ASSERT_OK(db->env().Update([&](WriteTransaction& w) {
    return w.Put(t.pending, RoomKey(4) + "x", std::string("junk"));
  }));
  ASSERT_OK(db->env().BeginRead(&txn));
  s = ForEachRoomBlock(txn, t.pending, 4,
                       [&](uint64_t, ByteView, const std::string&) { return Status::OK(); });
  EXPECT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_TRUE(Contains(s.message(), "not a room+sequence key")) << s.message();
}

TEST(Schema, DecodeBlockCopiesMisalignedValuesIntoTheFallback) {
  std::vector<PendingPhoton> pending;
  for (uint32_t i = 0; i < 3; ++i) pending.push_back(SamplePending(i));
  std::string framed;
  EncodeRecord(uint16_t(RecordType::kPendingBlock), 1, Codec::kRaw,
               ByteView(pending.data(), pending.size() * sizeof(PendingPhoton)), &framed);
  // Place the record at every offset in an 8-aligned buffer: the payload (24 bytes in) is aligned
  // for PendingPhoton only at offsets that are multiples of 8.
  std::vector<uint64_t> storage(framed.size() / 8 + 4);
  auto* base = reinterpret_cast<uint8_t*>(storage.data());
  for (size_t offset = 0; offset < 8; ++offset) {
    std::memcpy(base + offset, framed.data(), framed.size());
    const ByteView value(base + offset, framed.size());
    std::vector<PendingPhoton> fallback;
    MappedArray<PendingPhoton> items;
    ASSERT_OK(DecodeBlock(value, kPendingBlockFormat, "pending key test", &fallback, &items));
    ASSERT_EQ(items.size(), pending.size());
    EXPECT_TRUE(SameBytes(items.data(), pending.data(), pending.size())) << offset;
    EXPECT_EQ(reinterpret_cast<uintptr_t>(items.data()) % alignof(PendingPhoton), 0u);
    if (offset == 0) {
      EXPECT_EQ(reinterpret_cast<const uint8_t*>(items.data()), base + kRecordHeaderSize);
      EXPECT_TRUE(fallback.empty());
    } else {
      EXPECT_EQ(items.data(), fallback.data()) << offset;
      EXPECT_EQ(fallback.size(), pending.size());
    }
  }
  // A 4-byte aligned type is read in place at 4-aligned offsets and copied at 2-aligned ones,
  // which is all LMDB guarantees for values inside leaf pages.
  std::vector<PhotonImpact> impacts = {SampleImpact(1), SampleImpact(2)};
  framed.clear();
  EncodeRecord(uint16_t(RecordType::kImpactBlock), 1, Codec::kRaw,
               ByteView(impacts.data(), impacts.size() * sizeof(PhotonImpact)), &framed);
  for (size_t offset : {2, 4, 6}) {
    std::memcpy(base + offset, framed.data(), framed.size());
    std::vector<PhotonImpact> fallback;
    MappedArray<PhotonImpact> items;
    ASSERT_OK(DecodeBlock(ByteView(base + offset, framed.size()), kImpactBlockFormat, "impacts",
                          &fallback, &items));
    ASSERT_EQ(items.size(), impacts.size());
    EXPECT_TRUE(SameBytes(items.data(), impacts.data(), impacts.size()));
    EXPECT_EQ(fallback.empty(), offset % 4 == 0) << offset;
  }
}

TEST(Schema, SmallBlocksInLeafPagesDecodeCorrectly) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  const BuildingTables& t = db->tables();
  // One-photon blocks (88-byte values) are stored inline in leaf pages; with keys of 12 bytes and
  // LMDB's 8-byte node header, the payload lands 2-aligned only. Write several so that both
  // alignments are likely, and check each against what was written either way.
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) {
    for (uint32_t i = 0; i < 20; ++i) {
      const PendingPhoton p = SamplePending(i);
      CELLAR_RETURN_IF_ERROR(WritePendingBlock(txn, t, 6, i, &p, 1));
    }
    return Status::OK();
  }));
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  int copied = 0;
  ASSERT_OK(ForEachRoomBlock(
      txn, t.pending, 6, [&](uint64_t seq, ByteView value, const std::string& where) {
        std::vector<PendingPhoton> fallback;
        MappedArray<PendingPhoton> items;
        CELLAR_RETURN_IF_ERROR(DecodeBlock(value, kPendingBlockFormat, where, &fallback, &items));
        const PendingPhoton want = SamplePending(uint32_t(seq));
        EXPECT_EQ(items.size(), 1u);
        EXPECT_TRUE(items.size() == 1 && SameBytes(items.data(), &want, 1)) << where;
        const bool aligned = reinterpret_cast<uintptr_t>(value.data() + kRecordHeaderSize) %
                                 alignof(PendingPhoton) ==
                             0;
        EXPECT_EQ(fallback.empty(), aligned) << where;
        if (!aligned) {
          EXPECT_EQ(items.data(), fallback.data());
        }
        copied += !aligned;
        return Status::OK();
      }));
  // LMDB's layout is deterministic: half of these land 8-misaligned, so the copy path ran.
  EXPECT_GT(copied, 0);
  RecordProperty("misaligned_small_blocks", copied);
}

TEST(Schema, DecodeBlockRefusesPartialItemsAndOtherTypes) {
  std::string framed;
  EncodeRecord(uint16_t(RecordType::kPendingBlock), 1, Codec::kRaw, std::string(65, '\0'), &framed);
  std::vector<PendingPhoton> fallback;
  MappedArray<PendingPhoton> items;
  Status s = DecodeBlock(framed, kPendingBlockFormat, "pending key x", &fallback, &items);
  ASSERT_TRUE(s.IsCorruption());
  EXPECT_EQ(
      s.message(),
      "pending key x: pending photon block of 65 bytes is not a whole number of 64-byte items");

  framed.clear();
  const PhotonImpact one = SampleImpact(0);
  EncodeRecord(uint16_t(RecordType::kImpactBlock), 1, Codec::kRaw, ByteView(&one, sizeof(one)),
               &framed);
  s = DecodeBlock(framed, kPendingBlockFormat, "pending key y", &fallback, &items);
  ASSERT_TRUE(s.IsCorruption());
  EXPECT_TRUE(Contains(s.message(), "record type 5 where a pending photon block record (type 4)"))
      << s.message();

  // An empty block is a valid block of no items.
  framed.clear();
  EncodeRecord(uint16_t(RecordType::kPendingBlock), 1, Codec::kRaw, ByteView(), &framed);
  ASSERT_OK(DecodeBlock(framed, kPendingBlockFormat, "pending key z", &fallback, &items));
  EXPECT_TRUE(items.empty());
}

// ---------------------------------------------------------------------------------------------
// Photon maps

// Distinct nodes: node i's bytes hold i, so an array out of order or shifted by a chunk differs.
std::vector<PhotonNode> CountingNodes(size_t n) {
  std::vector<PhotonNode> nodes(n);
  for (size_t i = 0; i < n; ++i) {
    nodes[i] = SampleNode(uint32_t(i % 1000));
    std::memcpy(reinterpret_cast<uint8_t*>(&nodes[i]) + 8, &i, 4);
  }
  return nodes;
}

// The keys of `room`'s chunk records (global and caustic).
std::vector<std::string> ChunkKeys(BuildingDb& db, uint32_t room, size_t* full_chunk_value) {
  std::vector<std::string> keys;
  ReadTransaction txn;
  EXPECT_OK(db.env().BeginRead(&txn));
  EXPECT_OK(txn.ForEachWithPrefix(db.tables().maps, RoomKey(room),
                                  [&](ByteView key, MappedBytes value, bool*) -> Status {
                                    uint32_t r, index;
                                    bool caustic;
                                    if (ParseMapChunkKey(key, &r, &caustic, &index)) {
                                      keys.push_back(key.ToString());
                                      if (full_chunk_value && index == 0) {
                                        *full_chunk_value = value.bytes().size();
                                      }
                                    }
                                    return Status::OK();
                                  }));
  return keys;
}

TEST(Schema, LargeMapIsStoredInChunksAndReadAsOneArrayWithoutACopy) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  const BuildingTables& t = db->tables();
  const std::vector<PhotonNode> nodes = CountingNodes(3 * kMapChunkNodes + 1234);
  PhotonMapHeader h;
  h.count = nodes.size();
  h.frame = SampleFrame();
  ASSERT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return WritePhotonMap(txn, t, 3, h, nodes.data()); }));
  size_t full_value = 0;
  EXPECT_EQ(ChunkKeys(*db, 3, &full_value).size(), 4u);
  // A full chunk takes an impact block's pages: 16 bytes of page header, then the value.
  EXPECT_EQ(16 + full_value, size_t(257) * 4096);
  {
    ReadTransaction txn;
    ASSERT_OK(db->env().BeginRead(&txn));
    PhotonMapMemory memory;
    PhotonMapView view;
    ASSERT_OK(ReadPhotonMap(txn, t, 3, &memory, &view));
    EXPECT_EQ(view.header.count, nodes.size());
    EXPECT_EQ(view.header.chunks, 4u);
    ASSERT_EQ(view.nodes.size(), nodes.size());
    EXPECT_TRUE(memory.copy.empty()) << "a chunked map is aliased, not copied";
    ASSERT_FALSE(memory.alias.empty());
    EXPECT_EQ(static_cast<const void*>(view.nodes.data()),
              static_cast<const void*>(memory.alias.data()));
    EXPECT_EQ(std::memcmp(view.nodes.data(), nodes.data(), nodes.size() * sizeof(PhotonNode)), 0);
    uint64_t photons = 0;
    bool has_map = false;
    ASSERT_OK(CountMapPhotons(txn, t, 3, &photons, &has_map, nullptr));
    EXPECT_EQ(photons, nodes.size());
  }
  // Replaced by a smaller map: the chunks past its own are gone; then by an unchunked one.
  for (size_t n : {size_t(kMapChunkNodes) + 5, size_t(900)}) {
    PhotonMapHeader smaller = h;
    smaller.count = n;
    ASSERT_OK(db->env().Update(
        [&](WriteTransaction& txn) { return WritePhotonMap(txn, t, 3, smaller, nodes.data()); }));
    EXPECT_EQ(ChunkKeys(*db, 3, nullptr).size(), PhotonMapChunks(n)) << n;
    ReadTransaction txn;
    ASSERT_OK(db->env().BeginRead(&txn));
    PhotonMapMemory memory;
    PhotonMapView view;
    ASSERT_OK(ReadPhotonMap(txn, t, 3, &memory, &view));
    ASSERT_EQ(view.nodes.size(), n);
    EXPECT_EQ(std::memcmp(view.nodes.data(), nodes.data(), n * sizeof(PhotonNode)), 0) << n;
  }
  ASSERT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return WriteCausticMap(txn, t, 3, h, nodes.data()); }));
  EXPECT_EQ(ChunkKeys(*db, 3, nullptr).size(), 4u);
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) { return DeletePhotonMaps(txn, t, 3); }));
  EXPECT_TRUE(ChunkKeys(*db, 3, nullptr).empty());
}

TEST(Schema, ChunkedMapReservedInPlaceIsAliasedWithWriteMapAndStagedWithout) {
  const std::vector<PhotonNode> nodes = CountingNodes(2 * kMapChunkNodes + 77);
  PhotonMapHeader h;
  h.count = nodes.size();
  h.frame = SampleFrame();
  h.flags = kMapConsumedImpacts;
  for (bool write_map : {false, true}) {
    SCOPED_TRACE(write_map ? "write_map" : "no write_map");
    TempDir dir;
    std::unique_ptr<BuildingDb> db;
    ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
    db.reset();
    BuildingOpenOptions o = TestOptions();
    o.write_map = write_map;
    ASSERT_OK(BuildingDb::Open(dir.path(), o, &db));
    const BuildingTables& t = db->tables();
    ASSERT_OK(db->env().Update([&](WriteTransaction& txn) -> Status {
      CELLAR_RETURN_IF_ERROR(WritePhotonMap(txn, t, 1, h, nodes.data()));
      ReservedPhotonMap map;
      CELLAR_RETURN_IF_ERROR(ReservePhotonMap(txn, t, 2, false, nodes.size(), &map));
      EXPECT_EQ(map.alias.empty(), !write_map);
      EXPECT_EQ(map.staging.empty(), write_map);
      std::memcpy(map.nodes, nodes.data(), nodes.size() * sizeof(PhotonNode));
      return FinishPhotonMap(txn, t, &map, h);
    }));
    EXPECT_EQ(ChunkKeys(*db, 2, nullptr).size(), 3u);
    ReadTransaction txn;
    ASSERT_OK(db->env().BeginRead(&txn));
    PhotonMapMemory written, reserved;
    PhotonMapView a, b;
    ASSERT_OK(ReadPhotonMap(txn, t, 1, &written, &a));
    ASSERT_OK(ReadPhotonMap(txn, t, 2, &reserved, &b));
    EXPECT_EQ(std::memcmp(&a.header, &b.header, sizeof a.header), 0);
    ASSERT_EQ(b.nodes.size(), nodes.size());
    EXPECT_EQ(std::memcmp(b.nodes.data(), nodes.data(), nodes.size() * sizeof(PhotonNode)), 0);
  }
}

TEST(Schema, ChunkedMapWithAMissingOrWrongChunkIsCorruption) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  const BuildingTables& t = db->tables();
  const std::vector<PhotonNode> nodes = CountingNodes(kMapChunkNodes + 10);
  PhotonMapHeader h;
  h.count = nodes.size();
  h.frame = SampleFrame();
  ASSERT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return WritePhotonMap(txn, t, 4, h, nodes.data()); }));
  auto read = [&] {
    ReadTransaction txn;
    EXPECT_OK(db->env().BeginRead(&txn));
    PhotonMapMemory memory;
    PhotonMapView view;
    return ReadPhotonMap(txn, t, 4, &memory, &view);
  };
  ASSERT_OK(read());
  // Chunk 1 holds chunk 0's nodes (its header says index 0): refused, naming the chunk.
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) -> Status {
    MappedBytes first;
    CELLAR_RETURN_IF_ERROR(txn.Get(t.maps, MapChunkKey(4, false, 0), &first));
    const std::string copy = first.bytes().ToString();
    return txn.Put(t.maps, MapChunkKey(4, false, 1), ByteView(copy));
  }));
  Status s = read();
  EXPECT_EQ(s.code(), StatusCode::kCorruption) << s.ToString();
  EXPECT_TRUE(Contains(s.message(), "chunk 1")) << s.message();
  ASSERT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return txn.Delete(t.maps, MapChunkKey(4, false, 1)); }));
  s = read();
  EXPECT_EQ(s.code(), StatusCode::kCorruption)
      << s.ToString() << ": a missing chunk is no missing map";
  EXPECT_TRUE(Contains(s.message(), "chunk 1 of 2 is missing")) << s.message();
}

TEST(Schema, PhotonMapReadsInPlaceOrFromTheFallback) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  const BuildingTables& t = db->tables();
  const PhotonNode one = SampleNode(9);
  PhotonMapHeader small;
  small.count = 1;
  PhotonMapHeader none;
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) {
    CELLAR_RETURN_IF_ERROR(WritePhotonMap(txn, t, 1, small, &one));
    return WritePhotonMap(txn, t, 2, none, nullptr);
  }));
  ReadTransaction txn;
  ASSERT_OK(db->env().BeginRead(&txn));
  PhotonMapMemory fallback;
  PhotonMapView map;
  ASSERT_OK(ReadPhotonMap(txn, t, 1, &fallback, &map));
  EXPECT_EQ(map.header.count, 1u);
  ASSERT_EQ(map.nodes.size(), 1u);
  EXPECT_TRUE(SameBytes(map.nodes.data(), &one, 1));
  if (!fallback.copy.empty()) {
    EXPECT_EQ(map.nodes.data(), fallback.copy.data());
  }
  ASSERT_OK(ReadPhotonMap(txn, t, 2, &fallback, &map));
  EXPECT_EQ(map.header.count, 0u);
  EXPECT_TRUE(map.nodes.empty());
}

TEST(Schema, PhotonMapRefusesACountThatDisagreesWithItsBytes) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  const BuildingTables& t = db->tables();
  const PhotonNode nodes[2] = {SampleNode(1), SampleNode(2)};
  auto put_map = [&](uint64_t count, size_t node_count, size_t extra_bytes) {
    PhotonMapHeader h;
    h.count = count;
    std::string payload(reinterpret_cast<const char*>(&h), sizeof(h));
    payload.append(reinterpret_cast<const char*>(nodes), node_count * sizeof(PhotonNode));
    payload.append(extra_bytes, '\0');
    return db->env().Update([&](WriteTransaction& txn) {
      return txn.PutRecord(t.maps, RoomKey(8), uint16_t(RecordType::kPhotonMap),
                           kPhotonMapFormat.version, kPhotonMapFormat.codec, payload);
    });
  };
  auto read = [&] {
    ReadTransaction txn;
    EXPECT_OK(db->env().BeginRead(&txn));
    PhotonMapMemory fallback;
    PhotonMapView map;
    return ReadPhotonMap(txn, t, 8, &fallback, &map);
  };
  ASSERT_OK(put_map(2, 2, 0));
  EXPECT_OK(read());
  ASSERT_OK(put_map(3, 2, 0));
  Status s = read();
  EXPECT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_TRUE(Contains(s.message(), "maps key 00000008: photon map header says 3 photons"))
      << s.message();
  ASSERT_OK(put_map(1, 1, 7));  // a partial node after the last
  EXPECT_TRUE(read().IsCorruption());
  // A count whose byte size wraps around 64 bits to the bytes present: 16 (2^60 + 1) = 16 mod 2^64.
  ASSERT_OK(put_map((uint64_t(1) << 60) + 1, 1, 0));
  s = read();
  EXPECT_TRUE(s.IsCorruption()) << s.ToString();
  // Shorter than the header.
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) {
    return txn.PutRecord(t.maps, RoomKey(8), uint16_t(RecordType::kPhotonMap),
                         kPhotonMapFormat.version, Codec::kRaw,
                         std::string(sizeof(PhotonMapHeader) - 1, '\0'));
  }));
  s = read();
  EXPECT_TRUE(s.IsCorruption());
  EXPECT_TRUE(Contains(s.message(), "photon map shorter than its header")) << s.message();
}

// A map of the first layout (24-byte nodes, version 1) or of an unknown later one is refused by
// name; a frame that is not finite, or unknown flags, is refused as corrupt: never read.
TEST(Schema, PhotonMapRefusesOtherVersionsAndBadFrames) {
  TempDir dir;
  std::unique_ptr<BuildingDb> db;
  ASSERT_OK(CreateWithMeta(dir.path(), SampleMeta(), &db));
  const BuildingTables& t = db->tables();
  const PhotonNode node = SampleNode(3);
  auto put = [&](uint16_t version, const PhotonMapHeader& h) {
    std::string payload(reinterpret_cast<const char*>(&h), sizeof(h));
    payload.append(reinterpret_cast<const char*>(&node), sizeof node);
    return db->env().Update([&](WriteTransaction& txn) {
      return txn.PutRecord(t.maps, RoomKey(8), uint16_t(RecordType::kPhotonMap), version,
                           Codec::kRaw, payload);
    });
  };
  auto read = [&] {
    ReadTransaction txn;
    EXPECT_OK(db->env().BeginRead(&txn));
    PhotonMapMemory fallback;
    PhotonMapView map;
    return ReadPhotonMap(txn, t, 8, &fallback, &map);
  };
  PhotonMapHeader good;
  good.count = 1;
  good.frame = SampleFrame();
  ASSERT_OK(put(kPhotonMapFormat.version, good));
  EXPECT_OK(read());
  for (uint16_t version : {uint16_t(1), uint16_t(kPhotonMapFormat.version + 1)}) {
    ASSERT_OK(put(version, good));
    const Status s = read();
    EXPECT_EQ(s.code(), StatusCode::kVersionMismatch) << s.ToString();
    EXPECT_TRUE(Contains(s.message(), "photon map")) << s.message();
  }
  for (float bad : {NAN, INFINITY}) {
    for (int field = 0; field < 2; ++field) {
      PhotonMapHeader h = good;
      (field == 0 ? h.frame.lo : h.frame.step)[1] = bad;
      ASSERT_OK(put(kPhotonMapFormat.version, h));
      const Status s = read();
      EXPECT_TRUE(s.IsCorruption()) << s.ToString();
      EXPECT_TRUE(Contains(s.message(), "maps key 00000008: photon map's quantization frame"))
          << s.message();
    }
  }
  PhotonMapHeader negative = good;
  negative.frame.step[0] = -1e-3f;
  ASSERT_OK(put(kPhotonMapFormat.version, negative));
  EXPECT_TRUE(read().IsCorruption());
  PhotonMapHeader flags = good;
  flags.flags = 6;
  ASSERT_OK(put(kPhotonMapFormat.version, flags));
  const Status s = read();
  EXPECT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_TRUE(Contains(s.message(), "unknown flags")) << s.message();
}

}  // namespace
}  // namespace cellar
