#include "accel/room_cache.h"

namespace cellar {

uint64_t LoadedRoomGeometry::Bytes() const {
  uint64_t b = sizeof(*this) + room.name.capacity();
  b += room.vertices.capacity() * sizeof(Vec3f);
  b += room.triangles.capacity() * sizeof(Triangle);
  b += room.triangle_material.capacity() * sizeof(uint16_t);
  b += room.materials.capacity() * sizeof(Material);
  for (const Material& m : room.materials) b += m.name.capacity();
  b += room.portals.capacity() * sizeof(Portal);
  b += room.lights.capacity() * sizeof(Light);
  if (accel) b += accel->MemoryBytes();
  return b;
}

std::shared_ptr<const LoadedRoomGeometry> RoomCache::Get(uint32_t room) {
  auto it = entries_.find(room);
  if (it == entries_.end()) {
    ++misses_;
    return nullptr;
  }
  ++hits_;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->loaded;
}

void RoomCache::Put(uint32_t room, std::shared_ptr<const LoadedRoomGeometry> loaded) {
  if (auto it = entries_.find(room); it != entries_.end()) {
    bytes_ -= it->second->bytes;
    lru_.erase(it->second);
    entries_.erase(it);
  }
  const uint64_t b = loaded ? loaded->Bytes() : 0;
  if (!loaded || b > budget_) return;
  while (bytes_ + b > budget_ && !lru_.empty()) {
    bytes_ -= lru_.back().bytes;
    entries_.erase(lru_.back().room);
    lru_.pop_back();
    ++evictions_;
  }
  lru_.push_front(Entry{room, b, std::move(loaded)});
  entries_[room] = lru_.begin();
  bytes_ += b;
}

}  // namespace cellar
