// Stairwells: the flight of stairs from one stair room up into the stair room above it.
//
// A stairwell is a hole in the ceiling of the lower room and in the floor of the upper one,
// covered in both by the same portal triangles; the flight stands in the lower room and a railing
// guards the hole in the upper one. Flights alternate between two places (kStairwells[floor % 2])
// so that a room between two stairwells holds the top of one flight and the foot of the next.
//
// The geometry is given for a stair room whose min corner is at x = y = 0 and which spans at least
// 5 m along x and 7 m along y, its door in the east wall around y = 6; Shifted() places it in a
// stair room elsewhere.
#pragma once

#include "modeler/floor_space.h"
#include "modeler/palette.h"
#include "modeler/room_builder.h"

namespace cellar {

struct StairwellGeometry {
  double band_x0, band_x1;  // across the flight
  double foot_y;            // y of the first riser
  double direction;         // +1: the flight rises towards +y
  double hole_x0, hole_x1, hole_y0, hole_y1;

  // The same stairwell in a stair room whose min corner is at (x, y).
  StairwellGeometry Shifted(double x, double y) const {
    return {band_x0 + x, band_x1 + x, foot_y + y,  direction,
            hole_x0 + x, hole_x1 + x, hole_y0 + y, hole_y1 + y};
  }
};

inline constexpr double kStairStorey = 3.0;  // the flight climbs one 3 m storey
inline constexpr int kTreads = 13;           // 14 risers of 3/14 m; the last one is the upper floor
inline constexpr double kTreadRun = 0.27;
inline constexpr StairwellGeometry kStairwells[2] = {
    {0.2, 1.4, 2.0, +1, 0.15, 1.45, 3.0, 5.55},
    {1.8, 3.0, 5.6, -1, 1.75, 3.05, 2.05, 4.6},
};

// The flight of a stair room, solid treads from its floor, and a handrail on its open side that
// stops well below the stairwell portal. Occupies the flight's space in `space` and keeps its foot
// walkable.
void AddStairFlight(RoomBuilder& b, FloorSpace& space, const Palette& p, double floor_z,
                    const StairwellGeometry& s);

// Posts and rails around the stairwell in the floor of an upper stair room, 10 cm outside the
// hole, open on the side where the flight arrives; keeps that landing walkable.
void AddStairwellRailing(RoomBuilder& b, FloorSpace& space, const Palette& p, double floor_z,
                         const StairwellGeometry& s);

}  // namespace cellar
