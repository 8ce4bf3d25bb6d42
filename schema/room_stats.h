// A room's statistics record: counters of every tracer visit to the room (loads, paths, impacts,
// histograms, the photon flow to each neighbour), summed over visits, and its payload codec.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/bytes.h"
#include "engine/status.h"

namespace cellar {

// ---------------------------------------------------------------------------------------------
// stats: per-room counters, accumulated over every visit

inline constexpr int kBounceHistogramSize = 32;    // the last bin counts that many and more
inline constexpr int kPathHitsHistogramSize = 64;  // the last bin counts that many and more

struct NeighbourFlow {
  uint32_t room = 0;
  uint32_t reserved = 0;     // explicit padding: records never hold indeterminate bytes
  uint64_t photons_in = 0;   // photons that entered this room from `room`
  uint64_t photons_out = 0;  // photons that left this room for `room`
};
static_assert(sizeof(NeighbourFlow) == 24);

struct RoomStats {
  uint64_t loads = 0;  // room visits of the tracer
  // Visits that read the room from disk (the others found it in the room cache). Version 3;
  // older records read it as `loads` (there was no cache).
  uint64_t disk_loads = 0;
  uint64_t emitted_paths = 0;          // photons emitted by this room's lights
  uint64_t photons_in = 0;             // entered through portals
  uint64_t photons_out = 0;            // left through portals
  uint64_t impacts = 0;                // impacts stored in this room
  uint64_t absorbed_paths = 0;         // paths ended here by Russian roulette
  uint64_t escaped_paths = 0;          // paths that left the geometry (hit nothing)
  uint64_t capped_paths = 0;           // paths ended here by the reflection limit
  // Paths that left the building through an opening to the outside (MaterialKind::kOutside).
  // Version 4; older records read 0 (there were no such openings).
  uint64_t exited_paths = 0;
  double stored_power[3] = {0, 0, 0};  // sum of the stored impacts' power (before RGBE), watts
  uint64_t bounce_histogram[kBounceHistogramSize] = {};  // impacts by reflection count
  // Paths that ended in this room, by the number of surfaces they hit in all (mirrors included,
  // portals not): the paper's "reflected a minimum of 1 time, a maximum of 59 times". Version 2.
  uint64_t path_hits_histogram[kPathHitsHistogramSize] = {};
  std::vector<NeighbourFlow> neighbours;  // sorted by room

  NeighbourFlow& Neighbour(uint32_t room);  // finds or inserts, keeping the order
  void Add(const RoomStats& other);         // sums every counter (loads included)
};

void EncodeRoomStats(const RoomStats& s, std::string* out);
// `version` is the record's format version (1 has no path_hits_histogram, 1 and 2 no
// disk_loads, 1 to 3 no exited_paths).
Status DecodeRoomStats(ByteView payload, RoomStats* s, uint16_t version = 4);

}  // namespace cellar
