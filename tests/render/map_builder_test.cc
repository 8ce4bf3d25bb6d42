// Tests of the `cellar maps` job on real building databases in temporary directories.
#include "render/map_builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "render/photon_map.h"
#include "schema/building_db.h"
#include "schema/keys.h"
#include "schema/record_format.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

std::vector<PhotonImpact> RandomImpacts(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 5.0f);
  std::vector<PhotonImpact> out(n);
  for (PhotonImpact& p : out) {
    p.position[0] = u(rng);
    p.position[1] = u(rng);
    p.position[2] = (rng() % 3 == 0) ? 0.0f : u(rng);  // many on the floor, as in a real room
    EncodeRgbe({u(rng), u(rng), u(rng)}, p.power);
    p.theta = uint8_t(rng());
    p.phi = uint8_t(rng());
    p.kd_axis = kKdLeaf;
    p.bounce = uint8_t(rng() % 4);
    EncodeOctahedral({0, 0, 1}, p.normal);
  }
  return out;
}

// Node bytes with the kd bits cleared, sorted: the multiset a map must hold.
std::vector<std::string> Multiset(const PhotonNode* p, size_t n) {
  std::vector<std::string> out;
  for (size_t i = 0; i < n; ++i) {
    PhotonNode c = p[i];
    c.set_kd_axis(0);
    out.emplace_back(reinterpret_cast<const char*>(&c), sizeof(c));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// A database with `room_count` rooms in its meta and, for each room, the impact blocks given.
class MapBuilder : public ::testing::Test {
 protected:
  void SetUp() override {
    BuildingOpenOptions options;
    options.sync = SyncMode::kNone;
    ASSERT_OK(BuildingDb::Create(dir_.Sub("db"), options, &db_));
  }

  void WriteBuilding(const std::vector<std::vector<std::vector<PhotonImpact>>>& rooms) {
    impacts_.assign(rooms.size(), {});
    blocks_ = rooms;
    ASSERT_OK(db_->env().Update([&](WriteTransaction& txn) -> Status {
      BuildingMeta meta;
      meta.room_count = uint32_t(rooms.size());
      CELLAR_RETURN_IF_ERROR(WriteBuildingMeta(txn, db_->tables(), meta));
      // The impacts below stand for a finished trace's (no emission progress, no pending block).
      CELLAR_RETURN_IF_ERROR(WriteTraceConfig(txn, db_->tables(), TraceConfig()));
      for (uint32_t room = 0; room < rooms.size(); ++room) {
        for (uint64_t seq = 0; seq < rooms[room].size(); ++seq) {
          const std::vector<PhotonImpact>& block = rooms[room][seq];
          CELLAR_RETURN_IF_ERROR(
              WriteImpactBlock(txn, db_->tables(), room, seq, block.data(), block.size()));
        }
      }
      return Status::OK();
    }));
    for (uint32_t room = 0; room < rooms.size(); ++room) {
      for (const auto& block : rooms[room]) {
        impacts_[room].insert(impacts_[room].end(), block.begin(), block.end());
      }
    }
  }

  // The map of `room` as stored, copied out of the read transaction.
  Status ReadMap(uint32_t room, PhotonMapHeader* header, std::vector<PhotonNode>* nodes) {
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db_->env().BeginRead(&txn));
    PhotonMapMemory fallback;
    PhotonMapView view;
    CELLAR_RETURN_IF_ERROR(ReadPhotonMap(txn, db_->tables(), room, &fallback, &view));
    *header = view.header;
    nodes->assign(view.nodes.begin(), view.nodes.end());
    return Status::OK();
  }

  bool HasMap(uint32_t room) {
    PhotonMapHeader header;
    std::vector<PhotonNode> nodes;
    return ReadMap(room, &header, &nodes).ok();
  }

  uint64_t StoredImpacts(uint32_t room) {
    ReadTransaction txn;
    EXPECT_OK(db_->env().BeginRead(&txn));
    uint64_t n = 0;
    EXPECT_OK(CountRoomImpacts(txn, db_->tables(), room, &n));
    return n;
  }

  // What a run killed before `room`'s commit leaves of it: its impact blocks and no map.
  void UndoRoom(uint32_t room) {
    ASSERT_OK(db_->env().Update([&](WriteTransaction& txn) -> Status {
      CELLAR_RETURN_IF_ERROR(txn.Delete(db_->tables().maps, RoomKey(room)));
      for (uint64_t seq = 0; seq < blocks_[room].size(); ++seq) {
        const std::vector<PhotonImpact>& block = blocks_[room][seq];
        CELLAR_RETURN_IF_ERROR(
            WriteImpactBlock(txn, db_->tables(), room, seq, block.data(), block.size()));
      }
      return Status::OK();
    }));
  }

  // UndoRoom, for rooms that may have a caustic map and no impacts.
  void UndoRoomAndCaustic(uint32_t room) {
    ASSERT_OK(db_->env().Update([&](WriteTransaction& txn) -> Status {
      for (const std::string& key : {RoomKey(room), CausticMapKey(room)}) {
        Status s = txn.Delete(db_->tables().maps, key);
        if (!s.ok() && !s.IsNotFound()) return s;
      }
      for (uint64_t seq = 0; seq < blocks_[room].size(); ++seq) {
        const std::vector<PhotonImpact>& block = blocks_[room][seq];
        CELLAR_RETURN_IF_ERROR(
            WriteImpactBlock(txn, db_->tables(), room, seq, block.data(), block.size()));
      }
      return Status::OK();
    }));
  }

  // Every room's map holds exactly its impacts (each encoded in the frame over their bounds), as
  // the kd-tree BuildLeftBalancedKdTree makes, and consumed them: the room has no impact block.
  void ExpectMapsMatchImpacts() {
    for (uint32_t room = 0; room < impacts_.size(); ++room) {
      SCOPED_TRACE("room " + std::to_string(room));
      PhotonMapHeader header;
      std::vector<PhotonNode> nodes;
      if (impacts_[room].empty()) {  // a room without impacts gets no map
        EXPECT_TRUE(ReadMap(room, &header, &nodes).IsNotFound());
        continue;
      }
      ASSERT_OK(ReadMap(room, &header, &nodes));
      ASSERT_EQ(header.count, impacts_[room].size());
      EXPECT_EQ(header.flags, kMapConsumedImpacts);
      EXPECT_EQ(StoredImpacts(room), 0u);
      float lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        lo[a] = hi[a] = impacts_[room][0].position[a];
        for (const PhotonImpact& p : impacts_[room]) {
          lo[a] = std::min(lo[a], p.position[a]);
          hi[a] = std::max(hi[a], p.position[a]);
        }
      }
      const PhotonFrame frame = FrameOverBounds(lo, hi);
      EXPECT_EQ(std::memcmp(&header.frame, &frame, sizeof frame), 0);
      std::vector<PhotonNode> encoded;
      for (const PhotonImpact& p : impacts_[room]) encoded.push_back(EncodeNode(frame, p));
      EXPECT_EQ(Multiset(nodes.data(), nodes.size()), Multiset(encoded.data(), encoded.size()));
      std::vector<PhotonNode> expect;
      PhotonMapHeader expect_header;
      BuildLeftBalancedKdTree(impacts_[room], &expect, &expect_header);
      expect_header.flags = kMapConsumedImpacts;
      expect_header.chunks = PhotonMapChunks(expect_header.count);
      EXPECT_EQ(std::memcmp(&header, &expect_header, sizeof(header)), 0);
      // An empty room's vectors have no data pointer, and memcmp(nullptr, ...) is undefined even
      // for 0 bytes (UBSan stops there).
      if (!nodes.empty()) {
        EXPECT_EQ(std::memcmp(nodes.data(), expect.data(), nodes.size() * sizeof(PhotonNode)), 0);
      }
    }
  }

  // Replaces the value of impacts key (room, seq) by the same bytes with one of them flipped.
  void TamperImpactBlock(uint32_t room, uint64_t seq, size_t byte) {
    const std::string key = RoomSeqKey(room, seq);
    std::string value;
    {
      ReadTransaction txn;
      ASSERT_OK(db_->env().BeginRead(&txn));
      MappedBytes bytes;
      ASSERT_OK(txn.Get(db_->tables().impacts, key, &bytes));
      value = bytes.bytes().ToString();
    }
    ASSERT_LT(byte, value.size());
    value[byte] = char(value[byte] ^ 0x10);
    ASSERT_OK(db_->env().Update(
        [&](WriteTransaction& txn) { return txn.Put(db_->tables().impacts, key, value); }));
  }

  void FullMapStopsTheJob(const MapBuildOptions& options);

  // Every record of the maps table, key and value, as stored.
  std::vector<std::pair<std::string, std::string>> MapRecords() {
    std::vector<std::pair<std::string, std::string>> out;
    ReadTransaction txn;
    EXPECT_OK(db_->env().BeginRead(&txn));
    EXPECT_OK(txn.ForEachWithPrefix(db_->tables().maps, ByteView(),
                                    [&](ByteView key, MappedBytes value, bool*) -> Status {
                                      out.emplace_back(key.ToString(), value.bytes().ToString());
                                      return Status::OK();
                                    }));
    return out;
  }

  TempDir dir_;
  std::unique_ptr<BuildingDb> db_;
  std::vector<std::vector<PhotonImpact>> impacts_;
  std::vector<std::vector<std::vector<PhotonImpact>>> blocks_;  // per room, in block order
};

TEST_F(MapBuilder, EveryRoomGetsAMapOfItsImpacts) {
  // Blocks of many sizes: tiny ones live inline in LMDB pages (misaligned, copied), large ones
  // on overflow pages (read in place). Room 1 has no impacts at all.
  WriteBuilding({
      {RandomImpacts(7, 1), RandomImpacts(5000, 2), RandomImpacts(1, 3)},
      {},
      {RandomImpacts(60000, 4)},
      {RandomImpacts(1, 5)},
      {RandomImpacts(300, 6), RandomImpacts(300, 7), RandomImpacts(20000, 8), RandomImpacts(2, 9)},
  });
  MapBuildSummary summary;
  ASSERT_OK(BuildPhotonMaps(*db_, MapBuildOptions(), &summary));
  EXPECT_EQ(summary.rooms_built, 4u);  // room 1 has no impacts: no map
  EXPECT_EQ(summary.rooms_without_impacts, 1u);
  EXPECT_EQ(summary.rooms_skipped, 0u);
  EXPECT_EQ(summary.photons, 7u + 5000 + 1 + 60000 + 1 + 300 + 300 + 20000 + 2);
  EXPECT_GT(summary.bytes_written, summary.photons * sizeof(PhotonNode));
  EXPECT_GT(summary.seconds, 0.0);
  ExpectMapsMatchImpacts();
  PhotonMapHeader header;
  std::vector<PhotonNode> nodes;
  EXPECT_TRUE(ReadMap(1, &header, &nodes).IsNotFound());
}

// Rooms built in allocated memory share one transaction until their maps reach the writer's
// budget (64 MiB): forty rooms of 3,000 photons take one commit, however the pipeline's stages
// interleave.
TEST_F(MapBuilder, SmallRoomsShareOneCommit) {
  std::vector<std::vector<std::vector<PhotonImpact>>> rooms;
  for (uint64_t r = 0; r < 40; ++r) rooms.push_back({RandomImpacts(3000, 100 + r)});
  WriteBuilding(rooms);
  MapBuildSummary summary;
  ASSERT_OK(BuildPhotonMaps(*db_, MapBuildOptions(), &summary));
  EXPECT_EQ(summary.rooms_built, 40u);
  EXPECT_EQ(summary.commits, 1u);
  ExpectMapsMatchImpacts();
}

// Rooms built in place (their records reserved in the memory map, the photons decoded into them,
// the tree selected there) store exactly the records of the allocated build, global and caustic
// maps, key for key and byte for byte, whatever the thread count and with or without WRITEMAP.
TEST_F(MapBuilder, InPlaceBuildStoresTheRecordsOfTheAllocatedBuild) {
  std::vector<std::vector<std::vector<PhotonImpact>>> rooms;
  for (uint64_t r = 0; r < 6; ++r) {
    std::vector<std::vector<PhotonImpact>> blocks;
    for (uint64_t b = 0; b <= r % 3; ++b) {
      std::vector<PhotonImpact> block = RandomImpacts(300 + 23000 * r + 977 * b, 10 * r + b);
      if (r % 2 == 1) {  // a third of the photons are caustic in odd rooms
        for (size_t i = 0; i < block.size(); i += 3) block[i].kd_axis |= kImpactCausticFlag;
      }
      if (r == 5) {  // only caustic photons: an empty global map beside the caustic one
        for (PhotonImpact& p : block) p.kd_axis |= kImpactCausticFlag;
      }
      blocks.push_back(block);
    }
    rooms.push_back(blocks);
  }
  {
    // Many photons, few of them caustic: a caustic map too small for the record's alignment.
    std::vector<PhotonImpact> block = RandomImpacts(3000, 77);
    for (size_t i = 0; i < 40; ++i) block[i * 7].kd_axis |= kImpactCausticFlag;
    rooms.push_back({block});
  }
  rooms.push_back({});                        // no impacts
  rooms.push_back({RandomImpacts(100, 99)});  // too few to be built in place
  WriteBuilding(rooms);
  MapBuildOptions allocated;
  allocated.in_place_photons = UINT64_MAX;
  MapBuildSummary summary;
  ASSERT_OK(BuildPhotonMaps(*db_, allocated, &summary));
  const auto expect = MapRecords();
  // 8 rooms with photons (room 5: an empty global map), 4 caustic maps, and the chunk records of
  // the maps of more than kMapChunkNodes photons (each map's header counts its own).
  size_t maps = 0, chunks = 0, chunks_in_headers = 0;
  for (const auto& [key, value] : expect) {
    uint32_t room, index;
    bool caustic;
    if (ParseMapChunkKey(key, &room, &caustic, &index)) {
      ++chunks;
      continue;
    }
    ++maps;
    PhotonMapHeader h;
    ASSERT_GE(value.size(), kRecordHeaderSize + sizeof h);
    std::memcpy(&h, value.data() + kRecordHeaderSize, sizeof h);
    chunks_in_headers += h.chunks;
  }
  ASSERT_EQ(maps, 8u + 4u);
  EXPECT_GT(chunks, 0u) << "no map large enough to be stored in chunks";
  EXPECT_EQ(chunks, chunks_in_headers);

  for (bool write_map : {false, true}) {
    for (int threads : {1, 2}) {
      SCOPED_TRACE("write_map " + std::to_string(write_map) + ", threads " +
                   std::to_string(threads));
      db_.reset();
      ASSERT_OK(BuildingDb::Open(
          dir_.Sub("db"),
          [&] {
            BuildingOpenOptions o;
            o.sync = SyncMode::kNone;
            o.write_map = write_map;
            return o;
          }(),
          &db_));
      for (uint32_t room = 0; room < rooms.size(); ++room) UndoRoomAndCaustic(room);
      MapBuildOptions in_place;
      in_place.in_place_photons = 0;
      in_place.threads = threads;
      ASSERT_OK(BuildPhotonMaps(*db_, in_place, &summary));
      EXPECT_EQ(summary.rooms_built, 8u);
      const auto got = MapRecords();
      ASSERT_EQ(got.size(), expect.size());
      for (size_t i = 0; i < got.size(); ++i) {
        EXPECT_EQ(got[i].first, expect[i].first);
        EXPECT_TRUE(got[i].second == expect[i].second) << "record " << i;
      }
      for (uint32_t room = 0; room < rooms.size(); ++room) EXPECT_EQ(StoredImpacts(room), 0u);
    }
  }
}

TEST_F(MapBuilder, SecondRunSkipsRoomsThatHaveAMap) {
  WriteBuilding({{RandomImpacts(100, 1)}, {RandomImpacts(200, 2)}, {RandomImpacts(300, 3)}});
  MapBuildSummary summary;
  ASSERT_OK(BuildPhotonMaps(*db_, MapBuildOptions(), &summary));
  EXPECT_EQ(summary.rooms_built, 3u);
  ASSERT_OK(BuildPhotonMaps(*db_, MapBuildOptions(), &summary));
  EXPECT_EQ(summary.rooms_built, 0u);
  EXPECT_EQ(summary.rooms_skipped, 3u);
  EXPECT_EQ(summary.photons, 0u);
  EXPECT_EQ(summary.bytes_written, 0u);

  // A run killed after room 0: only the rooms without a map are built.
  UndoRoom(1);
  ASSERT_OK(BuildPhotonMaps(*db_, MapBuildOptions(), &summary));
  EXPECT_EQ(summary.rooms_built, 1u);
  EXPECT_EQ(summary.rooms_skipped, 2u);
  EXPECT_EQ(summary.photons, 200u);
  ExpectMapsMatchImpacts();

  // A rebuild starts from the maps' own photons (the blocks are gone) and gives the same maps.
  MapBuildOptions rebuild;
  rebuild.rebuild = true;
  ASSERT_OK(BuildPhotonMaps(*db_, rebuild, &summary));
  EXPECT_EQ(summary.rooms_built, 3u);
  EXPECT_EQ(summary.rooms_skipped, 0u);
  EXPECT_EQ(summary.photons, 600u);
  ExpectMapsMatchImpacts();
}

TEST_F(MapBuilder, SameMapsOnAnyNumberOfThreads) {
  std::vector<std::vector<std::vector<PhotonImpact>>> rooms;
  for (uint64_t r = 0; r < 6; ++r) rooms.push_back({RandomImpacts(40000 + 10000 * r, r)});
  WriteBuilding(rooms);
  std::vector<std::vector<PhotonNode>> first;
  for (int threads : {1, 2, 0}) {
    MapBuildOptions options;
    options.threads = threads;
    options.rebuild = true;
    ASSERT_OK(BuildPhotonMaps(*db_, options, nullptr));
    for (uint32_t room = 0; room < rooms.size(); ++room) {
      PhotonMapHeader header;
      std::vector<PhotonNode> nodes;
      ASSERT_OK(ReadMap(room, &header, &nodes));
      if (threads == 1) {
        first.push_back(nodes);
      } else {
        ASSERT_EQ(nodes.size(), first[room].size());
        EXPECT_EQ(std::memcmp(nodes.data(), first[room].data(), nodes.size() * sizeof(PhotonNode)),
                  0)
            << "room " << room << " on " << threads << " threads";
      }
    }
  }
  ExpectMapsMatchImpacts();
}

// The maps are committed by a writer thread, several rooms per commit: when the map is full, the
// job stops with NoSpace naming the database and the space the commit needed, the rooms committed
// before keep their maps (whole, in room order: a room without a map has none after it, and
// keeps its impact blocks), and a run with room to spare builds the rest, the same maps as an
// uninterrupted run. The maps consume their rooms' impact blocks, whose pages later commits reuse:
// small rooms fit in a little space past the file, and a room whose map alone (3.2 MB, written in
// one transaction before its blocks are freed) needs more than the limit's 1 MiB stops the job.
TEST_F(MapBuilder, FullMapStopsTheJobAndARunWithRoomFinishesIt) {
  FullMapStopsTheJob(MapBuildOptions());
}

// The same with every room of 256 impacts or more built in place, in the writer's transaction.
TEST_F(MapBuilder, FullMapStopsAnInPlaceBuildAndARunWithRoomFinishesIt) {
  MapBuildOptions in_place;
  in_place.in_place_photons = 0;
  FullMapStopsTheJob(in_place);
}

void MapBuilder::FullMapStopsTheJob(const MapBuildOptions& options) {
  std::vector<std::vector<std::vector<PhotonImpact>>> rooms;
  constexpr uint32_t kBigRoom = 12;
  for (uint64_t r = 0; r < 16; ++r) {
    rooms.push_back({RandomImpacts(r == kBigRoom ? 200000 : 2000, r)});
  }
  WriteBuilding(rooms);
  db_.reset();
  const std::string path = dir_.Sub("db");
  BuildingOpenOptions tight;
  tight.sync = SyncMode::kNone;
  tight.max_map_bytes = std::filesystem::file_size(path + "/data.mdb") + (uint64_t(1) << 20);
  ASSERT_OK(BuildingDb::Open(path, tight, &db_));
  MapBuildSummary summary;
  const Status full = BuildPhotonMaps(*db_, options, &summary);
  ASSERT_TRUE(full.IsNoSpace()) << full.ToString();
  EXPECT_TRUE(full.message().find(" need ") != std::string::npos &&
              full.message().find(" MiB") != std::string::npos)
      << full.message();
  EXPECT_LT(summary.rooms_built, rooms.size());
  uint32_t with_map = 0;
  while (with_map < rooms.size() && HasMap(with_map)) ++with_map;
  for (uint32_t room = with_map; room < rooms.size(); ++room) {
    EXPECT_FALSE(HasMap(room)) << "room " << room << " after the first room without a map";
    EXPECT_EQ(StoredImpacts(room), impacts_[room].size()) << "room " << room;
  }
  EXPECT_EQ(with_map, summary.rooms_built);
  EXPECT_GT(with_map, 0u) << "the limit left no room for any map: the test proves nothing";
  EXPECT_LE(with_map, kBigRoom);

  db_.reset();
  BuildingOpenOptions roomy;
  roomy.sync = SyncMode::kNone;
  ASSERT_OK(BuildingDb::Open(path, roomy, &db_));
  ASSERT_OK(BuildPhotonMaps(*db_, options, &summary));
  EXPECT_EQ(summary.rooms_skipped, with_map);
  EXPECT_EQ(summary.rooms_built, rooms.size() - with_map);
  ExpectMapsMatchImpacts();
}

TEST_F(MapBuilder, CorruptedImpactBlockFailsNamingTheKey) {
  WriteBuilding({{RandomImpacts(1000, 1)},
                 {RandomImpacts(1000, 2)},
                 {RandomImpacts(1000, 3)},
                 {RandomImpacts(1000, 4), RandomImpacts(5000, 5)},
                 {RandomImpacts(1000, 6)}});
  TamperImpactBlock(3, 1, 24 + 1000);  // a byte of the payload
  MapBuildSummary summary;
  const Status s = BuildPhotonMaps(*db_, MapBuildOptions(), &summary);
  ASSERT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_NE(s.message().find("impacts key 00000003.00000000.00000001"), std::string::npos)
      << s.ToString();
  // Rooms before the damaged one are complete; the damaged one and those after it have no map.
  EXPECT_EQ(summary.rooms_built, 3u);
  EXPECT_TRUE(HasMap(0) && HasMap(1) && HasMap(2));
  EXPECT_FALSE(HasMap(3));
  EXPECT_FALSE(HasMap(4));
}

TEST_F(MapBuilder, CorruptedHeaderOfSmallBlockFails) {
  WriteBuilding({{RandomImpacts(3, 1)}});
  TamperImpactBlock(0, 0, 2);  // the record header's version
  const Status s = BuildPhotonMaps(*db_, MapBuildOptions(), nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("impacts key 00000000.00000000.00000000"), std::string::npos)
      << s.ToString();
  EXPECT_FALSE(HasMap(0));
}

TEST_F(MapBuilder, NonFinitePositionIsCorruption) {
  std::vector<PhotonImpact> block = RandomImpacts(10, 1);
  block[4].position[1] = std::numeric_limits<float>::quiet_NaN();
  WriteBuilding({{block}});
  const Status s = BuildPhotonMaps(*db_, MapBuildOptions(), nullptr);
  ASSERT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_NE(s.message().find("impacts key 00000000.00000000.00000000: impact 4"), std::string::npos)
      << s.ToString();
  EXPECT_FALSE(HasMap(0));
}

// Maps of the first layout (version 1: 24-byte nodes; those maps kept their impact blocks) are
// refused by name, with the command that replaces them, and `--rebuild` replaces them.
TEST_F(MapBuilder, VersionOneMapsAreRefusedAndRebuilt) {
  WriteBuilding({{RandomImpacts(500, 1)}, {RandomImpacts(300, 2)}});
  ASSERT_OK(db_->env().Update([&](WriteTransaction& txn) {
    const std::string payload(32 + 500 * 24, '\0');  // what version 1 stored: its size only
    return txn.PutRecord(db_->tables().maps, RoomKey(0), uint16_t(RecordType::kPhotonMap), 1,
                         Codec::kRaw, payload);
  }));
  const Status s = BuildPhotonMaps(*db_, MapBuildOptions(), nullptr);
  EXPECT_EQ(s.code(), StatusCode::kVersionMismatch) << s.ToString();
  EXPECT_NE(s.message().find("--rebuild"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("version 1"), std::string::npos) << s.message();
  EXPECT_EQ(StoredImpacts(0), 500u);
  MapBuildOptions rebuild;
  rebuild.rebuild = true;
  MapBuildSummary summary;
  ASSERT_OK(BuildPhotonMaps(*db_, rebuild, &summary));
  EXPECT_EQ(summary.rooms_built, 2u);
  ExpectMapsMatchImpacts();
}

TEST_F(MapBuilder, MissingMetaIsNotFound) {
  const Status s = BuildPhotonMaps(*db_, MapBuildOptions(), nullptr);
  EXPECT_TRUE(s.IsNotFound()) << s.ToString();
}

}  // namespace
}  // namespace cellar
