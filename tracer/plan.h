// ScenePlan: which effects a building calls for, computed from its rooms before anything is traced.
//
// The plan is what `cellar plan DB` prints and what the tracer, the map builder and the renderer
// follow: photons are emitted only by lights of non-zero power, so a room that no such light can
// reach through the portal graph is never loaded; mirror handling is switched off in rooms without
// mirrors; a caustic photon map is possible only where a light reaches a mirror; a building whose
// albedos are all zero has no indirect light at all.
//
// The plan is conservative: it over-approximates what light can do from the portal graph alone
// (no geometry), so a room it calls unreached, unlit or mirror-free is exactly that, while a room
// it calls reached may still end up receiving no photon (a closed door in the geometry, a light
// facing a wall). What the trace actually produced is in the statistics and the impact flags.
//
// Cost: each room's facts record (RoomFacts: a few dozen bytes, written beside the room's record
// by generate), in id order; the geometry is not read. A room without facts (a database
// generated before they existed) is decoded by ReadRoom instead (LZ4, then validation of every
// triangle), one room at a time. ScenePlan::decoded_rooms, decoded_bytes and seconds say what
// that cost; docs/architecture.md quotes the figures.
//
// Thread safety: ComputeScenePlan only reads (one read transaction); it may run beside a trace.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

// What one room calls for.
struct RoomPlan {
  uint32_t id = 0;
  std::string name;
  uint32_t lights = 0;           // lights in the room
  uint32_t emitting_lights = 0;  // of which have a non-zero power
  uint32_t portals = 0;
  // Triangles whose material is a mirror (MaterialKind::kMirror, any reflectance).
  uint64_t mirror_triangles = 0;
  // Some surface triangle has a material that reflects (largest albedo component > 0).
  bool reflects = false;
  // Light can arrive: the room is connected through portals to a room with an emitting light
  // (itself included). An unreached room is never loaded by the tracer.
  bool reached = false;
  // Reached and holds a mirror of non-zero reflectance: photons may leave it on a specular path.
  bool specular_source = false;
  // Connected through portals to a specular source (itself included): caustic photons (light, one
  // or more mirror reflections, then a diffuse surface) may land here.
  bool may_receive_caustics = false;
};

struct ScenePlan {
  std::vector<RoomPlan> rooms;  // indexed by room id
  uint32_t light_count = 0;
  uint32_t emitting_light_count = 0;
  uint32_t reached_rooms = 0;
  uint32_t mirror_rooms = 0;           // rooms with a mirror triangle
  uint32_t specular_source_rooms = 0;  // reached rooms with a reflecting mirror
  uint32_t caustic_rooms = 0;          // rooms that may receive caustic photons
  uint32_t reflecting_rooms = 0;       // reached rooms whose surfaces reflect
  // Some reached room reflects light: the scene has indirect light. False when every albedo (of
  // the rooms light reaches) is zero: photons are absorbed at their first hit and the renderer
  // needs no indirect gather.
  bool indirect = false;
  // What reading the rooms cost.
  uint32_t decoded_rooms = 0;     // rooms without a facts record, decoded instead
  uint64_t decoded_bytes = 0;     // their payloads after LZ4 (what ReadRoom decoded)
  uint64_t compressed_bytes = 0;  // and as stored
  double seconds = 0;
};

// Reads every room of `db` once, in id order (one in memory at a time), and fills *plan.
// Errors: a room that cannot be read or decoded, and Corruption for a portal to a room that does
// not exist or to the room itself (naming both rooms).
Status ComputeScenePlan(BuildingDb& db, ScenePlan* plan);
// The same inside a caller's transaction (which must stay open until it returns).
Status ComputeScenePlan(const Transaction& txn, const BuildingTables& tables, uint32_t room_count,
                        ScenePlan* plan);

// Per-room facts that only need the room itself (the tracer computes them at each load).
bool RoomHasMirrors(const Room& room);  // some triangle's material is a mirror
bool RoomHasOutside(const Room& room);  // some material is an opening to the outside

}  // namespace cellar
