// The lights a room is shaded with: one list for the renderer and for DirectLightTracer.
//
// A room is lit by its own lights and by the lights whose unreflected photons reached it through
// a portal (the light visibility the tracer records, ReadLightVisibility). A shadow ray toward one
// of the latter crosses the portals between, at most kMaxShadowCrossings of them.
//
// Thread safety: a function of the transaction's snapshot; safe to call from several threads, each
// with its own transaction.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/status.h"
#include "schema/building_db.h"
#include "schema/vec.h"

namespace cellar {

// A shadow ray crosses at most this many portals; the light of one that would cross more counts
// as occluded. A shadow ray's segment is finite, so this only guards against a degenerate
// building whose portals keep handing the ray back and forth.
inline constexpr uint32_t kMaxShadowCrossings = 1024;

struct RoomLight {
  Light light;   // its position and edges relative to `origin`
  Vec3d origin;  // the world origin of the light's own room
};

// Sets *lights to the lights room `room_id` (`room`, as read from the same snapshot) is shaded
// with: its own lights in their order, then those ReadLightVisibility lists in its order, each
// light id once (its first occurrence kept).
// Errors: those of ReadLightVisibility (storage errors).
Status ReadRoomLights(const Transaction& txn, const BuildingTables& tables, uint32_t room_id,
                      const Room& room, std::vector<RoomLight>* lights);

}  // namespace cellar
