// A plan view of a whole storey (`cellar render --plan-storey N`): straight down, orthographic,
// north (+y) up, the box of the storey's rooms filling the image.
//
// The renderer follows each ray from the camera's room, and an orthographic ray must start inside
// it (render/camera.h); a storey's rays start in many rooms. So each room of the storey (the
// rooms whose Room::floor is N) is rendered from its own plan camera (PlanCamera's: 1 cm under
// the top of its box) over the image's pixels that its box covers, on the image's own pixel
// grid, and each pixel of the image is taken from the room whose floor (render/work_plane.h's
// RoomFloor) lies under the pixel's centre; a pixel over no floor (outside the building, inside
// a wall) stays black. The result for a storey of one room whose box has the image's aspect is
// that room's plan view (`--plan ROOM`) bit for bit.
#pragma once

#include <cstdint>

#include "engine/status.h"
#include "render/renderer.h"
#include "schema/building_db.h"

namespace cellar {

// Renders storey `storey` (options.camera is ignored) into *image; *summary adds up the rooms'
// renders (rooms_seen and lights_sampled count per room, a room or light seen from two rooms
// twice). Errors: NotFound "storey N has no room (the building's storeys are 0 to M)"; the
// rooms' RenderImage errors.
Status RenderStoreyPlan(BuildingDb& db, uint32_t storey, const RenderOptions& options, Image* image,
                        RenderSummary* summary);

}  // namespace cellar
