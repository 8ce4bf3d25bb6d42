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
#include <memory>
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

// A light placed in the frame of the room being shaded.
struct ShadingLight {
  uint32_t id = 0;  // building-wide: the random stream of its samples
  bool rect = false;
  Vec3f position;  // point: the point; rect: the corner
  Vec3f edge_u, edge_v;  // goniometric: its C0 axis and its aim (schema/room.h)
  Vec3f normal;  // rect: unit Cross(edge_u, edge_v), the side it emits to
  // Radiance at distance d from the light = scale * cos_surface * cos_light / d^2 (cos_light = 1
  // for a point): power / (4 pi) for a point (its intensity), power / pi for a rect (radiance
  // times area, with the area-sampling pdf 1 / area folded in); for a goniometric light cos_light
  // is its table's intensity toward the point and scale power / the table's total.
  Vec3f scale;
  std::shared_ptr<const IntensityTable> intensity;  // goniometric only (shared with its Light)
};

// `l` placed `offset` from its own room's origin (the frame of the room shaded).
ShadingLight PlaceLight(const Light& l, Vec3f offset);

// Sets *lights to the lights room `room_id` (`room`, as read from the same snapshot) is shaded
// with: its own lights in their order, then those ReadLightVisibility lists in its order, each
// light id once (its first occurrence kept).
// Errors: those of ReadLightVisibility (storage errors).
Status ReadRoomLights(const Transaction& txn, const BuildingTables& tables, uint32_t room_id,
                      const Room& room, std::vector<RoomLight>* lights);

}  // namespace cellar
