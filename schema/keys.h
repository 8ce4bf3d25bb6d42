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

// A second record of a room, beside its first (RoomKey) in the same table: the room key and one
// suffix byte, so it sorts right after the room's own key.
inline std::string RoomKeyWithSuffix(uint32_t room, uint8_t suffix) {
  std::string k = RoomKey(room);
  k.push_back(char(suffix));
  return k;
}
inline bool ParseRoomKeyWithSuffix(ByteView key, uint8_t suffix, uint32_t* room) {
  if (key.size() != kRoomKeySize + 1 || key[kRoomKeySize] != suffix) return false;
  *room = GetBigEndian32(key.data());
  return true;
}

// maps: a room's caustic photon map, beside its global map.
inline constexpr uint8_t kCausticMapKeySuffix = 1;
inline std::string CausticMapKey(uint32_t room) {
  return RoomKeyWithSuffix(room, kCausticMapKeySuffix);
}
inline bool ParseCausticMapKey(ByteView key, uint32_t* room) {
  return ParseRoomKeyWithSuffix(key, kCausticMapKeySuffix, room);
}

// maps: the chunks of a map too large for one record (schema/photon_map_record.h): the room key,
// a suffix byte (kMapChunkKeySuffix for the global map's chunks, one more for the caustic map's)
// and the chunk's index, big-endian: a room's chunks sort after its maps, in index order.
inline constexpr uint8_t kMapChunkKeySuffix = 2;
inline std::string MapChunkPrefix(uint32_t room, bool caustic) {
  return RoomKeyWithSuffix(room, uint8_t(kMapChunkKeySuffix + (caustic ? 1 : 0)));
}
inline std::string MapChunkKey(uint32_t room, bool caustic, uint32_t chunk) {
  std::string k = MapChunkPrefix(room, caustic);
  PutBigEndian32(&k, chunk);
  return k;
}
inline bool ParseMapChunkKey(ByteView key, uint32_t* room, bool* caustic, uint32_t* chunk) {
  if (key.size() != kRoomKeySize + 5) return false;
  const uint8_t suffix = key[kRoomKeySize];
  if (suffix != kMapChunkKeySuffix && suffix != kMapChunkKeySuffix + 1) return false;
  *room = GetBigEndian32(key.data());
  *caustic = suffix != kMapChunkKeySuffix;
  *chunk = GetBigEndian32(key.data() + kRoomKeySize + 1);
  return true;
}

// rooms: a room's facts (RoomFacts), beside its record.
inline constexpr uint8_t kRoomFactsKeySuffix = 1;
inline std::string RoomFactsKey(uint32_t room) {
  return RoomKeyWithSuffix(room, kRoomFactsKeySuffix);
}
inline bool ParseRoomFactsKey(ByteView key, uint32_t* room) {
  return ParseRoomKeyWithSuffix(key, kRoomFactsKeySuffix, room);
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
inline constexpr const char* kLightRayProgressKey = "lightrays";
// run: emission progress of one room's lights is under "emit/" + RoomKey(room).
// meta: named camera views under "view/" + name.
inline std::string ViewKey(const std::string& name) { return "view/" + name; }
inline std::string EmissionKey(uint32_t room) { return "emit/" + RoomKey(room); }

}  // namespace cellar
