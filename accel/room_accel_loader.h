// How a room's acceleration structure gets into memory, whichever kind the user chose.
//
// embree: the BVH is built from the room's triangles at every load. grid: the room's uniform grid
// (accel/uniform_grid.h) is read from the `grids` table, where BuildGrids put it once after the
// building was generated; loading decodes it and never rebuilds. A grid that does not match its
// room is refused with an error naming the room and `cellar reindex`, never traversed.
//
// Thread safety: LoadRoomAccel may run on several threads with distinct transactions; BuildGrids
// takes the database's write transactions (REQUIRES: this process holds no other transaction on
// the database, as Environment::Update).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "accel/room_accel.h"
#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

enum class AccelKind : uint8_t {
  kEmbree = 0,  // Embree 3 BVH, built at load
  kGrid = 1,    // the paper's uniform grid, stored
};

const char* AccelKindName(AccelKind kind);  // "embree", "grid"
// InvalidArgument "--accel takes embree or grid, not 'x'" for anything else.
Status ParseAccelKind(const std::string& name, AccelKind* kind);

// The acceleration structure of `room` (already read from `txn`). For kGrid: NotFound "room N has
// no grid: run `cellar reindex DB`" when absent; the record's own errors (checksum, version)
// and a mismatch with the room come back naming the room. A grid reads the room's vertex and
// triangle arrays in place (UniformGridAccel::Create): for kGrid, `room` outlives *out and its
// geometry is not modified while *out lives; an Embree BVH has copies of its own.
Status LoadRoomAccel(AccelKind kind, RayDevice& device, const Transaction& txn,
                     const BuildingTables& tables, const Room& room,
                     std::unique_ptr<RoomAccel>* out);

// The same, for a room that outlives the structure (a room cache entry, a tracer's visit): the
// Embree BVH reads the room's vertex and index arrays in place (EmbreeRoomAccel::BuildSharing).
// `build` chooses Embree's builder (a grid is read, never built). REQUIRES: *room outlives *out
// and its geometry is not modified while *out lives.
Status LoadRoomAccelSharing(AccelKind kind, RayDevice& device, const Transaction& txn,
                            const BuildingTables& tables, Room* room,
                            std::unique_ptr<RoomAccel>* out,
                            BvhBuild build = BvhBuild::kFastTraversal);

// The uniform grid of `room` from its record `framed` (a value of `grids` read by the caller,
// named `where`; a view into the map must stay valid during the call; empty: the room has no
// grid record), with LoadRoomAccel's errors: NotFound, the record's own naming the room, and a
// mismatch with the room. Thread-safe for distinct rooms. REQUIRES: `room` outlives *out and its
// geometry is not modified while *out lives (the grid reads it in place). With `validated`
// (optional), `room` was decoded from the room record whose checksum is `room_checksum`: a grid
// record already found to match that room record is not checked against it again
// (ValidatedRooms::ContainsGrid), and one that matches is listed.
Status LoadGridFromRecord(ByteView framed, const std::string& where, const Room& room,
                          std::unique_ptr<RoomAccel>* out, ValidatedRooms* validated = nullptr,
                          uint64_t room_checksum = 0);

struct GridBuildSummary {
  uint32_t rooms = 0;
  uint64_t cells = 0;
  uint64_t triangle_references = 0;  // triangle indices over every cell
  uint64_t stored_bytes = 0;         // framed, LZ4-compressed records in `grids`
  double seconds = 0;
};

// Builds the uniform grid of every room and stores it in `grids`, replacing what was there. Rooms
// go in batches (at most 64 rooms or about 4 M triangles): each batch is read in one read
// transaction, built on every core (TBB) and written in one write transaction; progress(done,
// total) after each batch. The stored bytes do not depend on the batching or the thread count.
Status BuildGrids(BuildingDb& db, const std::function<void(uint32_t, uint32_t)>& progress,
                  GridBuildSummary* summary = nullptr);

}  // namespace cellar
