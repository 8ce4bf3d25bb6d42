// BuildingDb: a building database (one LMDB environment) and typed access to its tables.
//
// Every function here returns a Status; "not found" comes back as IsNotFound() with a message that
// names the missing thing ("room 41 does not exist"). Reads that return views (photon maps, blocks)
// follow the transaction lifetime rule of engine/bytes.h.
//
// Thread safety: as Environment.
#pragma once

#include <cstdint>
#include <cstring>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/env.h"
#include "engine/mutex.h"
#include "schema/impact_layouts.h"
#include "schema/meta_records.h"
#include "schema/pending_records.h"
#include "schema/photon_map_record.h"
#include "schema/photon_packing.h"
#include "schema/room.h"
#include "schema/room_grid_record.h"
#include "schema/room_stats.h"
#include "schema/trace_records.h"

namespace cellar {

struct BuildingTables {
  Table meta, rooms, grids, pending, impacts, maps, rays, lightvis, stats, run;
};

struct BuildingOpenOptions {
  bool read_only = false;
  SyncMode sync = SyncMode::kFull;
  uint64_t max_map_bytes = uint64_t(1) << 40;
  uint64_t initial_map_bytes = uint64_t(64) << 20;
  bool write_map = false;     // EnvOptions::write_map
  bool no_readahead = false;  // EnvOptions::no_readahead
};

class BuildingDb {
 public:
  // Opens an existing building database and reads its meta. Refuses a directory that is not a
  // Cellar database and a database of a newer format version, without writing anything.
  static Status Open(const std::string& dir, const BuildingOpenOptions& options,
                     std::unique_ptr<BuildingDb>* db);

  // Creates a new, empty building database in `dir` (created if missing). Refuses a directory
  // that already holds a database.
  static Status Create(const std::string& dir, const BuildingOpenOptions& options,
                       std::unique_ptr<BuildingDb>* db);

  Environment& env() { return *env_; }
  const BuildingTables& tables() const { return tables_; }
  // The meta read at Open (empty for a database just created).
  const BuildingMeta& meta() const { return meta_; }
  const std::string& path() const { return env_->path(); }

 private:
  static Status OpenEnv(const std::string& dir, const BuildingOpenOptions& options, bool create,
                        std::unique_ptr<BuildingDb>* db);
  std::unique_ptr<Environment> env_;
  BuildingTables tables_;
  BuildingMeta meta_;
};

// --- Whole records -----------------------------------------------------------------------------

Status ReadBuildingMeta(const Transaction& txn, const BuildingTables& t, BuildingMeta* meta);
Status WriteBuildingMeta(WriteTransaction& txn, const BuildingTables& t, const BuildingMeta& meta);

// The room records a process has decoded and found valid, by room id and record checksum. A
// reader that loads rooms again and again (a trace loads most rooms two or three times, most of
// them for a visit of a few photons) passes one to the room decoders below, which then run
// Room::Validate once per record instead of at every load: the check reads every triangle, a large
// share of a room's decode (bench_tracer BM_DecodeRoom measures it). Sound because the decoders
// verify every record's checksum against its bytes first: a record whose room and checksum are
// listed has the bytes of a record that passed. Only a record that passed is listed.
//
// With each record that passed it keeps the room's fingerprint (FingerprintOf: a hash of its
// geometry and its bounds, a pass over every vertex and triangle), which is what a grid is checked
// against: a room's first grid read usually comes long after its first decode (a tail visit of a
// few photons, after the room's emitting visit built a BVH), when the decoded arrays are no longer
// in any cache. It also lists the grid records found to match their room record (accel's
// CheckGridMatchesRoom), by room and the two records' checksums, so that a grid read again with
// the same room is not checked again. Sound for the same reason. Thread-safe.
//
// One entry per room id, in a table that grows to the largest id seen: Reserve(room_count) at
// the start of a long run makes it one allocation, not one per room added during the run (small
// blocks allocated among a trace's large ones pin the heap's free space). An id more than twice
// the table's size and 4,096 past its end is not listed, so a record with a wild id costs its
// checks again, never a table of billions of entries.
class ValidatedRooms {
 public:
  void Reserve(uint32_t room_count);
  bool Contains(uint32_t room, uint64_t checksum) const;
  // `fingerprint` is FingerprintOf the room decoded from the record.
  void Add(uint32_t room, uint64_t checksum, const RoomFingerprint& fingerprint);
  // The fingerprint added with the record `checksum` of `room`; false if it is not listed.
  bool Fingerprint(uint32_t room, uint64_t checksum, RoomFingerprint* out) const;
  bool ContainsGrid(uint32_t room, uint64_t room_checksum, uint64_t grid_checksum) const;
  void AddGrid(uint32_t room, uint64_t room_checksum, uint64_t grid_checksum);

 private:
  struct Entry {
    bool room_valid = false, grid_matched = false;
    uint64_t room_checksum = 0;                          // of the record that passed
    RoomFingerprint fingerprint;                         // of the room that record holds
    uint64_t grid_room_checksum = 0, grid_checksum = 0;  // the pair of records that matched
  };
  Entry* At(uint32_t room) CELLAR_REQUIRES(mu_);  // null for an id far past the table
  // The entry of a room whose record `checksum` passed, else null.
  const Entry* Listed(uint32_t room, uint64_t checksum) const CELLAR_REQUIRES(mu_);
  mutable Mutex mu_;
  std::vector<Entry> rooms_ CELLAR_GUARDED_BY(mu_);
};

// NotFound: "room N does not exist". `validated` (optional) as above; `checksum` (optional)
// receives the record's checksum, which identifies its bytes (ValidatedRooms::AddGrid).
Status ReadRoom(const Transaction& txn, const BuildingTables& t, uint32_t room, Room* out,
                ValidatedRooms* validated = nullptr, uint64_t* checksum = nullptr);

// A room's record as stored (framed, LZ4-compressed), copied out of the map. Decoding it needs no
// transaction, so the expensive half of ReadRoom (checksum, LZ4, validation) can run on another
// thread after the transaction has closed. ReadStoredRoom then DecodeStoredRoom is ReadRoom.
struct StoredRoom {
  uint32_t id = 0;
  std::string where;  // names the record in errors
  std::vector<uint8_t> framed;
};
// NotFound: "room N does not exist".
Status ReadStoredRoom(const Transaction& txn, const BuildingTables& t, uint32_t room,
                      StoredRoom* out);
Status DecodeStoredRoom(const StoredRoom& stored, Room* out, ValidatedRooms* validated = nullptr,
                        uint64_t* checksum = nullptr);
// A room's or a grid's record as stored (`framed`: a value of `rooms` or `grids`, which may be a
// view into the map: REQUIRES it stays valid during the call), decoded and checked; errors name
// `where`. What ReadRoom and ReadRoomGrid do after their Get, for callers that read the values
// through one transaction and decode them on other threads.
// `validated` and `checksum` (optional) as for ReadRoom.
Status DecodeRoomRecord(ByteView framed, const std::string& where, Room* out,
                        ValidatedRooms* validated = nullptr, uint64_t* checksum = nullptr);
Status DecodeRoomGridRecord(ByteView framed, const std::string& where, RoomGrid* out,
                            uint64_t* checksum = nullptr);
// A room's two records, framed and ready to be stored: the room (LZ4) and its facts (raw).
// FrameRoom does not need a transaction, so generators frame rooms on any thread.
struct FramedRoom {
  uint32_t id = 0;
  std::string room_record;
  std::string facts_record;
  uint64_t raw_bytes = 0, stored_bytes = 0;  // the room's payload before and after LZ4
};
void FrameRoom(const Room& room, FramedRoom* out);
// Stores both records of a framed room (the only way rooms are written, so a room's facts are
// always those of its record).
Status PutFramedRoom(WriteTransaction& txn, const BuildingTables& t, const FramedRoom& framed);
// FrameRoom then PutFramedRoom. *raw_bytes and *stored_bytes (when not null) receive the room's
// payload size before and after LZ4.
Status WriteRoom(WriteTransaction& txn, const BuildingTables& t, const Room& room,
                 uint64_t* raw_bytes = nullptr, uint64_t* stored_bytes = nullptr);
// NotFound when the room has no facts record: a database generated before they were written
// (its readers fall back to ReadRoom and FactsOfRoom).
Status ReadRoomFacts(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     RoomFacts* out);

// Absent statistics read as all zeros (a room never visited), not as an error.
Status ReadRoomStats(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     RoomStats* out);
Status WriteRoomStats(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                      const RoomStats& stats);

// Absent visibility reads as an empty list.
Status ReadLightVisibility(const Transaction& txn, const BuildingTables& t, uint32_t room,
                           std::vector<VisibleLight>* out);
Status WriteLightVisibility(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                            const std::vector<VisibleLight>& lights);

// NotFound when the trace traces no light rays (LightRayProgress).
Status ReadLightRayProgress(const Transaction& txn, const BuildingTables& t, LightRayProgress* out);
Status WriteLightRayProgress(WriteTransaction& txn, const BuildingTables& t,
                             const LightRayProgress& p);

// NotFound when no trace has been configured.
Status ReadTraceConfig(const Transaction& txn, const BuildingTables& t, TraceConfig* out);
Status WriteTraceConfig(WriteTransaction& txn, const BuildingTables& t, const TraceConfig& c);

// Absent progress reads as an empty list (nothing emitted).
Status ReadEmissionProgress(const Transaction& txn, const BuildingTables& t, uint32_t room,
                            EmissionProgress* out);
Status WriteEmissionProgress(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                             const EmissionProgress& e);

// NotFound: "no view named NAME".
Status ReadView(const Transaction& txn, const BuildingTables& t, const std::string& name, View* v);
Status WriteView(WriteTransaction& txn, const BuildingTables& t, const View& v);
// Names of every stored view, in key order.
Status ListViews(const Transaction& txn, const BuildingTables& t, std::vector<std::string>* names);

// NotFound: "room N has no grid". Checks the grid's own consistency only (DecodeRoomGrid).
Status ReadRoomGrid(const Transaction& txn, const BuildingTables& t, uint32_t room, RoomGrid* out);
// *stored_bytes (when not null) receives the framed record's size in the table.
Status WriteRoomGrid(WriteTransaction& txn, const BuildingTables& t, const RoomGrid& grid,
                     uint64_t* stored_bytes = nullptr);

// --- Blocks of plain structs: pending, impacts, rays -------------------------------------------

// Stores `count` items as one raw record under (room, seq).
Status WritePendingBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                         uint64_t seq, const PendingPhoton* items, size_t count);
// Impact blocks are written in `coding`'s layout and codec (schema/impact_layouts.h) and read back
// with DecodeImpactBlock, never DecodeBlock. `room_frame`: the room's RoomImpactFrame, which
// room16 requires and the other layouts ignore.
Status WriteImpactBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room, uint64_t seq,
                        const PhotonImpact* items, size_t count,
                        const ImpactBlockCoding& coding = ImpactBlockCoding(),
                        const PhotonFrame* room_frame = nullptr);
Status WriteRayBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room, uint64_t seq,
                     const QueuedRay* items, size_t count);

// A block's items are viewed in place in the map, except when its value is misaligned for them
// (small values live inline in LMDB pages, which only guarantees 2-byte alignment): those blocks
// are copied here. The deque keeps every copy at a stable address, so a view into it stays valid
// while the deque lives (and the transaction, for the views into the map).
template <typename T>
using MisalignedBlocks = std::deque<std::vector<T>>;

// Visit `room`'s pending (ray) blocks in sequence order, each checked and given as a view; fn sets
// *stop to end the visit after the block it was given. Corruption names the record.
Status ForEachPendingBlock(
    const Transaction& txn, const BuildingTables& t, uint32_t room,
    MisalignedBlocks<PendingPhoton>* copies,
    const std::function<Status(uint64_t seq, MappedArray<PendingPhoton> block, bool* stop)>& fn);
Status ForEachRayBlock(
    const Transaction& txn, const BuildingTables& t, uint32_t room,
    MisalignedBlocks<QueuedRay>* copies,
    const std::function<Status(uint64_t seq, MappedArray<QueuedRay> block, bool* stop)>& fn);
// Impact blocks come in several layouts (schema/impact_layouts.h): fn gets each block's stored
// value, for DecodeImpactBlock or PeekImpactBlockCount; `where` names the record in errors.
Status ForEachImpactBlock(
    const Transaction& txn, const BuildingTables& t, uint32_t room,
    const std::function<Status(uint64_t seq, ByteView value, const std::string& where)>& fn);

// Delete one block (NotFound when it is not there).
Status DeletePendingBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                          uint64_t seq);
Status DeleteRayBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room, uint64_t seq);

// The sequence number after the last block of `room` in `table` (0 when it has none).
Status NextBlockSequence(const Transaction& txn, const Table& table, uint32_t room, uint64_t* next);

// --- Records read in place ----------------------------------------------------------------------

// `room`'s room record (`rooms`) or grid record (`grids`) as stored, a view into the map valid
// while `txn` lives, for DecodeRoomRecord / DecodeRoomGridRecord on another thread or later; *where
// names the record. NotFound (plain) when the room has no such record.
Status GetRoomRecord(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     MappedBytes* record, std::string* where);
Status GetRoomGridRecord(const Transaction& txn, const BuildingTables& t, uint32_t room,
                         MappedBytes* record, std::string* where);

// The ids of the rooms stored in `rooms`, ascending. Corruption names a key that is no room's.
Status ListRooms(const Transaction& txn, const BuildingTables& t, std::vector<uint32_t>* ids);

// --- Photon maps ---------------------------------------------------------------------------------

// A room's photon map in place in the memory map: its nodes are read without copying. Valid while
// the transaction that produced it lives (see engine/bytes.h) and its PhotonMapMemory.
struct PhotonMapView {
  PhotonMapHeader header;
  MappedArray<PhotonNode> nodes;
  bool consumed() const { return (header.flags & kMapConsumedImpacts) != 0; }
};

// What a PhotonMapView's nodes may rest on besides the map record: the address space through
// which a chunked map's chunk records are seen as one array (PageAlias, no copy), or a copy of
// nodes that cannot be read in place (a misaligned record; chunks the system would not alias).
// It must outlive every use of the view's nodes. Each read replaces what it held. Move-only.
struct PhotonMapMemory {
  std::vector<PhotonNode> copy;
  PageAlias alias;
};

// Writes `room`'s map (header.chunks is set by the writer: nodes in the record, or in chunk
// records past kMapChunkNodes), replacing the one it had and its chunks.
Status WritePhotonMap(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                      const PhotonMapHeader& header, const PhotonNode* nodes);
// NotFound when the room has no map. A map whose frame is not finite, with unknown flags, or whose
// chunks are missing or do not fit its header is Corruption naming its key; a map of version 1
// (24-byte nodes) is VersionMismatch.
Status ReadPhotonMap(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     PhotonMapMemory* memory, PhotonMapView* view);

// A room's caustic photon map (its impacts flagged kImpactCausticFlag), a photon map record under
// CausticMapKey(room) in the maps table. Only rooms with caustic photons have one: NotFound
// otherwise.
Status WriteCausticMap(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                       const PhotonMapHeader& header, const PhotonNode* nodes);
Status ReadCausticMap(const Transaction& txn, const BuildingTables& t, uint32_t room,
                      PhotonMapMemory* memory, PhotonMapView* view);

// A photon map reserved in a write transaction, for a writer that builds the map in place
// (render/map_builder.cc): `nodes` is the contiguous space of its `count` nodes. Fill them, then
// FinishPhotonMap; nothing else may be written in the transaction meanwhile. Where the space is:
// - an unchunked map: inside the record's value (WriteTransaction::ReserveRawRecord);
// - a chunked map in a transaction that writes the file's pages (WritesFilePages): the chunk
//   records' values, reserved together and aliased end to end (LMDB never moves such pages
//   before the commit);
// - otherwise (or if aliasing fails): `staging`, memory of its own, which FinishPhotonMap copies
//   into the chunk records; the caller bounds it (`cellar maps` switches to write_map past
//   kWriteMapRecordBytes, render/map_builder.h).
struct ReservedPhotonMap {
  PhotonNode* nodes = nullptr;
  uint64_t count = 0;
  uint32_t room = 0;
  bool caustic = false;
  ReservedRecord record;               // unchunked
  std::vector<ReservedRecord> chunks;  // chunked, aliased
  PageAlias alias;
  std::vector<PhotonNode, UninitializedAllocator<PhotonNode>> staging;
};
// Reserves `room`'s global map (caustic false) or caustic map (true) of `count` nodes, replacing
// the one it had. InvalidArgument when `count` passes what a map may hold (2^32 - 1 nodes).
Status ReservePhotonMap(WriteTransaction& txn, const BuildingTables& t, uint32_t room, bool caustic,
                        uint64_t count, ReservedPhotonMap* map);
// Writes `header` (header.count must be map.count, else InvalidArgument) and frames the records
// (their checksums cover the nodes as they now are): the same bytes as WritePhotonMap /
// WriteCausticMap of that header and those nodes. Releases the reservation's memory.
Status FinishPhotonMap(WriteTransaction& txn, const BuildingTables& t, ReservedPhotonMap* map,
                       const PhotonMapHeader& header);

// Removes `room`'s photon maps (global and caustic), if it has any. Maps that consumed the room's
// impacts (kMapConsumedImpacts) hold its only copy of its photons: for them it deletes nothing
// and returns InvalidArgument naming the room (a trace that would add photons to such a room
// must start over, `cellar trace --restart`).
Status DeletePhotonMaps(WriteTransaction& txn, const BuildingTables& t, uint32_t room);
// Deletes `room`'s caustic map only (OK when it has none).
Status DeleteCausticMap(WriteTransaction& txn, const BuildingTables& t, uint32_t room);
// What a photon map record of `photons` nodes takes in the table: header, map header, nodes.
uint64_t PhotonMapRecordBytes(uint64_t photons);

// Deletes every impact block of `room` (what `cellar maps` does in the transaction that writes
// the maps built from them); *photons receives the impacts they held (their headers).
Status DeleteRoomImpacts(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                         uint64_t* photons);

// --- Stages
// ---------------------------------------------------------------------------------------
//
// A derived record is read only when the stage it derives from is finished and it matches what
// that stage stored: photon maps and light visibility come from a finished trace, a room's maps
// hold exactly the photons of its impact blocks (docs/architecture.md, "Stages").

// Where the trace stands, from durable state only: the trace config, every room's work
// (ScanRoomWork, schema/room_work.h: emission progress, the pending blocks' headers) and the
// light rays' progress.
struct TraceState {
  bool configured = false;  // a trace was started (its config is stored)
  uint32_t photons_per_light = 0;
  uint64_t unemitted_paths = 0;  // photons the lights have still to emit
  uint64_t pending_photons = 0;  // photons waiting at portals, in pending blocks
  uint32_t rooms_with_work = 0;  // rooms with either
  // Rooms whose lights' visibility rays are still to trace (LightRayProgress; 0 without one).
  uint32_t light_ray_rooms = 0;
  bool finished() const {
    return configured && unemitted_paths == 0 && pending_photons == 0 && light_ray_rooms == 0;
  }
  // What is left, for messages: "1,200 photons not yet emitted, 345 waiting at portals, in 4
  // rooms".
  std::string Remaining() const;
};
Status ReadTraceState(const Transaction& txn, const BuildingTables& t, uint32_t room_count,
                      TraceState* out);

// NotReady unless the trace of the database at `path` is finished, naming what is left and the
// command that finishes it; `stage` is the command that needs it ("cellar maps").
Status RequireFinishedTrace(const TraceState& state, const std::string& path,
                            const std::string& stage);

// One impact block of a room as a transaction sees it: its stored value, a view valid while the
// transaction lives and until its next write (which may move the value), and its record's name.
struct ImpactBlockRef {
  ByteView value;
  std::string where;
};

// `room`'s impact blocks in sequence order. Their pages are not read.
Status ListImpactBlocks(const Transaction& txn, const BuildingTables& t, uint32_t room,
                        std::vector<ImpactBlockRef>* blocks);

// The impacts in `blocks`, from their headers alone. The headers' pages are asked for together
// before the first is read (Transaction::WillNeed): their reads are queued at once, and no fault
// reads a readahead window around a header.
Status CountImpactsInBlocks(const Transaction& txn, const std::vector<ImpactBlockRef>& blocks,
                            uint64_t* count);

// Photons in `room`'s impact blocks: ListImpactBlocks, then CountImpactsInBlocks.
Status CountRoomImpacts(const Transaction& txn, const BuildingTables& t, uint32_t room,
                        uint64_t* count);

// Photons in `room`'s photon maps, global and caustic (0 and *has_map false when it has none);
// *consumed (when not null) says whether they consumed the room's impact blocks.
Status CountMapPhotons(const Transaction& txn, const BuildingTables& t, uint32_t room,
                       uint64_t* photons, bool* has_map, bool* consumed = nullptr);

// Whether `room`'s maps are current: built from exactly its stored impacts, i.e. a consumed map
// with no impact block left, or a copy holding as many photons as the room's blocks.
bool MapsMatchImpacts(bool has_map, bool consumed, uint64_t in_maps, uint64_t impacts);

// Whether `room`'s maps were built from exactly its stored impacts (MapsMatchImpacts): OK when
// they were (or when the room has neither), NotReady naming the room and `path` otherwise: a map
// built from other impacts (an interrupted trace, since resumed), or impacts without a map (`cellar
// maps` not run, or interrupted). With allow_missing, a room with impacts and no map is OK (a
// preview).
Status CheckRoomMaps(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     const std::string& path, bool allow_missing);

}  // namespace cellar
