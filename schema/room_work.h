// RoomWork: what a trace has left to do in each room, and what a visit of the room costs to load,
// read from durable state in one scan.
//
// The tracer's scheduler starts from it (tracer/visit_scheduler.h), and ReadTraceState
// (schema/building_db.h) sums it, so that the photons left to trace are counted in one place: the
// lights' emission progress against the trace's photons per light, and the pending blocks'
// headers (a block's payload is a whole number of PendingPhoton).
//
// Cost: each room's emission progress and the pending records' headers; for every field also the
// room records' headers, the grid keys and each room's facts record (a few dozen bytes). No
// payload is decoded.
//
// Thread safety: ScanRoomWork only reads, through the caller's transaction.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/env.h"
#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct RoomWork {
  // The room record's payload after LZ4 (its header's raw_size): what a load decodes. 0 when the
  // room has no record.
  uint64_t decoded_bytes = 0;
  bool has_grid = false;  // a record is stored under the room's key in `grids` (not checked)
  // Lights of the room's emission progress record: the lights the trace emits from (0 in a room
  // with no progress record: no emitting light, or no trace).
  uint32_t emitting_lights = 0;
  uint64_t unemitted_photons = 0;  // photons those lights have still to emit
  uint64_t pending_blocks = 0;
  uint64_t pending_photons = 0;        // photons waiting in the room's pending blocks
  uint64_t largest_pending_block = 0;  // photons of the room's largest pending block
  // Whether the portal neighbours are known. False in every room when some room of the database
  // has no facts record (a database generated before they existed); the lists are then empty.
  bool has_facts = false;
  std::vector<uint32_t> portal_neighbours;  // the rooms the room's portals lead to (its facts)

  bool has_work() const { return unemitted_photons > 0 || pending_blocks > 0; }
};

// What ScanRoomWork reads: every field, or only the photons left (emission progress and pending
// blocks: unemitted_photons, emitting_lights and the pending_ fields), which is all that where a
// trace stands needs; the other fields then keep their defaults.
enum class RoomWorkScope { kEverything, kPhotonsLeft };

// Fills *rooms with the work of every room of a building of `room_count` rooms traced with
// `config` (only its photons_per_light is read), indexed by room id. Corruption, naming the
// record, for a key of `pending` (and, in kEverything, of `rooms`) that belongs to no room of the
// building, and for a record of those (or a facts record) whose header or payload cannot be read.
Status ScanRoomWork(const Transaction& txn, const BuildingTables& t, const TraceConfig& config,
                    uint32_t room_count, std::vector<RoomWork>* rooms,
                    RoomWorkScope scope = RoomWorkScope::kEverything);

// What one room's record costs to read: its bytes as stored and its payload after LZ4 (the
// header's raw_size), from the header alone. NotFound: "room N does not exist".
struct RoomRecordSize {
  uint64_t stored_bytes = 0;
  uint64_t decoded_bytes = 0;
};
Status ReadRoomRecordSize(const Transaction& txn, const BuildingTables& t, uint32_t room,
                          RoomRecordSize* out);

}  // namespace cellar
