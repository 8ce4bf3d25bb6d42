// Keys of the building tables. Big-endian, so LMDB's byte order is (room id, sequence) order.
#pragma once

#include <cstdint>
#include <string>

#include "engine/bytes.h"
#include "engine/coding.h"

namespace cellar {

inline constexpr size_t kRoomKeySize = 4;
inline constexpr size_t kRoomSeqKeySize = 12;

// rooms, grids, maps, lightvis, stats: one record per room.
inline std::string RoomKey(uint32_t room) {
  std::string k;
  PutBigEndian32(&k, room);
  return k;
}

// maps: a room's caustic photon map, beside its global map (RoomKey) in the same table.
inline constexpr uint8_t kCausticMapKeySuffix = 1;
inline std::string CausticMapKey(uint32_t room) {
  std::string k = RoomKey(room);
  k.push_back(char(kCausticMapKeySuffix));
  return k;
}
inline bool ParseCausticMapKey(ByteView key, uint32_t* room) {
  if (key.size() != kRoomKeySize + 1 || key[kRoomKeySize] != kCausticMapKeySuffix) {
    return false;
  }
  *room = GetBigEndian32(key.data());
  return true;
}

// rooms: a room's facts (RoomFacts), beside its record (RoomKey) in the same table.
inline constexpr uint8_t kRoomFactsKeySuffix = 1;
inline std::string RoomFactsKey(uint32_t room) {
  std::string k = RoomKey(room);
  k.push_back(char(kRoomFactsKeySuffix));
  return k;
}
inline bool ParseRoomFactsKey(ByteView key, uint32_t* room) {
  if (key.size() != kRoomKeySize + 1 || key[kRoomKeySize] != kRoomFactsKeySuffix) return false;
  *room = GetBigEndian32(key.data());
  return true;
}

// pending, impacts, rays: many records per room, in sequence order.
inline std::string RoomSeqKey(uint32_t room, uint64_t seq) {
  std::string k;
  PutBigEndian32(&k, room);
  PutBigEndian64(&k, seq);
  return k;
}

// Returns false when `key` is not a room key.
inline bool ParseRoomKey(ByteView key, uint32_t* room) {
  if (key.size() != kRoomKeySize) return false;
  *room = GetBigEndian32(key.data());
  return true;
}
inline bool ParseRoomSeqKey(ByteView key, uint32_t* room, uint64_t* seq) {
  if (key.size() != kRoomSeqKeySize) return false;
  *room = GetBigEndian32(key.data());
  *seq = GetBigEndian64(key.data() + 4);
  return true;
}

// Fixed names in meta and run.
inline constexpr const char* kBuildingMetaKey = "building";
inline constexpr const char* kRunConfigKey = "trace-config";
// run: emission progress of one room's lights is under "emit/" + RoomKey(room).
// meta: named camera views under "view/" + name.
inline std::string ViewKey(const std::string& name) { return "view/" + name; }
inline std::string EmissionKey(uint32_t room) { return "emit/" + RoomKey(room); }

}  // namespace cellar
