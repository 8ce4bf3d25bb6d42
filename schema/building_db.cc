#include "schema/building_db.h"

#include <sys/stat.h>

#include <algorithm>
#include <string>
#include <type_traits>

#include "base/format.h"
#include "schema/block_scan.h"
#include "schema/impact_layouts.h"
#include "schema/keys.h"
#include "schema/room_codec.h"
#include "schema/room_work.h"

namespace cellar {
namespace {

const std::vector<std::string>& TableNames() {
  static const std::vector<std::string> names = {"meta", "rooms", "grids",    "pending", "impacts",
                                                 "maps", "rays",  "lightvis", "stats",   "run"};
  return names;
}

Status PutFormatted(WriteTransaction& txn, const Table& table, ByteView key, const RecordFormat& f,
                    const std::string& payload) {
  return txn.PutRecord(table, key, uint16_t(f.type), f.version, f.codec, payload);
}

template <typename T>
Status WriteBlock(WriteTransaction& txn, const Table& table, const RecordFormat& f, uint32_t room,
                  uint64_t seq, const T* items, size_t count) {
  return txn.PutRecord(table, RoomSeqKey(room, seq), uint16_t(f.type), f.version, f.codec,
                       ByteView(items, count * sizeof(T)));
}

// Checks a framed record (`framed`, named `where`) and hands its payload (and its version, when
// decode takes one) to decode; decode's errors get `where` as context.
template <typename Decode>
Status DecodeFormatted(ByteView framed, const RecordFormat& f, const std::string& where,
                       Decode decode) {
  DecodeScratch scratch;
  ByteView payload;
  uint16_t version = 0;
  CELLAR_RETURN_IF_ERROR(DecodeRecord(framed, f.expect, where, &scratch, &payload, &version));
  Status s;
  if constexpr (std::is_invocable_v<Decode, ByteView, uint16_t>) {
    s = decode(payload, version);
  } else {
    s = decode(payload);
  }
  if (!s.ok()) return s.WithContext(where);
  return s;
}

// Reads a framed record and hands its payload to decode; NotFound passes through.
template <typename Decode>
Status ReadFormatted(const Transaction& txn, const Table& table, const std::string& key,
                     const RecordFormat& f, Decode decode) {
  MappedBytes framed;
  CELLAR_RETURN_IF_ERROR(txn.Get(table, key, &framed));
  return DecodeFormatted(framed.bytes(), f, Transaction::Where(table, key), decode);
}

}  // namespace

Status BuildingDb::OpenEnv(const std::string& dir, const BuildingOpenOptions& options, bool create,
                           std::unique_ptr<BuildingDb>* out) {
  EnvOptions eo;
  eo.create_if_missing = create;
  eo.read_only = options.read_only;
  eo.tables = TableNames();
  eo.sync = options.sync;
  eo.max_map_bytes = options.max_map_bytes;
  eo.initial_map_bytes = options.initial_map_bytes;
  eo.write_map = options.write_map;
  eo.no_readahead = options.no_readahead;
  std::unique_ptr<BuildingDb> db(new BuildingDb());
  CELLAR_RETURN_IF_ERROR(Environment::Open(dir, eo, &db->env_));
  BuildingTables& t = db->tables_;
  Table* slots[] = {&t.meta, &t.impacts, &t.rooms,    &t.grids, &t.pending,
                    &t.maps, &t.rays,    &t.lightvis, &t.stats, &t.run};
  const char* names[] = {"meta", "impacts", "rooms",    "grids", "pending",
                         "maps", "rays",    "lightvis", "stats", "run"};
  for (size_t i = 0; i < std::size(slots); ++i) {
    CELLAR_RETURN_IF_ERROR(db->env_->GetTable(names[i], slots[i]));
  }
  *out = std::move(db);
  return Status::OK();
}

Status BuildingDb::Open(const std::string& dir, const BuildingOpenOptions& options,
                        std::unique_ptr<BuildingDb>* out) {
  // A read-only open must not create anything, and a writable one must not turn a stray
  // directory into a database: both check for the data file first.
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0) return Status::IOError(dir + ": no such database directory");
  if (::stat((dir + "/data.mdb").c_str(), &st) != 0) {
    return Status::IOError(dir + ": not a Cellar database (no data.mdb)");
  }
  // Open read-only first: a database of a newer version or of another program is refused before
  // anything (not even a table) is created in it.
  {
    BuildingOpenOptions ro = options;
    ro.read_only = true;
    std::unique_ptr<BuildingDb> probe;
    Status s = OpenEnv(dir, ro, false, &probe);
    if (!s.ok()) return s;
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(probe->env_->BeginRead(&txn));
    s = ReadBuildingMeta(txn, probe->tables_, &probe->meta_);
    if (s.IsNotFound())
      return Status::Corruption(dir + ": not a Cellar database (no building meta)");
    if (!s.ok()) return s;
    if (probe->meta_.format_version > kBuildingFormatVersion) {
      return Status::VersionMismatch(dir + ": building format version " +
                                     std::to_string(probe->meta_.format_version) +
                                     " is newer than this build reads (" +
                                     std::to_string(kBuildingFormatVersion) + "); upgrade Cellar");
    }
    if (options.read_only) {
      txn.Close();
      *out = std::move(probe);
      return Status::OK();
    }
  }
  std::unique_ptr<BuildingDb> db;
  CELLAR_RETURN_IF_ERROR(OpenEnv(dir, options, false, &db));
  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db->env_->BeginRead(&txn));
  CELLAR_RETURN_IF_ERROR(ReadBuildingMeta(txn, db->tables_, &db->meta_));
  txn.Close();
  *out = std::move(db);
  return Status::OK();
}

Status BuildingDb::Create(const std::string& dir, const BuildingOpenOptions& options,
                          std::unique_ptr<BuildingDb>* out) {
  struct stat st;
  if (::stat((dir + "/data.mdb").c_str(), &st) == 0) {
    return Status::InvalidArgument(dir + ": already holds a database (remove it first)");
  }
  return OpenEnv(dir, options, true, out);
}

Status ReadBuildingMeta(const Transaction& txn, const BuildingTables& t, BuildingMeta* meta) {
  return ReadFormatted(txn, t.meta, kBuildingMetaKey, kBuildingMetaFormat,
                       [&](ByteView p) { return DecodeBuildingMeta(p, meta); });
}

Status WriteBuildingMeta(WriteTransaction& txn, const BuildingTables& t, const BuildingMeta& meta) {
  std::string payload;
  EncodeBuildingMeta(meta, &payload);
  return PutFormatted(txn, t.meta, std::string(kBuildingMetaKey), kBuildingMetaFormat, payload);
}

void ValidatedRooms::Reserve(uint32_t room_count) {
  MutexLock lock(&mu_);
  if (rooms_.size() < room_count) rooms_.resize(room_count);
}

ValidatedRooms::Entry* ValidatedRooms::At(uint32_t room) {
  if (room >= rooms_.size()) {
    // Room ids are dense, but a record's id is whatever its bytes say: an id far past the table
    // is not listed rather than allocated for (the memo only saves work).
    if (size_t(room) >= 2 * rooms_.size() + 4096) return nullptr;
    rooms_.resize(std::max<size_t>(size_t(room) + 1, 2 * rooms_.size()));
  }
  return &rooms_[room];
}

const ValidatedRooms::Entry* ValidatedRooms::Listed(uint32_t room, uint64_t checksum) const {
  if (room >= rooms_.size()) return nullptr;
  const Entry& e = rooms_[room];
  return e.room_valid && e.room_checksum == checksum ? &e : nullptr;
}

bool ValidatedRooms::Contains(uint32_t room, uint64_t checksum) const {
  MutexLock lock(&mu_);
  return Listed(room, checksum) != nullptr;
}

void ValidatedRooms::Add(uint32_t room, uint64_t checksum, const RoomFingerprint& fingerprint) {
  MutexLock lock(&mu_);
  Entry* e = At(room);
  if (e == nullptr) return;
  e->room_valid = true;
  e->room_checksum = checksum;
  e->fingerprint = fingerprint;
}

bool ValidatedRooms::Fingerprint(uint32_t room, uint64_t checksum, RoomFingerprint* out) const {
  MutexLock lock(&mu_);
  const Entry* e = Listed(room, checksum);
  if (e != nullptr) *out = e->fingerprint;
  return e != nullptr;
}

bool ValidatedRooms::ContainsGrid(uint32_t room, uint64_t room_checksum,
                                  uint64_t grid_checksum) const {
  MutexLock lock(&mu_);
  if (room >= rooms_.size()) return false;
  const Entry& e = rooms_[room];
  return e.grid_matched && e.grid_room_checksum == room_checksum &&
         e.grid_checksum == grid_checksum;
}

void ValidatedRooms::AddGrid(uint32_t room, uint64_t room_checksum, uint64_t grid_checksum) {
  MutexLock lock(&mu_);
  Entry* e = At(room);
  if (e == nullptr) return;
  e->grid_matched = true;
  e->grid_room_checksum = room_checksum;
  e->grid_checksum = grid_checksum;
}

Status ReadRoom(const Transaction& txn, const BuildingTables& t, uint32_t room, Room* out,
                ValidatedRooms* validated, uint64_t* checksum) {
  MappedBytes framed;
  const std::string key = RoomKey(room);
  Status s = txn.Get(t.rooms, key, &framed);
  if (s.IsNotFound()) return Status::NotFound("room " + std::to_string(room) + " does not exist");
  CELLAR_RETURN_IF_ERROR(s);
  return DecodeRoomRecord(framed.bytes(), Transaction::Where(t.rooms, key), out, validated,
                          checksum);
}

Status ReadStoredRoom(const Transaction& txn, const BuildingTables& t, uint32_t room,
                      StoredRoom* out) {
  const std::string key = RoomKey(room);
  MappedBytes raw;
  Status s = txn.Get(t.rooms, key, &raw);
  if (s.IsNotFound()) return Status::NotFound("room " + std::to_string(room) + " does not exist");
  CELLAR_RETURN_IF_ERROR(s);
  out->id = room;
  out->where = Transaction::Where(t.rooms, key);
  out->framed.assign(raw.bytes().data(), raw.bytes().data() + raw.bytes().size());
  return Status::OK();
}

Status DecodeStoredRoom(const StoredRoom& stored, Room* out, ValidatedRooms* validated,
                        uint64_t* checksum) {
  return DecodeRoomRecord(ByteView(stored.framed.data(), stored.framed.size()), stored.where, out,
                          validated, checksum);
}

Status DecodeRoomRecord(ByteView framed, const std::string& where, Room* out,
                        ValidatedRooms* validated, uint64_t* checksum) {
  CELLAR_RETURN_IF_ERROR(DecodeFormatted(
      framed, kRoomFormat, where,
      [&](ByteView payload, uint16_t version) { return DecodeRoomFields(payload, out, version); }));
  // The record decoded, so its header is sound and its checksum matched its bytes (DecodeRecord
  // checks it first).
  uint64_t sum = 0;
  if (validated != nullptr || checksum != nullptr) {
    RecordHeader h;
    CELLAR_RETURN_IF_ERROR(DecodeRecordHeader(framed, kRoomFormat.expect, where, &h));
    sum = h.checksum;
    if (checksum != nullptr) *checksum = sum;
  }
  if (validated != nullptr && validated->Contains(out->id, sum)) return Status::OK();
  Status s = out->Validate();
  if (!s.ok()) return s.WithContext(where);
  if (validated != nullptr) validated->Add(out->id, sum, FingerprintOf(*out));
  return Status::OK();
}

Status DecodeRoomGridRecord(ByteView framed, const std::string& where, RoomGrid* out,
                            uint64_t* checksum) {
  // The grid keeps the decoded payload as its buffer (RoomGrid): a compressed record is decoded
  // straight into it; a raw one's payload is a view of `framed`, which the grid must not keep.
  DecodeScratch scratch;
  ByteView payload;
  uint16_t version = 0;
  CELLAR_RETURN_IF_ERROR(
      DecodeRecord(framed, kGridFormat.expect, where, &scratch, &payload, &version));
  if (payload.data() != scratch.data() || payload.size() != scratch.size()) {
    scratch.assign(payload.data(), payload.data() + payload.size());
  }
  Status s = DecodeRoomGrid(&scratch, out, version);
  if (!s.ok()) return s.WithContext(where);
  if (checksum == nullptr) return Status::OK();
  RecordHeader h;
  CELLAR_RETURN_IF_ERROR(DecodeRecordHeader(framed, kGridFormat.expect, where, &h));
  *checksum = h.checksum;
  return Status::OK();
}

void FrameRoom(const Room& room, FramedRoom* out) {
  out->id = room.id;
  std::string payload;
  EncodeRoom(room, &payload);
  out->room_record.clear();
  EncodeRecord(uint16_t(kRoomFormat.type), kRoomFormat.version, kRoomFormat.codec, payload,
               &out->room_record);
  out->raw_bytes = payload.size();
  out->stored_bytes = out->room_record.size() - kRecordHeaderSize;
  payload.clear();
  EncodeRoomFacts(FactsOfRoom(room), &payload);
  out->facts_record.clear();
  EncodeRecord(uint16_t(kRoomFactsFormat.type), kRoomFactsFormat.version, kRoomFactsFormat.codec,
               payload, &out->facts_record);
}

Status PutFramedRoom(WriteTransaction& txn, const BuildingTables& t, const FramedRoom& framed) {
  CELLAR_RETURN_IF_ERROR(txn.Put(t.rooms, RoomKey(framed.id), framed.room_record));
  return txn.Put(t.rooms, RoomFactsKey(framed.id), framed.facts_record);
}

Status WriteRoom(WriteTransaction& txn, const BuildingTables& t, const Room& room,
                 uint64_t* raw_bytes, uint64_t* stored_bytes) {
  FramedRoom framed;
  FrameRoom(room, &framed);
  if (raw_bytes) *raw_bytes = framed.raw_bytes;
  if (stored_bytes) *stored_bytes = framed.stored_bytes;
  return PutFramedRoom(txn, t, framed);
}

Status ReadRoomFacts(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     RoomFacts* out) {
  Status s =
      ReadFormatted(txn, t.rooms, RoomFactsKey(room), kRoomFactsFormat,
                    [&](ByteView p, uint16_t version) { return DecodeRoomFacts(p, out, version); });
  if (s.ok() && out->id != room) {
    return Status::Corruption(Transaction::Where(t.rooms, RoomFactsKey(room)) +
                              ": the facts of room " + std::to_string(out->id));
  }
  return s;
}

Status ReadRoomGrid(const Transaction& txn, const BuildingTables& t, uint32_t room, RoomGrid* out) {
  MappedBytes framed;
  const std::string key = RoomKey(room);
  Status s = txn.Get(t.grids, key, &framed);
  if (s.IsNotFound()) return Status::NotFound("room " + std::to_string(room) + " has no grid");
  CELLAR_RETURN_IF_ERROR(s);
  return DecodeRoomGridRecord(framed.bytes(), Transaction::Where(t.grids, key), out);
}

Status WriteRoomGrid(WriteTransaction& txn, const BuildingTables& t, const RoomGrid& grid,
                     uint64_t* stored_bytes) {
  std::string payload;
  EncodeRoomGrid(grid, &payload);
  std::string framed;
  EncodeRecord(uint16_t(kGridFormat.type), kGridFormat.version, kGridFormat.codec, payload,
               &framed);
  if (stored_bytes) *stored_bytes = framed.size();
  return txn.Put(t.grids, RoomKey(grid.room), framed);
}

Status ReadRoomStats(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     RoomStats* out) {
  *out = RoomStats();
  Status s = ReadFormatted(txn, t.stats, RoomKey(room), kRoomStatsFormat,
                           [&](ByteView p, uint16_t v) { return DecodeRoomStats(p, out, v); });
  return s.IsNotFound() ? Status::OK() : s;
}

Status WriteRoomStats(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                      const RoomStats& stats) {
  std::string payload;
  EncodeRoomStats(stats, &payload);
  return PutFormatted(txn, t.stats, RoomKey(room), kRoomStatsFormat, payload);
}

Status ReadLightVisibility(const Transaction& txn, const BuildingTables& t, uint32_t room,
                           std::vector<VisibleLight>* out) {
  out->clear();
  Status s = ReadFormatted(
      txn, t.lightvis, RoomKey(room), kLightVisibilityFormat,
      [&](ByteView p, uint16_t version) { return DecodeLightVisibility(p, out, version); });
  return s.IsNotFound() ? Status::OK() : s;
}

Status WriteLightVisibility(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                            const std::vector<VisibleLight>& lights) {
  std::string payload;
  EncodeLightVisibility(lights, &payload);
  return PutFormatted(txn, t.lightvis, RoomKey(room), kLightVisibilityFormat, payload);
}

Status ReadLightRayProgress(const Transaction& txn, const BuildingTables& t,
                            LightRayProgress* out) {
  return ReadFormatted(txn, t.run, std::string(kLightRayProgressKey), kLightRayProgressFormat,
                       [&](ByteView p) { return DecodeLightRayProgress(p, out); });
}

Status WriteLightRayProgress(WriteTransaction& txn, const BuildingTables& t,
                             const LightRayProgress& p) {
  std::string payload;
  EncodeLightRayProgress(p, &payload);
  return PutFormatted(txn, t.run, std::string(kLightRayProgressKey), kLightRayProgressFormat,
                      payload);
}

Status ReadTraceConfig(const Transaction& txn, const BuildingTables& t, TraceConfig* out) {
  return ReadFormatted(txn, t.run, std::string(kRunConfigKey), kTraceConfigFormat,
                       [&](ByteView p, uint16_t v) { return DecodeTraceConfig(p, out, v); });
}

Status WriteTraceConfig(WriteTransaction& txn, const BuildingTables& t, const TraceConfig& c) {
  std::string payload;
  EncodeTraceConfig(c, &payload);
  return PutFormatted(txn, t.run, std::string(kRunConfigKey), kTraceConfigFormat, payload);
}

Status ReadEmissionProgress(const Transaction& txn, const BuildingTables& t, uint32_t room,
                            EmissionProgress* out) {
  out->emitted.clear();
  Status s = ReadFormatted(txn, t.run, EmissionKey(room), kEmissionProgressFormat,
                           [&](ByteView p) { return DecodeEmissionProgress(p, out); });
  return s.IsNotFound() ? Status::OK() : s;
}

Status WriteEmissionProgress(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                             const EmissionProgress& e) {
  std::string payload;
  EncodeEmissionProgress(e, &payload);
  return PutFormatted(txn, t.run, EmissionKey(room), kEmissionProgressFormat, payload);
}

Status ReadView(const Transaction& txn, const BuildingTables& t, const std::string& name, View* v) {
  Status s = ReadFormatted(txn, t.meta, ViewKey(name), kViewFormat,
                           [&](ByteView p) { return DecodeView(p, v); });
  if (s.IsNotFound()) return Status::NotFound("no view named '" + name + "'");
  return s;
}

Status WriteView(WriteTransaction& txn, const BuildingTables& t, const View& v) {
  std::string payload;
  EncodeView(v, &payload);
  return PutFormatted(txn, t.meta, ViewKey(v.name), kViewFormat, payload);
}

Status ListViews(const Transaction& txn, const BuildingTables& t, std::vector<std::string>* names) {
  names->clear();
  const std::string prefix = ViewKey("");
  return txn.ForEachWithPrefix(t.meta, prefix, [&](ByteView key, MappedBytes, bool*) {
    names->push_back(key.substr(prefix.size()).ToString());
    return Status::OK();
  });
}

Status WritePendingBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                         uint64_t seq, const PendingPhoton* items, size_t count) {
  return WriteBlock(txn, t.pending, kPendingBlockFormat, room, seq, items, count);
}
Status WriteImpactBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room, uint64_t seq,
                        const PhotonImpact* items, size_t count, const ImpactBlockCoding& coding,
                        const PhotonFrame* room_frame) {
  if (coding == ImpactBlockCoding()) {
    return WriteBlock(txn, t.impacts, kImpactBlockFormat, room, seq, items, count);
  }
  std::string payload;
  EncodeImpactPayload(coding.layout, items, count, room_frame, &payload);
  const RecordFormat& f = ImpactBlockFormat(coding.layout);
  return txn.PutRecord(t.impacts, RoomSeqKey(room, seq), uint16_t(f.type), f.version, coding.codec,
                       payload);
}
Status WriteRayBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room, uint64_t seq,
                     const QueuedRay* items, size_t count) {
  return WriteBlock(txn, t.rays, kRayBlockFormat, room, seq, items, count);
}

Status ForEachRoomBlock(
    const Transaction& txn, const Table& table, uint32_t room,
    const std::function<Status(uint64_t seq, ByteView value, const std::string& where)>& fn) {
  return txn.ForEachWithPrefix(
      table, RoomKey(room), [&](ByteView key, MappedBytes value, bool*) -> Status {
        uint32_t r;
        uint64_t seq;
        if (!ParseRoomSeqKey(key, &r, &seq)) {
          return Status::Corruption(Transaction::Where(table, key) + ": not a room+sequence key");
        }
        return fn(seq, value.bytes(), Transaction::Where(table, key));
      });
}

namespace {

template <typename T>
Status ForEachTypedBlock(
    const Transaction& txn, const Table& table, const RecordFormat& format, uint32_t room,
    MisalignedBlocks<T>* copies,
    const std::function<Status(uint64_t seq, MappedArray<T> block, bool* stop)>& fn) {
  return txn.ForEachWithPrefix(
      table, RoomKey(room), [&](ByteView key, MappedBytes value, bool* stop) -> Status {
        uint32_t r;
        uint64_t seq;
        const std::string where = Transaction::Where(table, key);
        if (!ParseRoomSeqKey(key, &r, &seq)) {
          return Status::Corruption(where + ": not a room+sequence key");
        }
        copies->emplace_back();
        MappedArray<T> block;
        CELLAR_RETURN_IF_ERROR(DecodeBlock(value.bytes(), format, where, &copies->back(), &block));
        if (copies->back().empty()) copies->pop_back();  // in place: nothing to keep
        return fn(seq, block, stop);
      });
}

Status DeleteBlock(WriteTransaction& txn, const Table& table, uint32_t room, uint64_t seq) {
  return txn.Delete(table, RoomSeqKey(room, seq));
}

}  // namespace

Status ForEachPendingBlock(
    const Transaction& txn, const BuildingTables& t, uint32_t room,
    MisalignedBlocks<PendingPhoton>* copies,
    const std::function<Status(uint64_t seq, MappedArray<PendingPhoton> block, bool* stop)>& fn) {
  return ForEachTypedBlock(txn, t.pending, kPendingBlockFormat, room, copies, fn);
}

Status ForEachRayBlock(
    const Transaction& txn, const BuildingTables& t, uint32_t room,
    MisalignedBlocks<QueuedRay>* copies,
    const std::function<Status(uint64_t seq, MappedArray<QueuedRay> block, bool* stop)>& fn) {
  return ForEachTypedBlock(txn, t.rays, kRayBlockFormat, room, copies, fn);
}

Status ForEachImpactBlock(
    const Transaction& txn, const BuildingTables& t, uint32_t room,
    const std::function<Status(uint64_t seq, ByteView value, const std::string& where)>& fn) {
  return ForEachRoomBlock(txn, t.impacts, room, fn);
}

Status DeletePendingBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                          uint64_t seq) {
  return DeleteBlock(txn, t.pending, room, seq);
}

Status DeleteRayBlock(WriteTransaction& txn, const BuildingTables& t, uint32_t room, uint64_t seq) {
  return DeleteBlock(txn, t.rays, room, seq);
}

Status GetRoomRecord(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     MappedBytes* record, std::string* where) {
  const std::string key = RoomKey(room);
  *where = Transaction::Where(t.rooms, key);
  return txn.Get(t.rooms, key, record);
}

Status GetRoomGridRecord(const Transaction& txn, const BuildingTables& t, uint32_t room,
                         MappedBytes* record, std::string* where) {
  const std::string key = RoomKey(room);
  *where = Transaction::Where(t.grids, key);
  return txn.Get(t.grids, key, record);
}

Status ListRooms(const Transaction& txn, const BuildingTables& t, std::vector<uint32_t>* ids) {
  ids->clear();
  return txn.ForEachWithPrefix(t.rooms, ByteView(), [&](ByteView key, MappedBytes, bool*) {
    uint32_t id;
    if (ParseRoomFactsKey(key, &id)) return Status::OK();  // a room's facts, beside its record
    if (!ParseRoomKey(key, &id)) {
      return Status::Corruption(Transaction::Where(t.rooms, key) + ": not a room key");
    }
    ids->push_back(id);
    return Status::OK();
  });
}

Status NextBlockSequence(const Transaction& txn, const Table& table, uint32_t room,
                         uint64_t* next) {
  *next = 0;
  Cursor c;
  CELLAR_RETURN_IF_ERROR(txn.OpenCursor(table, &c));
  if (room == UINT32_MAX) {
    CELLAR_RETURN_IF_ERROR(c.SeekToLast());
  } else {
    CELLAR_RETURN_IF_ERROR(c.Seek(RoomKey(room + 1)));
    CELLAR_RETURN_IF_ERROR(c.Valid() ? c.Prev() : c.SeekToLast());
  }
  uint32_t r;
  uint64_t seq;
  if (c.Valid() && ParseRoomSeqKey(c.key(), &r, &seq) && r == room) *next = seq + 1;
  return Status::OK();
}

namespace {

std::string MapKey(uint32_t room, bool caustic) {
  return caustic ? CausticMapKey(room) : RoomKey(room);
}

// A map may hold what a chunk index and the kd-tree build's 32-bit ranks address.
constexpr uint64_t kMaxMapNodes = UINT32_MAX;

// Removes the chunk records of `room`'s global or caustic map (a map being replaced or deleted).
Status DeleteMapChunks(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                       bool caustic) {
  std::vector<std::string> keys;
  CELLAR_RETURN_IF_ERROR(txn.ForEachWithPrefix(
      t.maps, MapChunkPrefix(room, caustic), [&](ByteView key, MappedBytes, bool*) {
        keys.emplace_back(reinterpret_cast<const char*>(key.data()), key.size());
        return Status::OK();
      }));
  for (const std::string& key : keys) CELLAR_RETURN_IF_ERROR(txn.Delete(t.maps, key));
  return Status::OK();
}

Status PutMapChunk(WriteTransaction& txn, const BuildingTables& t, uint32_t room, bool caustic,
                   uint32_t index, const PhotonNode* nodes, uint32_t count) {
  uint8_t head[kMapChunkNodeOffset];
  EncodePhotonMapChunkHead(index, count, head);
  return txn.PutRawRecord(
      t.maps, MapChunkKey(room, caustic, index), uint16_t(kPhotonMapChunkFormat.type),
      kPhotonMapChunkFormat.version,
      {ByteView(head, sizeof head), ByteView(nodes, size_t(count) * sizeof(PhotonNode))});
}

Status WriteMapUnder(WriteTransaction& txn, const BuildingTables& t, uint32_t room, bool caustic,
                     const PhotonMapHeader& header, const PhotonNode* nodes) {
  const std::string key = MapKey(room, caustic);
  if (header.count > kMaxMapNodes) {
    return Status::InvalidArgument(Transaction::Where(t.maps, key) + ": a photon map of " +
                                   std::to_string(header.count) + " photons, more than " +
                                   std::to_string(kMaxMapNodes));
  }
  CELLAR_RETURN_IF_ERROR(DeleteMapChunks(txn, t, room, caustic));
  PhotonMapHeader h = header;
  h.chunks = PhotonMapChunks(header.count);
  for (uint32_t c = 0; c < h.chunks; ++c) {
    CELLAR_RETURN_IF_ERROR(PutMapChunk(txn, t, room, caustic, c,
                                       nodes + uint64_t(c) * kMapChunkNodes,
                                       PhotonMapChunkNodes(h.count, c)));
  }
  // Framed in LMDB's page, without a copy of the whole map in between: maps are the largest
  // records `cellar maps` writes.
  const std::array<ByteView, 2> parts = PhotonMapPayload(h, nodes);
  if (h.chunks != 0) {
    return txn.PutRawRecord(t.maps, key, uint16_t(kPhotonMapFormat.type), kPhotonMapFormat.version,
                            {parts[0]});
  }
  return txn.PutRawRecord(t.maps, key, uint16_t(kPhotonMapFormat.type), kPhotonMapFormat.version,
                          {parts[0], parts[1]});
}

// Reads and checks the header of `room`'s global or caustic map; *payload is the record's.
Status ReadMapHeaderUnder(const Transaction& txn, const BuildingTables& t, uint32_t room,
                          bool caustic, PhotonMapHeader* header, ByteView* payload) {
  const std::string key = MapKey(room, caustic);
  DecodeScratch unused;
  uint16_t version = 0;
  CELLAR_RETURN_IF_ERROR(
      txn.GetRecord(t.maps, key, kPhotonMapFormat.expect, &unused, payload, &version));
  const std::string where = Transaction::Where(t.maps, key);
  if (payload->size() < sizeof(PhotonMapHeader)) {
    return Status::Corruption(where + ": photon map shorter than its header");
  }
  std::memcpy(header, payload->data(), sizeof(PhotonMapHeader));
  if (!FrameIsValid(header->frame)) {
    return Status::Corruption(where + ": photon map's quantization frame is not finite");
  }
  if ((header->flags & ~kMapConsumedImpacts) != 0) {
    return Status::Corruption(where + ": photon map has unknown flags " +
                              std::to_string(header->flags));
  }
  if ((version < 3 && header->chunks != 0) ||
      (version >= 3 && header->chunks != PhotonMapChunks(header->count))) {
    return Status::Corruption(where + ": photon map of " + std::to_string(header->count) +
                              " photons says it has " + std::to_string(header->chunks) + " chunks");
  }
  const size_t node_bytes = payload->size() - sizeof(PhotonMapHeader);
  // Divides rather than multiplies: a corrupt count times 16 can wrap around to the size present.
  const uint64_t held = node_bytes / sizeof(PhotonNode);
  if (node_bytes % sizeof(PhotonNode) != 0 || (header->chunks == 0 && held != header->count) ||
      (header->chunks != 0 && held != 0)) {
    return Status::Corruption(where + ": photon map header says " + std::to_string(header->count) +
                              " photons, record holds " + std::to_string(held));
  }
  return Status::OK();
}

Status ReadMapUnder(const Transaction& txn, const BuildingTables& t, uint32_t room, bool caustic,
                    PhotonMapMemory* memory, PhotonMapView* view) {
  memory->alias.Reset();
  *view = PhotonMapView();
  ByteView payload;
  CELLAR_RETURN_IF_ERROR(ReadMapHeaderUnder(txn, t, room, caustic, &view->header, &payload));
  const uint64_t count = view->header.count;
  if (view->header.chunks == 0) {
    ByteView nodes = payload.substr(sizeof(PhotonMapHeader));
    if (MappedArray<PhotonNode>::FromBytes(nodes, &view->nodes)) return Status::OK();
    memory->copy.resize(count);
    if (!nodes.empty()) std::memcpy(memory->copy.data(), nodes.data(), nodes.size());
    MappedArray<PhotonNode>::FromBytes(ByteView(memory->copy.data(), nodes.size()), &view->nodes);
    return Status::OK();
  }
  std::vector<ByteView> values(view->header.chunks), parts(view->header.chunks);
  for (uint32_t c = 0; c < view->header.chunks; ++c) {
    const std::string key = MapChunkKey(room, caustic, c);
    MappedBytes value;
    Status got = txn.Get(t.maps, key, &value);
    if (got.IsNotFound()) {
      // Not "no map": the map is there and a part of it is not.
      return Status::Corruption(Transaction::Where(t.maps, MapKey(room, caustic)) +
                                ": photon map chunk " + std::to_string(c) + " of " +
                                std::to_string(view->header.chunks) + " is missing");
    }
    CELLAR_RETURN_IF_ERROR(got);
    DecodeScratch unused;
    ByteView chunk;
    CELLAR_RETURN_IF_ERROR(DecodeRecord(value.bytes(), kPhotonMapChunkFormat.expect,
                                        Transaction::Where(t.maps, key), &unused, &chunk));
    values[c] = value.bytes();
    const uint32_t expected = PhotonMapChunkNodes(count, c);
    PhotonMapChunkHeader h;
    if (chunk.size() >= sizeof h) std::memcpy(&h, chunk.data(), sizeof h);
    if (chunk.size() != kMapChunkNodeOffset + size_t(expected) * sizeof(PhotonNode) ||
        h.index != c || h.count != expected || h.zero != 0) {
      return Status::Corruption(
          Transaction::Where(t.maps, key) + ": photon map chunk " + std::to_string(c) +
          " does not hold nodes " + std::to_string(uint64_t(c) * kMapChunkNodes) + " to " +
          std::to_string(uint64_t(c) * kMapChunkNodes + expected) + " of its map");
    }
    parts[c] = chunk.substr(kMapChunkNodeOffset);
  }
  const size_t bytes = size_t(count) * sizeof(PhotonNode);
  if (txn.AliasPages(values.data(), values.size(), kRecordHeaderSize + kMapChunkNodeOffset, false,
                     &memory->alias)) {
    MappedArray<PhotonNode>::FromBytes(ByteView(memory->alias.data(), bytes), &view->nodes);
    return Status::OK();
  }
  memory->copy.resize(count);
  uint8_t* out = reinterpret_cast<uint8_t*>(memory->copy.data());
  for (ByteView part : parts) {
    std::memcpy(out, part.data(), part.size());
    out += part.size();
  }
  MappedArray<PhotonNode>::FromBytes(ByteView(memory->copy.data(), bytes), &view->nodes);
  return Status::OK();
}

}  // namespace

Status WritePhotonMap(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                      const PhotonMapHeader& header, const PhotonNode* nodes) {
  return WriteMapUnder(txn, t, room, false, header, nodes);
}

Status ReadPhotonMap(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     PhotonMapMemory* memory, PhotonMapView* view) {
  return ReadMapUnder(txn, t, room, false, memory, view);
}

Status WriteCausticMap(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                       const PhotonMapHeader& header, const PhotonNode* nodes) {
  return WriteMapUnder(txn, t, room, true, header, nodes);
}

Status ReadCausticMap(const Transaction& txn, const BuildingTables& t, uint32_t room,
                      PhotonMapMemory* memory, PhotonMapView* view) {
  return ReadMapUnder(txn, t, room, true, memory, view);
}

Status DeletePhotonMaps(WriteTransaction& txn, const BuildingTables& t, uint32_t room) {
  PhotonMapHeader header;
  ByteView payload;
  Status read = ReadMapHeaderUnder(txn, t, room, false, &header, &payload);
  if (read.ok() && (header.flags & kMapConsumedImpacts) != 0) {
    return Status::InvalidArgument(
        "room " + std::to_string(room) +
        "'s photons are in its photon map (`cellar maps` consumed its impacts): a trace cannot "
        "add to them; start over with `cellar trace --restart`");
  }
  if (!read.ok() && !read.IsNotFound()) return read;
  for (bool caustic : {false, true}) {
    Status s = txn.Delete(t.maps, MapKey(room, caustic));
    if (!s.ok() && !s.IsNotFound()) return s;
    CELLAR_RETURN_IF_ERROR(DeleteMapChunks(txn, t, room, caustic));
  }
  return Status::OK();
}

Status DeleteCausticMap(WriteTransaction& txn, const BuildingTables& t, uint32_t room) {
  Status s = txn.Delete(t.maps, CausticMapKey(room));
  if (!s.ok() && !s.IsNotFound()) return s;
  return DeleteMapChunks(txn, t, room, true);
}

Status ReservePhotonMap(WriteTransaction& txn, const BuildingTables& t, uint32_t room, bool caustic,
                        uint64_t count, ReservedPhotonMap* map) {
  *map = ReservedPhotonMap();
  const std::string key = MapKey(room, caustic);
  if (count > kMaxMapNodes) {
    return Status::InvalidArgument(Transaction::Where(t.maps, key) + ": a photon map of " +
                                   std::to_string(count) + " photons, more than " +
                                   std::to_string(kMaxMapNodes));
  }
  map->room = room;
  map->caustic = caustic;
  map->count = count;
  CELLAR_RETURN_IF_ERROR(DeleteMapChunks(txn, t, room, caustic));
  const uint32_t chunks = PhotonMapChunks(count);
  if (chunks == 0) {
    CELLAR_RETURN_IF_ERROR(txn.ReserveRawRecord(
        t.maps, key, uint16_t(kPhotonMapFormat.type), kPhotonMapFormat.version,
        sizeof(PhotonMapHeader) + size_t(count) * sizeof(PhotonNode), &map->record));
    uint8_t* nodes = map->record.payload() + sizeof(PhotonMapHeader);
    // A value in overflow pages starts 16-byte aligned, so the nodes (64 bytes in) are too; a
    // small value lives inside a leaf page, 2-byte aligned only.
    if (reinterpret_cast<uintptr_t>(nodes) % alignof(PhotonNode) != 0) {
      return Status::InvalidArgument(Transaction::Where(t.maps, key) + ": a photon map of " +
                                     std::to_string(count) +
                                     " photons is too small to be built in place (misaligned)");
    }
    map->nodes = reinterpret_cast<PhotonNode*>(nodes);
    return Status::OK();
  }
  if (txn.WritesFilePages()) {
    std::vector<ByteView> values(chunks);
    map->chunks.resize(chunks);
    for (uint32_t c = 0; c < chunks; ++c) {
      const uint32_t n = PhotonMapChunkNodes(count, c);
      ReservedRecord& r = map->chunks[c];
      CELLAR_RETURN_IF_ERROR(txn.ReserveRawRecord(
          t.maps, MapChunkKey(room, caustic, c), uint16_t(kPhotonMapChunkFormat.type),
          kPhotonMapChunkFormat.version, kMapChunkNodeOffset + size_t(n) * sizeof(PhotonNode), &r));
      EncodePhotonMapChunkHead(c, n, r.payload());
      values[c] = ByteView(r.value, kRecordHeaderSize + r.payload_bytes);
    }
    if (txn.AliasPages(values.data(), values.size(), kRecordHeaderSize + kMapChunkNodeOffset, true,
                       &map->alias)) {
      map->nodes = reinterpret_cast<PhotonNode*>(map->alias.data());
      return Status::OK();
    }
    map->chunks.clear();  // FinishPhotonMap writes them again from the staging copy
  }
  map->staging.resize(count);
  map->nodes = map->staging.data();
  return Status::OK();
}

Status FinishPhotonMap(WriteTransaction& txn, const BuildingTables& t, ReservedPhotonMap* map,
                       const PhotonMapHeader& header) {
  if (header.count != map->count || map->nodes == nullptr) {
    return Status::InvalidArgument("photon map header of " + std::to_string(header.count) +
                                   " photons for a map reserved for " + std::to_string(map->count));
  }
  PhotonMapHeader h = header;
  h.chunks = PhotonMapChunks(h.count);
  if (h.chunks == 0) {
    std::memcpy(map->record.payload(), &h, sizeof h);
    FinishReservedRecord(map->record);
    *map = ReservedPhotonMap();
    return Status::OK();
  }
  if (!map->chunks.empty()) {
    // The nodes were written through the alias into the chunks' own pages.
    map->alias.Reset();
    for (const ReservedRecord& r : map->chunks) FinishReservedRecord(r);
  } else {
    for (uint32_t c = 0; c < h.chunks; ++c) {
      CELLAR_RETURN_IF_ERROR(PutMapChunk(txn, t, map->room, map->caustic, c,
                                         map->nodes + uint64_t(c) * kMapChunkNodes,
                                         PhotonMapChunkNodes(h.count, c)));
    }
  }
  const uint32_t room = map->room;
  const bool caustic = map->caustic;
  *map = ReservedPhotonMap();
  return txn.PutRawRecord(t.maps, MapKey(room, caustic), uint16_t(kPhotonMapFormat.type),
                          kPhotonMapFormat.version, {ByteView(&h, sizeof h)});
}

uint64_t PhotonMapRecordBytes(uint64_t photons) {
  return kRecordHeaderSize + sizeof(PhotonMapHeader) + photons * sizeof(PhotonNode);
}

Status DeleteRoomImpacts(WriteTransaction& txn, const BuildingTables& t, uint32_t room,
                         uint64_t* photons) {
  *photons = 0;
  std::vector<std::string> keys;
  CELLAR_RETURN_IF_ERROR(ForEachRoomBlock(
      txn, t.impacts, room, [&](uint64_t seq, ByteView value, const std::string& where) -> Status {
        uint64_t n;
        CELLAR_RETURN_IF_ERROR(PeekImpactBlockCount(value, where, &n));
        *photons += n;
        keys.push_back(RoomSeqKey(room, seq));
        return Status::OK();
      }));
  for (const std::string& key : keys) CELLAR_RETURN_IF_ERROR(txn.Delete(t.impacts, key));
  return Status::OK();
}

std::string TraceState::Remaining() const {
  std::string out;
  if (unemitted_paths > 0) out = Thousands(unemitted_paths) + " photons not yet emitted";
  if (pending_photons > 0) {
    out += (out.empty() ? "" : ", ") + Thousands(pending_photons) + " waiting at portals";
  }
  if (!out.empty()) {
    out += ", in " + Thousands(rooms_with_work) + (rooms_with_work == 1 ? " room" : " rooms");
  }
  if (light_ray_rooms > 0) {
    out += std::string(out.empty() ? "" : "; ") + "the light rays of " +
           Thousands(light_ray_rooms) + (light_ray_rooms == 1 ? " room" : " rooms");
  }
  return out.empty() ? "nothing left" : out;
}

Status ReadTraceState(const Transaction& txn, const BuildingTables& t, uint32_t room_count,
                      TraceState* out) {
  *out = TraceState();
  TraceConfig config;
  Status s = ReadTraceConfig(txn, t, &config);
  if (s.IsNotFound()) return Status::OK();
  CELLAR_RETURN_IF_ERROR(s);
  out->configured = true;
  out->photons_per_light = config.photons_per_light;
  std::vector<RoomWork> rooms;
  CELLAR_RETURN_IF_ERROR(
      ScanRoomWork(txn, t, config, room_count, &rooms, RoomWorkScope::kPhotonsLeft));
  for (const RoomWork& w : rooms) {
    out->unemitted_paths += w.unemitted_photons;
    out->pending_photons += w.pending_photons;
    out->rooms_with_work += w.has_work() ? 1 : 0;
  }
  LightRayProgress rays;
  s = ReadLightRayProgress(txn, t, &rays);
  if (s.ok()) {
    out->light_ray_rooms = rays.next_room < room_count ? room_count - rays.next_room : 0;
  } else if (!s.IsNotFound()) {
    return s;
  }
  return Status::OK();
}

Status RequireFinishedTrace(const TraceState& state, const std::string& path,
                            const std::string& stage) {
  if (!state.configured) {
    return Status::NotReady(path + " has not been traced: run `cellar trace " + path +
                            "` before `" + stage + "`");
  }
  if (!state.finished()) {
    return Status::NotReady(path + ": the trace is unfinished (" + state.Remaining() +
                            "): finish it with `cellar trace " + path + "` before `" + stage + "`");
  }
  return Status::OK();
}

Status ListImpactBlocks(const Transaction& txn, const BuildingTables& t, uint32_t room,
                        std::vector<ImpactBlockRef>* blocks) {
  blocks->clear();
  return ForEachRoomBlock(txn, t.impacts, room,
                          [&](uint64_t, ByteView value, const std::string& where) -> Status {
                            blocks->push_back({value, where});
                            return Status::OK();
                          });
}

Status CountImpactsInBlocks(const Transaction& txn, const std::vector<ImpactBlockRef>& blocks,
                            uint64_t* count) {
  *count = 0;
  for (const ImpactBlockRef& b : blocks) {
    txn.WillNeed(b.value.substr(0, std::min(b.value.size(), kRecordHeaderSize)));
  }
  for (const ImpactBlockRef& b : blocks) {
    uint64_t n;
    CELLAR_RETURN_IF_ERROR(PeekImpactBlockCount(b.value, b.where, &n));
    *count += n;
  }
  return Status::OK();
}

Status CountRoomImpacts(const Transaction& txn, const BuildingTables& t, uint32_t room,
                        uint64_t* count) {
  *count = 0;
  std::vector<ImpactBlockRef> blocks;
  CELLAR_RETURN_IF_ERROR(ListImpactBlocks(txn, t, room, &blocks));
  return CountImpactsInBlocks(txn, blocks, count);
}

bool MapsMatchImpacts(bool has_map, bool consumed, uint64_t in_maps, uint64_t impacts) {
  if (!has_map) return false;
  return consumed ? impacts == 0 : in_maps == impacts;
}

Status CountMapPhotons(const Transaction& txn, const BuildingTables& t, uint32_t room,
                       uint64_t* photons, bool* has_map, bool* consumed) {
  *photons = 0;
  *has_map = false;
  if (consumed != nullptr) *consumed = false;
  // The headers only: a chunked map's nodes are not read to count them.
  PhotonMapHeader header;
  ByteView payload;
  Status s = ReadMapHeaderUnder(txn, t, room, false, &header, &payload);
  if (s.IsNotFound()) return Status::OK();
  CELLAR_RETURN_IF_ERROR(s);
  *has_map = true;
  if (consumed != nullptr) *consumed = (header.flags & kMapConsumedImpacts) != 0;
  *photons = header.count;
  s = ReadMapHeaderUnder(txn, t, room, true, &header, &payload);
  if (s.IsNotFound()) return Status::OK();
  CELLAR_RETURN_IF_ERROR(s);
  *photons += header.count;
  return Status::OK();
}

Status CheckRoomMaps(const Transaction& txn, const BuildingTables& t, uint32_t room,
                     const std::string& path, bool allow_missing) {
  uint64_t impacts = 0, in_maps = 0;
  bool has_map = false, consumed = false;
  CELLAR_RETURN_IF_ERROR(CountRoomImpacts(txn, t, room, &impacts));
  CELLAR_RETURN_IF_ERROR(CountMapPhotons(txn, t, room, &in_maps, &has_map, &consumed));
  if (MapsMatchImpacts(has_map, consumed, in_maps, impacts) || (!has_map && impacts == 0)) {
    return Status::OK();
  }
  if (!has_map && allow_missing) return Status::OK();
  if (consumed) {
    return Status::NotReady(path + ": room " + std::to_string(room) + "'s photon maps hold " +
                            Thousands(in_maps) + " photons and the room has " + Thousands(impacts) +
                            " impacts stored since: run `cellar maps " + path + "`");
  }
  const std::string rebuild = ": run `cellar maps " + path + "`";
  if (!has_map) {
    return Status::NotReady(path + ": room " + std::to_string(room) + " has " + Thousands(impacts) +
                            " photon impacts and no photon map" + rebuild);
  }
  return Status::NotReady(path + ": room " + std::to_string(room) + "'s photon maps hold " +
                          Thousands(in_maps) + " photons and its impacts " + Thousands(impacts) +
                          ": they were built from another trace, or an unfinished one" + rebuild);
}

}  // namespace cellar
