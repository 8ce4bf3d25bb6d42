// Where a ray that crossed a portal starts in the room behind it: a photon of the tracer, a
// camera or shadow ray of the renderer, each handed over with its crossing point in world
// coordinates.
//
// It lives here because the tracer and the renderer both need it and may not depend on each
// other, and because it is part of casting rays in one room; it reads only the Room record's
// geometry (no Embree), but schema/ holds records and their storage, not geometry queries.
//
// Thread safety: a pure function of its arguments.
#pragma once

#include <cstdint>

#include "schema/room.h"
#include "schema/vec.h"

namespace cellar {

// Where a ray that crossed a portal from room `from` starts in `room`: `local` (the crossing
// point in this room's frame, in double) moved onto the nearest triangle of this room's portals
// back to `from`, at least `inset` inside the triangle's edges, and then `inset` off its plane on
// the side `dir` heads to. The crossing point itself may lie, by the rounding of the ray's hit
// point in the other room's frame and of the conversion into this one (up to 1.5e-5 m in a room
// 157 m long), just beyond the portal's edge, on the other side of its plane or below the floor
// under a door; from there a ray heading into the room meets the back of the wall around the
// portal, or nothing at all. From the entry point it meets only this room's surfaces (cast it
// with t_near = 0), and the portal back is behind it: nothing is skipped but a surface parallel
// to the portal within `inset` of it. The point is off the ray's line, a few `inset` from `local`
// (inset / sin(half the angle) near a corner of a triangle): a caller bounding a segment (a shadow
// ray's way to its light) subtracts the distance its start moved along `dir`.
// A room without a portal back to `from` (which `cellar verify` reports) keeps `local`.
// REQUIRES: `room` is valid (Room::Validate); inset > 0. Allocates nothing: the cost is one
// closest-point test per triangle of the portals back to `from` (two for a door).
Vec3f PortalEntryPoint(const Room& room, uint32_t from, Vec3d local, Vec3f dir, float inset);

// The same start, kept on the ray's own line when the line allows it: the point of the line
// `inset` past the portal's plane, when it lies over PortalEntryPoint's inset triangle and at most
// 4 `inset` along the ray (a ray crossing well inside the portal, not grazing it). Otherwise
// PortalEntryPoint. The renderer's camera rays use it: a ray that stays on its line sees what it
// would see through the opening itself, so a closed portal renders as the opening it stands for
// (to float rounding); off its line by up to `inset`, a hit on a surface lit at a grazing angle
// moved enough to change its radiance by 0.5%. A ray kept on its line may skip a surface within
// 4 `inset` along it, but only one closer to the portal's plane than `inset`.
Vec3f PortalEntryOnRay(const Room& room, uint32_t from, Vec3d local, Vec3f dir, float inset);

}  // namespace cellar
