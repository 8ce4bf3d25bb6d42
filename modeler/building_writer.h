// BuildingWriter: writes a generated building room by room and keeps the running meta.
//
// Internal to the modeler. Rooms go to the database as soon as they are built, so a generator
// holds one room at a time; the counts, bounds and byte sizes of the BuildingMeta accumulate here
// and are written, with the views, by Finish().
//
// Writing a room is two steps: Prepare() validates it, encodes and compresses its record and keeps
// what the meta needs (counts, bounds), and may run on any thread; WritePrepared() stores records
// and adds to the meta. WriteRooms() runs the first step for several rooms at once on worker
// threads while the calling thread stores them in id order, a few consecutive rooms per
// transaction (a new transaction starts once the records of the current one pass
// kBatchRecordBytes, so the split, like the records, does not depend on the number of threads or
// on timing): the database file holds the same bytes whatever the number of threads.
//
// Thread safety: a BuildingWriter is used by one thread; Prepare() is a pure function.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "schema/building_db.h"
#include "schema/meta_records.h"
#include "schema/room.h"

namespace cellar {

// A room ready to be stored: its framed records (exactly what schema::WriteRoom stores) and the
// figures the BuildingMeta takes from it.
struct PreparedRoom {
  uint32_t id = 0;
  std::string name;
  FramedRoom framed;
  uint64_t surface_triangles = 0;
  std::vector<uint32_t> light_ids;
  bool has_vertices = false;
  Vec3d lo, hi;  // world bounds of the vertices
};

class BuildingWriter {
 public:
  // `total_rooms` is only reported to `progress`.
  BuildingWriter(BuildingDb* db, uint32_t total_rooms,
                 std::function<void(uint32_t, uint32_t)> progress);

  void set_total_rooms(uint32_t total) { total_rooms_ = total; }

  // Validates `room` and encodes it into *out. Thread-safe: touches neither the writer nor the
  // database.
  static Status Prepare(const Room& room, PreparedRoom* out);

  // Stores prepared rooms in one transaction (nothing of them when it fails). REQUIRES: rooms
  // come in id order 0, 1, 2, ... and their lights in building-wide id order.
  Status WritePrepared(const std::vector<PreparedRoom>& rooms);

  // Prepare() followed by WritePrepared(): one room, one transaction.
  Status WriteRoom(const Room& room);

  // WriteRooms() closes a transaction once its records add up to this many bytes.
  static constexpr uint64_t kBatchRecordBytes = uint64_t(8) << 20;

  // Writes rooms first_id .. first_id + count - 1: build(id, &room) makes each one, on `threads`
  // worker threads (1: on the calling thread, one room at a time); the calling thread writes them
  // in id order, kBatchRecordBytes per transaction. `threads` rooms are being built and at most
  // 2 * threads + 8 encoded ones wait at any time, so memory stays bounded by a few rooms (and a
  // transaction's worth of records) whatever the count. Stops at the first failure (of the room
  // with the lowest id, so the error does not depend on the threads) and returns it; the
  // transactions committed before it stay. REQUIRES: build is safe to call from several threads at
  // once.
  Status WriteRooms(uint32_t first_id, uint32_t count, int threads,
                    const std::function<Status(uint32_t id, Room* room)>& build);

  // Writes the BuildingMeta (with the counts gathered so far) and the views in one transaction.
  Status Finish(const std::string& generator, const std::string& generator_params, uint64_t seed,
                uint32_t floor_count, const std::vector<View>& views);

  uint32_t rooms_written() const { return meta_.room_count; }
  uint32_t lights_written() const { return meta_.light_count; }
  const BuildingMeta& meta() const { return meta_; }

 private:
  BuildingDb* db_;
  uint32_t total_rooms_;
  std::function<void(uint32_t, uint32_t)> progress_;
  BuildingMeta meta_;
  bool have_bounds_ = false;
};

}  // namespace cellar
