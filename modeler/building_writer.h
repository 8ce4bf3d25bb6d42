// BuildingWriter: writes a generated building room by room and keeps the running meta.
//
// Internal to the modeler. Each room goes to the database in its own write transaction as soon as
// it is built, so a generator holds one room at a time; the counts, bounds and byte sizes of the
// BuildingMeta accumulate here and are written, with the views, by Finish().
//
// Thread safety: used by one thread.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "schema/building_db.h"
#include "schema/records.h"

namespace cellar {

class BuildingWriter {
 public:
  // `total_rooms` is only reported to `progress`.
  BuildingWriter(BuildingDb* db, uint32_t total_rooms,
                 std::function<void(uint32_t, uint32_t)> progress);

  void set_total_rooms(uint32_t total) { total_rooms_ = total; }

  // Validates `room` and writes it. REQUIRES: rooms come in id order 0, 1, 2, ...
  Status WriteRoom(const Room& room);

  // Writes the BuildingMeta (with the counts gathered so far) and the views in one transaction.
  Status Finish(const std::string& generator, const std::string& generator_params, uint64_t seed,
                uint32_t floor_count, const std::vector<View>& views);

  uint32_t rooms_written() const { return meta_.room_count; }
  uint32_t lights_written() const { return meta_.light_count; }

 private:
  BuildingDb* db_;
  uint32_t total_rooms_;
  std::function<void(uint32_t, uint32_t)> progress_;
  BuildingMeta meta_;
  bool have_bounds_ = false;
};

}  // namespace cellar
