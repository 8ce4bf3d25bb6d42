// Direct irradiance at a surface point computed exactly, by shadow rays, instead of from the
// photon map: what `cellar probe --direct rays` reports as the direct part.
//
// The lights are those the renderer shades with, ReadRoomLights (render/room_lights.h): the
// room's own and those that reached it through portals. A point light of power Phi gives
// Phi / (4 pi) cos(theta) / d^2 when its shadow ray is free; a rectangular light of power Phi and
// area A (radiance Phi / (pi A), one-sided along Cross(edge_u, edge_v)) is integrated over an
// n x n grid of cell centres, (Phi / (pi n^2)) sum cos(theta) cos(theta') / d^2 (midpoint rule:
// exact in the limit, deterministic). A shadow ray
// that meets a portal continues in the neighbour room, which is loaded (geometry and the chosen
// acceleration structure) and kept for the next rays, from the room's entry point
// (accel/portal_entry.h: inside the room, the portal behind it); any other triangle occludes,
// except within 1 mm of the probed point (which may lie that far behind its own surface).
//
// Thread safety: not thread-safe (the loaded rooms are cached). Uses the caller's read
// transaction, which must outlive the DirectLightTracer.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "accel/room_accel.h"
#include "accel/room_accel_loader.h"
#include "engine/status.h"
#include "render/room_lights.h"
#include "schema/building_db.h"
#include "schema/vec.h"

namespace cellar {

class DirectLightTracer {
 public:
  // `rect_samples` n: a rectangular light is sampled at n x n points. REQUIRES: n >= 1.
  DirectLightTracer(const ReadTransaction& txn, const BuildingTables& tables, AccelKind accel,
                    uint32_t rect_samples);

  // Direct irradiance (W/m^2, RGB) at `point` (world coordinates) on a surface of unit `normal`
  // in room `room`. *shadow_rays (when not null) is increased by the ray segments cast.
  // Errors: loading a room (NotFound, a stale grid for --accel grid, storage errors).
  Status Irradiance(uint32_t room, Vec3d point, Vec3f normal, Vec3f* irradiance,
                    uint64_t* shadow_rays);

  // Rooms loaded so far (the probe's room and those shadow rays crossed into).
  size_t rooms_loaded() const { return rooms_.size(); }

 private:
  struct LoadedRoom {
    Room room;
    std::unique_ptr<RoomAccel> accel;
    std::vector<RoomLight> lights;  // ReadRoomLights
  };
  Status Load(uint32_t room, LoadedRoom** out);
  // Whether the segment from `from` to `to` (world) is free, starting in `room`.
  Status Visible(uint32_t room, Vec3d from, Vec3d to, bool* visible, uint64_t* rays);

  const ReadTransaction& txn_;
  const BuildingTables& tables_;
  AccelKind accel_;
  uint32_t rect_samples_;
  std::unique_ptr<RayDevice> device_;
  std::map<uint32_t, std::unique_ptr<LoadedRoom>> rooms_;
};

}  // namespace cellar
