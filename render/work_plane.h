// A room's work plane, the grid of points on it, and the illuminance figures EN 12464-1 asks of
// it (mean, minimum, maximum, uniformity Emin / Emean): the library side of `cellar report`.
//
// The floor: a room's surface triangles that are horizontal (|normal z| > 0.999) at its floor
// level: of the horizontal levels (kFloorTolerance wide) in the lower half of the room's height,
// the one of largest area (not the lowest vertex's: a piece reaching below the floor would make
// the floor a sliver). Its area is theirs. The work plane lies
// `height` above the floor, facing up. Its grid divides the floor triangles' bounding box
// (x, y) evenly into nx x ny cells, each side at most `max_spacing` (nx = ceil(width /
// max_spacing)); a point at a cell's centre belongs to the grid when it lies over a floor
// triangle (so an L-shaped room keeps its own cells only). The points are ordered row by row,
// y outer and x inner, as `cellar probe --plane` orders its own.
//
// Illuminance at the points is the work-plane probe's (ProbeRoom, render/probe.h: points in free
// space, the direct part by shadow rays and the indirect part gathered, through portals), in lux:
// 683 * (0.2126 R + 0.7152 G + 0.0722 B) of the irradiance (Illuminance, render/irradiance.h).
// A point the probe marks (inside furniture) is left out and counted.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/status.h"
#include "render/false_colour.h"
#include "render/probe.h"
#include "schema/building_db.h"
#include "schema/room.h"

namespace cellar {

inline constexpr double kFloorTolerance = 0.01;  // metres

// A room's floor (see the file comment) in world coordinates.
struct RoomFloor {
  struct Triangle2 {
    double ax, ay, bx, by, cx, cy;  // world x, y
  };
  std::vector<Triangle2> triangles;  // empty: the room has no floor
  double z = 0;                      // world height of the floor level
  double area = 0;                   // m^2
  // Whether (x, y) lies over a floor triangle (edges included).
  bool Covers(double x, double y) const;
};
RoomFloor FloorOf(const Room& room);

struct WorkPlaneOptions {
  double height = 0.8;       // metres above the floor
  double max_spacing = 0.5;  // metres, the largest side of a grid cell
  // Points nearer than this to the floor's outline are left out of the grid: EN 12464-1's band
  // along the walls, 0.5 m where the task area is not known. 0 keeps the whole floor. A point is
  // kept when the circle of this radius around it, checked in 32 directions, lies over the floor.
  double wall_band = 0;
};

struct WorkPlaneGrid {
  double floor_area = 0;    // m^2, the floor triangles' area
  bool has_floor = false;   // false: no horizontal triangle at the room's lowest level
  Vec3d lo, hi;             // world: the floor triangles' box (lo.z = hi.z = floor level)
  double z = 0;             // world height of the work plane
  uint32_t nx = 0, ny = 0;  // cells
  double spacing_x = 0, spacing_y = 0;
  std::vector<ProbePoint> points;  // world, normal +z
  std::vector<uint32_t> cells;     // points[i]'s cell, iy * nx + ix
};

// The grid of `room` (see the file comment). InvalidArgument "room N 'NAME': a grid of NX x NY
// cells is more than M points; give a larger spacing" when nx * ny exceeds kMaxWorkPlanePoints,
// or for a height or spacing that is not a positive finite number, or a wall band that is
// negative. A room without a floor gets
// has_floor false and no points.
inline constexpr uint64_t kMaxWorkPlanePoints = 1'000'000;
Status MakeWorkPlaneGrid(const Room& room, const WorkPlaneOptions& options, WorkPlaneGrid* grid);

struct IlluminanceStats {
  uint64_t points = 0;  // values summarised
  double mean = 0, min = 0, max = 0;
  double uniformity = 0;  // min / mean; 0 when the mean is 0 or there is no value
};

// Mean, minimum, maximum and uniformity of `lux` (all zero for no value).
IlluminanceStats SummariseIlluminance(const std::vector<double>& lux);

struct RoomIlluminance {
  uint32_t room = 0;
  std::string name;
  uint32_t storey = 0;  // Room::floor
  WorkPlaneGrid grid;
  std::vector<double> lux;  // per grid point; NaN for a point the probe marked
  uint64_t excluded = 0;    // points the probe marked (inside a solid, outside the room)
  IlluminanceStats stats;   // over the points not excluded
};

// Reads room `room`, makes its grid and probes it (options.mark_bad_points is set). Errors:
// MakeWorkPlaneGrid's and ProbeRoom's (no photon map, unfinished trace without preview, storage).
Status ComputeRoomIlluminance(BuildingDb& db, uint32_t room, const WorkPlaneOptions& plane,
                              const ProbeOptions& probe, RoomIlluminance* out);

// A storey's illuminance map (`cellar report --plan-dir`): every room's grid cells filled with
// the colour of their point's lux on `scale`, north (+y) up, `pixels_per_metre`, over the box of
// the rooms' floors; cells of excluded points grey, everything else white; the legend at the
// right (DrawFalseColour). Rooms without points add nothing. REQUIRES: some room has a floor.
void DrawIlluminancePlan(const std::vector<const RoomIlluminance*>& rooms,
                         const FalseColourScale& scale, double pixels_per_metre, Rgb8Image* out);

// The pixels per metre DrawIlluminancePlan is given for a storey whose floors span `extent`
// metres (the larger side): 50, or fewer so that the map is at most 1000 pixels across.
double PlanPixelsPerMetre(double extent);

}  // namespace cellar
