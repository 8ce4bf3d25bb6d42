// RoomCache: loaded rooms (geometry and acceleration structure) kept in memory between visits
// under a byte budget, the least recently used evicted first. This is the paper's future work
// ("for rooms with less furniture, it would be possible to cache several rooms"); a budget of 0
// keeps nothing, which is the paper's one-room-in-memory behaviour.
//
// Entries are shared: a room evicted while a visit still uses it lives until that visit drops it.
// Bytes are the Room's vectors (capacity) plus RoomAccel::MemoryBytes().
//
// Thread safety: none; one RoomCache belongs to one scheduler thread. The LoadedRoomGeometry it
// hands out is immutable and may be read by any number of threads.
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <unordered_map>

#include "accel/room_accel.h"
#include "accel/room_accel_loader.h"
#include "schema/room.h"

namespace cellar {

struct LoadedRoomGeometry {
  Room room;
  // Declared after `room`, so destroyed first: an Embree BVH built by BuildSharing reads the
  // room's arrays in place.
  std::unique_ptr<RoomAccel> accel;
  AccelKind kind = AccelKind::kEmbree;        // what `accel` is
  BvhBuild build = BvhBuild::kFastTraversal;  // how an Embree `accel` was built
  // The checksum of the room record `room` was decoded from (ValidatedRooms::AddGrid).
  uint64_t record_checksum = 0;
  // Takes `other`'s room and the checksum that identifies it, not its structure.
  void CopyRoomOf(const LoadedRoomGeometry& other) {
    room = other.room;
    record_checksum = other.record_checksum;
  }
  // Memory held: the room's arrays and strings, and the acceleration structure.
  uint64_t Bytes() const;
};

class RoomCache {
 public:
  explicit RoomCache(uint64_t budget_bytes) : budget_(budget_bytes) {}

  // The cached room, now the most recently used; null when absent.
  std::shared_ptr<const LoadedRoomGeometry> Get(uint32_t room);
  // Whether `room` is cached; changes neither the order nor the counters.
  bool Contains(uint32_t room) const { return entries_.count(room) != 0; }
  // Keeps `loaded` as the most recently used room, evicting others until the total fits the
  // budget. A room larger than the whole budget is not kept.
  void Put(uint32_t room, std::shared_ptr<const LoadedRoomGeometry> loaded);

  uint64_t budget() const { return budget_; }
  uint64_t bytes() const { return bytes_; }
  size_t size() const { return entries_.size(); }
  uint64_t hits() const { return hits_; }
  uint64_t misses() const { return misses_; }
  uint64_t evictions() const { return evictions_; }

 private:
  struct Entry {
    uint32_t room;
    uint64_t bytes;
    std::shared_ptr<const LoadedRoomGeometry> loaded;
  };
  uint64_t budget_;
  uint64_t bytes_ = 0;
  uint64_t hits_ = 0, misses_ = 0, evictions_ = 0;
  std::list<Entry> lru_;  // most recently used first
  std::unordered_map<uint32_t, std::list<Entry>::iterator> entries_;
};

}  // namespace cellar
