// Tests of audit/verify.h on a traced two-rooms database: it verifies clean, and each kind of
// damage (a flipped byte, a truncated value, a NaN behind a valid checksum, a broken ledger, an
// asymmetric portal, a map that is not a kd-tree) is reported with its table and key. Then random
// byte flips in the database file: `cellar verify`, `cellar stats` and `cellar trace` exit with
// a one-line error or succeed, and never crash.
#include "audit/verify.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "modeler/generate.h"
#include "render/map_builder.h"
#include "schema/keys.h"
#include "schema/record_format.h"
#include "schema/room_codec.h"
#include "tests/support/cellar_command.h"
#include "tests/support/files.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

constexpr uint32_t kPhotonsPerLight = 3000;

// A generated two-rooms building, traced and (with `maps`) mapped, reopened writable. The maps
// consume the impact blocks: tests of the blocks leave them out.
// Traced in `coding` (the default layout unless given): a test that forges impact blocks with
// WriteImpactBlock's default cellar24 traces in cellar24, so that verify reads the forged block
// instead of refusing its layout.
std::unique_ptr<BuildingDb> MakeTracedTwoRooms(
    const std::string& dir, bool maps = true,
    std::optional<ImpactBlockCoding> coding = std::nullopt) {
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(dir, "two-rooms");
  if (db == nullptr) return nullptr;
  TraceOptions t;
  t.photons_per_light = kPhotonsPerLight;
  t.impact_blocks = coding;
  TraceSummary ts;
  EXPECT_OK(TraceBuilding(*db, t, &ts));
  if (maps) {
    MapBuildSummary ms;
    EXPECT_OK(BuildPhotonMaps(*db, MapBuildOptions(), &ms));
  }
  return db;
}

VerifyReport Verify(BuildingDb& db) {
  VerifyReport r;
  EXPECT_OK(VerifyBuilding(db, &r));
  return r;
}

std::string Lines(const VerifyReport& r) {
  std::string s;
  for (const VerifyProblem& p : r.problems) s += p.ToString() + "\n";
  return s;
}

// True when a problem of `table` is named exactly `where` and says `what`.
bool HasProblem(const VerifyReport& r, const std::string& table, const std::string& where,
                const std::string& what) {
  return std::any_of(r.problems.begin(), r.problems.end(), [&](const VerifyProblem& p) {
    return p.table == table && p.where == where && p.what.find(what) != std::string::npos;
  });
}

// The raw value stored under `key` (a copy).
std::string RawValue(BuildingDb& db, const Table& table, const std::string& key) {
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  MappedBytes v;
  EXPECT_OK(rt.Get(table, key, &v));
  return v.bytes().ToString();
}

void PutRaw(BuildingDb& db, const Table& table, const std::string& key, const std::string& value) {
  ASSERT_OK(db.env().Update([&](WriteTransaction& txn) { return txn.Put(table, key, value); }));
}

std::vector<PhotonImpact> FirstImpactBlock(BuildingDb& db, uint32_t room) {
  const std::string v = RawValue(db, db.tables().impacts, RoomSeqKey(room, 0));
  std::vector<PhotonImpact> out((v.size() - kRecordHeaderSize) / sizeof(PhotonImpact));
  std::memcpy(out.data(), v.data() + kRecordHeaderSize, out.size() * sizeof(PhotonImpact));
  return out;
}

TEST(Verify, CleanTracedDatabaseVerifies) {
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"));
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(r.ok()) << Lines(r);
  EXPECT_TRUE(r.traced);
  EXPECT_EQ(r.rooms, 2u);
  EXPECT_EQ(r.maps, 2u);
  EXPECT_GT(r.impacts, kPhotonsPerLight);
  EXPECT_EQ(r.map_photons, r.impacts);
  EXPECT_EQ(r.pending_photons, 0u);
}

// A trace stopped between room visits leaves photons waiting in pending blocks: the ledger counts
// them and the database still verifies.
TEST(Verify, DatabaseWithPhotonsWaitingVerifies) {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db;
  BuildingOpenOptions o;
  o.sync = SyncMode::kNone;
  ASSERT_OK(BuildingDb::Create(tmp.Sub("db"), o, &db));
  GenerateOptions g;
  g.preset = "two-rooms";
  ASSERT_OK(Generate(g, db.get()));
  db.reset();
  ASSERT_OK(BuildingDb::Open(tmp.Sub("db"), o, &db));
  TraceOptions t;
  t.photons_per_light = 2000;
  TraceSummary ts;
  ASSERT_OK(TraceBuilding(*db, t, &ts));
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(r.ok()) << Lines(r);
  // Put one photon back in flight, as a trace stopped between visits leaves it: room 1's
  // statistics forget that it entered from room 0 and ended there, and a pending block of room 1
  // holds it. Both the building's ledger and the portal's then balance only when verify counts
  // the waiting photon.
  RoomStats st;
  {
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    ASSERT_OK(ReadRoomStats(rt, db->tables(), 1, &st));
  }
  ASSERT_GT(st.Neighbour(0).photons_in, 0u);
  // The photon entered room 1 and its path ended there, say absorbed: undo both.
  ASSERT_GT(st.absorbed_paths, 0u);
  st.Neighbour(0).photons_in--;
  st.photons_in--;
  st.absorbed_paths--;
  for (uint64_t& b : st.path_hits_histogram) {
    if (b > 0) {
      b--;
      break;
    }
  }
  PendingPhoton p{};
  p.position[0] = 4;
  p.position[1] = 2;
  p.position[2] = 1;
  p.direction[0] = 1;
  p.power[0] = p.power[1] = p.power[2] = 0.01f;
  p.from_room = 0;
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) -> Status {
    CELLAR_RETURN_IF_ERROR(WriteRoomStats(txn, db->tables(), 1, st));
    return WritePendingBlock(txn, db->tables(), 1, 0, &p, 1);
  }));
  r = Verify(*db);
  EXPECT_TRUE(r.ok()) << Lines(r);
  EXPECT_EQ(r.pending_photons, 1u);
}

TEST(Verify, FlippedByteIsAChecksumMismatchOfThatRecord) {
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"), /*maps=*/false);
  const std::string key = RoomSeqKey(1, 0);
  std::string v = RawValue(*db, db->tables().impacts, key);
  v[v.size() / 2] ^= 0x10;
  PutRaw(*db, db->tables().impacts, key, v);
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(
      HasProblem(r, "impacts", "impacts key 00000001.00000000.00000000", "checksum mismatch"))
      << Lines(r);
  // The damaged block is left out of the counts, so room 1's statistics disagree with what is
  // left; nothing of room 0 is reported.
  for (const VerifyProblem& p : r.problems) {
    EXPECT_NE(p.where.find("00000001"), std::string::npos) << p.ToString();
  }
}

TEST(Verify, TruncatedValueIsReported) {
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"));
  std::string v = RawValue(*db, db->tables().rooms, RoomKey(0));
  v.resize(v.size() - 7);
  PutRaw(*db, db->tables().rooms, RoomKey(0), v);
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(HasProblem(r, "rooms", "rooms key 00000000", "truncated")) << Lines(r);
  // A header cut short too.
  v.resize(10);
  PutRaw(*db, db->tables().rooms, RoomKey(0), v);
  r = Verify(*db);
  EXPECT_TRUE(HasProblem(r, "rooms", "rooms key 00000000", "shorter than its 24-byte header"))
      << Lines(r);
}

TEST(Verify, NaNBehindAValidChecksumIsReported) {
  TempDir tmp;
  // cellar24: the layout that stores a float position as it is given, NaN included.
  auto db = MakeTracedTwoRooms(tmp.Sub("db"), /*maps=*/false, ImpactBlockCoding());
  std::vector<PhotonImpact> block = FirstImpactBlock(*db, 0);
  ASSERT_GT(block.size(), 10u);
  block[5].position[1] = std::nanf("");
  RoomStats st;
  {
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    ASSERT_OK(ReadRoomStats(rt, db->tables(), 1, &st));
  }
  st.stored_power[2] = INFINITY;
  std::vector<PendingPhoton> pending(1);
  pending[0].direction[2] = 1;
  pending[0].power[0] = NAN;
  pending[0].from_room = 1;
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) -> Status {
    CELLAR_RETURN_IF_ERROR(WriteImpactBlock(txn, db->tables(), 0, 0, block.data(), block.size()));
    CELLAR_RETURN_IF_ERROR(WriteRoomStats(txn, db->tables(), 1, st));
    return WritePendingBlock(txn, db->tables(), 0, 7, pending.data(), 1);
  }));
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(
      HasProblem(r, "impacts", "impacts key 00000000.00000000.00000000", "impact 5: position ("))
      << Lines(r);
  EXPECT_TRUE(HasProblem(r, "stats", "stats key 00000001", "stored power inf")) << Lines(r);
  EXPECT_TRUE(
      HasProblem(r, "pending", "pending key 00000000.00000000.00000007", "photon 0: power (nan"))
      << Lines(r);
}

TEST(Verify, BrokenLedgerIsReported) {
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"));
  RoomStats st;
  {
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    ASSERT_OK(ReadRoomStats(rt, db->tables(), 0, &st));
  }
  // One path too many ended in room 0 (its own histogram agrees, so only the ledger is off),
  // and one photon too many left for room 1.
  st.escaped_paths++;
  st.path_hits_histogram[3]++;
  st.Neighbour(1).photons_out++;
  st.photons_out++;
  ASSERT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return WriteRoomStats(txn, db->tables(), 0, st); }));
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(HasProblem(r, "stats", "stats", "ledger: ")) << Lines(r);
  EXPECT_TRUE(HasProblem(r, "stats", "stats key 00000000", "photons out to room 1")) << Lines(r);
  EXPECT_EQ(r.problems.size(), 2u) << Lines(r);
}

TEST(Verify, AsymmetricPortalIsReported) {
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"));
  Room room;
  {
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    ASSERT_OK(ReadRoom(rt, db->tables(), 1, &room));
  }
  // Room 1's door becomes a wall: its portal triangles take a material, the portal goes.
  ASSERT_EQ(room.portals.size(), 1u);
  for (uint16_t& m : room.triangle_material) {
    if (m == kPortalMaterial) m = 0;
  }
  room.portals.clear();
  ASSERT_OK(
      db->env().Update([&](WriteTransaction& txn) { return WriteRoom(txn, db->tables(), room); }));
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(HasProblem(r, "rooms", "rooms key 00000000", "portal to room 1 has no portal back"))
      << Lines(r);
}

// The plan trusts a room's facts instead of its geometry: facts that disagree with the room's
// record (here a door that its facts no longer list) are reported, and so are facts of a room the
// building does not have.
TEST(Verify, FactsThatDisagreeWithTheirRoomAreReported) {
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"));
  RoomFacts facts;
  {
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    ASSERT_OK(ReadRoomFacts(rt, db->tables(), 1, &facts));
  }
  ASSERT_EQ(facts.portal_neighbours.size(), 1u);
  facts.portal_neighbours.clear();
  std::string payload;
  EncodeRoomFacts(facts, &payload);
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) -> Status {
    const Table& t = db->tables().rooms;
    CELLAR_RETURN_IF_ERROR(txn.PutRecord(t, RoomFactsKey(1), uint16_t(kRoomFactsFormat.type),
                                         kRoomFactsFormat.version, kRoomFactsFormat.codec,
                                         payload));
    return txn.PutRecord(t, RoomFactsKey(7), uint16_t(kRoomFactsFormat.type),
                         kRoomFactsFormat.version, kRoomFactsFormat.codec, payload);
  }));
  VerifyReport r = Verify(*db);
  const Table& t = db->tables().rooms;
  EXPECT_TRUE(HasProblem(r, "rooms", Transaction::Where(t, RoomFactsKey(1)),
                         "the facts do not match room 1's record"))
      << Lines(r);
  EXPECT_TRUE(HasProblem(r, "rooms", Transaction::Where(t, RoomFactsKey(7)),
                         "facts of room 7, which is not a room of this building"))
      << Lines(r);
  EXPECT_EQ(r.problems.size(), 2u) << Lines(r);
}

// Rewrites `room`'s photon map with the root's two children swapped: each then lies on the wrong
// side of the root's split (the test needs them to differ on that axis).
void SwapTheRootsChildren(BuildingDb& db, uint32_t room) {
  PhotonMapHeader h;
  std::vector<PhotonNode> nodes;
  {
    ReadTransaction rt;
    ASSERT_OK(db.env().BeginRead(&rt));
    PhotonMapView view;
    PhotonMapMemory memory;
    ASSERT_OK(ReadPhotonMap(rt, db.tables(), room, &memory, &view));
    h = view.header;
    nodes.assign(view.nodes.begin(), view.nodes.end());
  }
  ASSERT_GT(nodes.size(), 3u);
  const int axis = nodes[0].kd_axis();
  ASSERT_LT(axis, 3);
  ASSERT_NE(nodes[1].q(axis), nodes[2].q(axis)) << "room " << room;
  std::swap(nodes[1], nodes[2]);
  ASSERT_OK(db.env().Update([&](WriteTransaction& txn) {
    return WritePhotonMap(txn, db.tables(), room, h, nodes.data());
  }));
}

TEST(Verify, MapThatIsNotAKdTreeIsReported) {
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"));
  ASSERT_NO_FATAL_FAILURE(SwapTheRootsChildren(*db, 0));
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(HasProblem(r, "maps", "maps key 00000000", "not a kd-tree")) << Lines(r);
  EXPECT_EQ(r.problems.size(), 1u) << Lines(r);
}

// The maps of one read-ahead slice are checked in parallel and reported in key order: both rooms'
// maps broken, two problems, room 0's first, and neither map counted.
TEST(Verify, BrokenMapsOfOneSliceAreReportedInKeyOrder) {
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"));
  for (uint32_t room : {0u, 1u}) ASSERT_NO_FATAL_FAILURE(SwapTheRootsChildren(*db, room));
  VerifyReport r = Verify(*db);
  std::vector<std::string> maps_problems;
  for (const VerifyProblem& p : r.problems) {
    if (p.table == "maps") maps_problems.push_back(p.where);
  }
  const std::vector<std::string> expected = {"maps key 00000000", "maps key 00000001"};
  EXPECT_EQ(maps_problems, expected) << Lines(r);
  EXPECT_TRUE(HasProblem(r, "maps", "maps key 00000001", "not a kd-tree")) << Lines(r);
  EXPECT_EQ(r.maps, 0u) << Lines(r);
}

TEST(Verify, ChunkedMapsVerifyAndAMissingOrStrayChunkIsReported) {
  TempDir tmp;
  std::unique_ptr<BuildingDb> db = GeneratedBuilding(tmp.Sub("db"), "two-rooms");
  ASSERT_NE(db, nullptr);
  TraceOptions t;
  t.photons_per_light = 60000;  // rooms of more than kMapChunkNodes impacts
  TraceSummary ts;
  ASSERT_OK(TraceBuilding(*db, t, &ts));
  MapBuildSummary ms;
  ASSERT_OK(BuildPhotonMaps(*db, MapBuildOptions(), &ms));
  uint32_t chunks = 0;
  {
    ReadTransaction rt;
    ASSERT_OK(db->env().BeginRead(&rt));
    PhotonMapView view;
    PhotonMapMemory memory;
    ASSERT_OK(ReadPhotonMap(rt, db->tables(), 0, &memory, &view));
    chunks = view.header.chunks;
  }
  ASSERT_GE(chunks, 2u) << "room 0's map is not chunked";
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(r.problems.empty()) << Lines(r);

  const Table& maps = db->tables().maps;
  const std::string first = RawValue(*db, maps, MapChunkKey(0, false, 0));
  PutRaw(*db, maps, MapChunkKey(1, true, 5), first);  // a chunk of no map
  ASSERT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return txn.Delete(maps, MapChunkKey(0, false, 1)); }));
  r = Verify(*db);
  EXPECT_TRUE(HasProblem(r, "maps", "maps key 00000000",
                         "chunk 1 of " + std::to_string(chunks) + " is missing"))
      << Lines(r);
  EXPECT_TRUE(
      HasProblem(r, "maps", Transaction::Where(maps, MapChunkKey(1, true, 5)), "a chunk of no map"))
      << Lines(r);
}

TEST(Verify, ImpactOutsideItsRoomIsReported) {
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"), /*maps=*/false, ImpactBlockCoding());
  std::vector<PhotonImpact> block = FirstImpactBlock(*db, 1);
  block[0].position[0] = 100;  // the rooms are 4 m wide
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) {
    return WriteImpactBlock(txn, db->tables(), 1, 0, block.data(), block.size());
  }));
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(
      HasProblem(r, "impacts", "impacts key 00000001.00000000.00000000", "outside room 1's bounds"))
      << Lines(r);
}

TEST(Verify, Room16BlockWhoseFrameLiesOutsideItsRoomIsReported) {
  // room16 clamps every impact into its frame, so only a wrong frame can put one outside: a
  // block written in a frame moved 100 m along x, its checksum valid.
  TempDir tmp;
  auto db = MakeTracedTwoRooms(tmp.Sub("db"), /*maps=*/false);
  std::vector<PhotonImpact> block = FirstImpactBlock(*db, 1);
  ASSERT_FALSE(block.empty());
  for (PhotonImpact& p : block) p.position[0] += 100;
  Bounds3f moved;
  for (const PhotonImpact& p : block) moved.Extend({p.position[0], p.position[1], p.position[2]});
  const PhotonFrame frame = RoomImpactFrame(moved);
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) {
    return WriteImpactBlock(txn, db->tables(), 1, 0, block.data(), block.size(),
                            {ImpactLayout::kRoom16, Codec::kRaw}, &frame);
  }));
  VerifyReport r = Verify(*db);
  EXPECT_TRUE(
      HasProblem(r, "impacts", "impacts key 00000001.00000000.00000000", "outside room 1's bounds"))
      << Lines(r);
}

// --- Random byte flips in the database file, through the command ---------------------------------

// Byte ranges of data.mdb that hold our values (found by searching the file for each value's
// bytes), as opposed to LMDB's own page structure. Values on overflow pages are contiguous in the
// file; small ones inside leaf pages too (a node's data follows its key).
std::vector<std::pair<size_t, size_t>> ValueRanges(BuildingDb& db, const std::string& file) {
  std::vector<std::pair<size_t, size_t>> ranges;
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  const BuildingTables& t = db.tables();
  for (const Table* table :
       {&t.meta, &t.rooms, &t.pending, &t.impacts, &t.maps, &t.lightvis, &t.stats, &t.run}) {
    EXPECT_OK(rt.ForEachWithPrefix(*table, ByteView(), [&](ByteView, MappedBytes v, bool*) {
      const std::string bytes = v.bytes().ToString();
      // LMDB copies pages on write, so a stale copy of a value can sit in a free page: only
      // values found exactly once are located for sure.
      const size_t at = file.find(bytes);
      if (at != std::string::npos && file.find(bytes, at + 1) == std::string::npos) {
        ranges.emplace_back(at, bytes.size());
      }
      return Status::OK();
    }));
  }
  return ranges;
}

// Each of verify, stats and trace on a damaged copy: success or a one-line error, never a crash.
void ExpectNoCrash(const std::string& db_dir, const std::string& work, const std::string& what) {
  for (const std::string& args : {"verify " + db_dir, "stats " + db_dir,
                                  "trace --photons-per-light " + std::to_string(kPhotonsPerLight) +
                                      " --sync none " + db_dir}) {
    CommandResult r = RunCellar(work, args);
    ASSERT_FALSE(r.signaled) << "cellar " << args << " crashed after " << what << ": " << r.err;
    // verify lists problems on stdout and exits 1; a command that fails prints one line.
    if (r.exit_code != 0 && !r.err.empty()) {
      ASSERT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1)
          << "cellar " << args << " after " << what << ":\n"
          << r.err;
      // Every failure line names its command: "cellar trace: ...".
      const std::string prefix = "cellar " + args.substr(0, args.find(' ')) + ": ";
      ASSERT_EQ(r.err.rfind(prefix, 0), 0u) << r.err;
    }
  }
}

TEST(Verify, RandomByteFlipsInValuesGiveErrorsNotCrashes) {
  TempDir tmp;
  std::string original;
  std::vector<std::pair<size_t, size_t>> ranges;
  {
    auto db = MakeTracedTwoRooms(tmp.Sub("db"));
    ASSERT_OK(db->env().Sync());
    original = ReadFileBytes(tmp.Sub("db") + "/data.mdb");
    ranges = ValueRanges(*db, original);
  }
  ASSERT_GE(ranges.size(), 5u);
  // The clean copy passes.
  CommandResult clean = RunCellar(tmp.path(), "verify " + tmp.Sub("db"));
  ASSERT_EQ(clean.exit_code, 0) << clean.err;

  std::mt19937_64 rng(20051);
  const int trials = 60;
  int reported = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const std::string dir = tmp.Sub("flip");
    std::filesystem::remove_all(dir);
    std::filesystem::create_directory(dir);
    std::string bytes = original;
    const int flips = 1 + int(rng() % 3);
    std::string what = "flips at";
    for (int f = 0; f < flips; ++f) {
      const auto& [at, size] = ranges[rng() % ranges.size()];
      const size_t pos = at + rng() % size;
      bytes[pos] = char(uint8_t(bytes[pos]) ^ uint8_t(1u << (rng() % 8)));
      what.append(" ").append(std::to_string(pos));
    }
    std::ofstream(dir + "/data.mdb", std::ios::binary) << bytes;
    CommandResult v = RunCellar(tmp.path(), "verify " + dir);
    reported += v.exit_code != 0;
    ASSERT_NO_FATAL_FAILURE(ExpectNoCrash(dir, tmp.path(), what));
  }
  // A flip in a value is always caught (the checksum covers every byte).
  EXPECT_EQ(reported, trials);
}

// Flips anywhere in the file, LMDB's own pages included (branch and leaf page headers, node
// offsets, the meta pages): LMDB itself detects some (MDB_CORRUPTED, MDB_PAGE_NOTFOUND, an invalid
// meta page), others land in free pages or in our values. None may crash the command. (1650 such
// trials run by hand while writing this test found no crash inside liblmdb either.)
TEST(Verify, RandomByteFlipsAnywhereInTheFileGiveErrorsNotCrashes) {
  TempDir tmp;
  std::string original;
  {
    auto db = MakeTracedTwoRooms(tmp.Sub("db"));
    ASSERT_OK(db->env().Sync());
    original = ReadFileBytes(tmp.Sub("db") + "/data.mdb");
  }
  std::mt19937_64 rng(2005);
  for (int trial = 0; trial < 40; ++trial) {
    const std::string dir = tmp.Sub("flip");
    std::filesystem::remove_all(dir);
    std::filesystem::create_directory(dir);
    std::string bytes = original;
    std::string what = "flips at";
    for (int f = 1 + int(rng() % 3); f > 0; --f) {
      const size_t pos = rng() % bytes.size();
      bytes[pos] = char(uint8_t(bytes[pos]) ^ uint8_t(1u << (rng() % 8)));
      what.append(" ").append(std::to_string(pos));
    }
    std::ofstream(dir + "/data.mdb", std::ios::binary) << bytes;
    ASSERT_NO_FATAL_FAILURE(ExpectNoCrash(dir, tmp.path(), what));
  }
}

}  // namespace
}  // namespace cellar
