#include "schema/room_work.h"

#include <algorithm>
#include <string>

#include "engine/record.h"
#include "schema/keys.h"
#include "schema/record_format.h"

namespace cellar {

Status ScanRoomWork(const Transaction& txn, const BuildingTables& t, const TraceConfig& config,
                    uint32_t room_count, std::vector<RoomWork>* rooms, RoomWorkScope scope) {
  rooms->assign(room_count, RoomWork());
  std::vector<RoomWork>& work = *rooms;
  for (uint32_t r = 0; r < room_count; ++r) {
    EmissionProgress e;
    CELLAR_RETURN_IF_ERROR(ReadEmissionProgress(txn, t, r, &e));
    work[r].emitting_lights = uint32_t(e.emitted.size());
    for (uint32_t emitted : e.emitted) {
      work[r].unemitted_photons +=
          config.photons_per_light - std::min(emitted, config.photons_per_light);
    }
  }
  if (scope == RoomWorkScope::kEverything) {
    // Room sizes: only the record headers are read (the decoded payload's size, which is what a
    // load decodes; the room in memory is larger by 6 bytes a triangle when its indices are u16).
    {
      Cursor c;
      CELLAR_RETURN_IF_ERROR(txn.OpenCursor(t.rooms, &c));
      CELLAR_RETURN_IF_ERROR(c.SeekToFirst());
      for (; c.Valid();) {
        uint32_t room;
        if (ParseRoomFactsKey(c.key(), &room)) {  // beside its room record
          CELLAR_RETURN_IF_ERROR(c.Next());
          continue;
        }
        const std::string where = Transaction::Where(t.rooms, c.key());
        if (!ParseRoomKey(c.key(), &room) || room >= room_count) {
          return Status::Corruption(where + ": not a room of this building");
        }
        RecordHeader h;
        CELLAR_RETURN_IF_ERROR(
            DecodeRecordHeader(c.value().bytes(), kRoomFormat.expect, where, &h));
        work[room].decoded_bytes = h.raw_size;
        CELLAR_RETURN_IF_ERROR(c.Next());
      }
    }
    // Which rooms have a stored grid: only the keys are read.
    {
      Cursor c;
      CELLAR_RETURN_IF_ERROR(txn.OpenCursor(t.grids, &c));
      CELLAR_RETURN_IF_ERROR(c.SeekToFirst());
      for (; c.Valid();) {
        uint32_t room;
        if (ParseRoomKey(c.key(), &room) && room < room_count) work[room].has_grid = true;
        CELLAR_RETURN_IF_ERROR(c.Next());
      }
    }
    // Which rooms share a portal, from the facts records. A database written before facts existed
    // has none: its neighbours are unknown in every room.
    for (uint32_t r = 0; r < room_count; ++r) {
      RoomFacts facts;
      Status s = ReadRoomFacts(txn, t, r, &facts);
      if (s.IsNotFound()) {
        for (RoomWork& w : work) {
          w.has_facts = false;
          w.portal_neighbours.clear();
        }
        break;
      }
      CELLAR_RETURN_IF_ERROR(s);
      work[r].has_facts = true;
      work[r].portal_neighbours = std::move(facts.portal_neighbours);
    }
  }
  // Pending blocks: only their headers are read (a block's payload is its photons).
  Cursor c;
  CELLAR_RETURN_IF_ERROR(txn.OpenCursor(t.pending, &c));
  CELLAR_RETURN_IF_ERROR(c.SeekToFirst());
  for (; c.Valid();) {
    uint32_t room;
    uint64_t seq;
    const std::string where = Transaction::Where(t.pending, c.key());
    if (!ParseRoomSeqKey(c.key(), &room, &seq) || room >= room_count) {
      return Status::Corruption(where + ": not a pending block of a room of this building");
    }
    RecordHeader h;
    CELLAR_RETURN_IF_ERROR(
        DecodeRecordHeader(c.value().bytes(), kPendingBlockFormat.expect, where, &h));
    const uint64_t photons = h.raw_size / sizeof(PendingPhoton);
    work[room].pending_blocks++;
    work[room].pending_photons += photons;
    work[room].largest_pending_block = std::max(work[room].largest_pending_block, photons);
    CELLAR_RETURN_IF_ERROR(c.Next());
  }
  return Status::OK();
}

Status ReadRoomRecordSize(const Transaction& txn, const BuildingTables& t, uint32_t room,
                          RoomRecordSize* out) {
  MappedBytes stored;
  const std::string key = RoomKey(room);
  Status s = txn.Get(t.rooms, key, &stored);
  if (s.IsNotFound()) return Status::NotFound("room " + std::to_string(room) + " does not exist");
  CELLAR_RETURN_IF_ERROR(s);
  RecordHeader h;
  CELLAR_RETURN_IF_ERROR(
      DecodeRecordHeader(stored.bytes(), kRoomFormat.expect, Transaction::Where(t.rooms, key), &h));
  out->stored_bytes = stored.size();
  out->decoded_bytes = h.raw_size;
  return Status::OK();
}

}  // namespace cellar
