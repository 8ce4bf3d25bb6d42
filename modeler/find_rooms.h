// Finding the rooms of a model that names none (ImportModel's case 3, `cellar import --rooms`):
// storeys from the model's floors, rooms from horizontal cuts of its geometry rasterized on a
// grid, doors and windows from where a low cut is open and a high cut is not.
//
// Method, per storey (a floor level: horizontal triangles within 5 cm of one height, with at
// least 1.8 m free above them, carrying 20% of the largest level's area and 2 m^2; levels closer
// than 1.8 m keep the larger):
//   - the HIGH cut, min(90% of the clear height, 2.3 m) above the floor (above door heads), and
//     the LOW cut, 1.1 m above it (through doors and windows), each marks the grid cells that a
//     sliced triangle's segment passes through (a 4-connected barrier);
//   - the free cells of the HIGH cut, 4-connected: the component touching the grid's border is
//     the outside; one not touching it is a room when it is 0.6 m wide or more (a solid wall's
//     core between its two faces, a cavity between two walls are not: counted in the storey's
//     line) and at least 1 m^2 (smaller ones are reported);
//   - cells free in the LOW cut and in no room or outside, 4-connected, touching two regions
//     along 0.3 m or more each: a door (two rooms: a portal) or a window (a room and the outside:
//     a kOutside opening; an outer door when its sill is the floor), its sill and head the median
//     first hits of vertical rays from the LOW cut over its cells.
// The grid runs along the walls: the direction of the structure's vertical faces (modulo a
// quarter turn, the peak of their area-weighted histogram) turns the model before the cuts and
// the rooms back after; walls of other directions become staircases of cells, on which a door
// is covered along its main direction only (the risers stay wall). Cell boundaries lie half a
// cell off the model's extremes, so faces drawn to round measures lie mid-cell.
// A room's shell is the outline of its cells: floor and ceiling at the median first hits of
// vertical rays from its cells (down from the LOW cut, up from the HIGH cut), the floor and
// ceiling cut into the rectangles of the grid made by the outline's corners and the ends of its
// openings, the walls split at every sill and head of the room, so that every edge is shared by
// exactly two triangles without T-junction splitting (diagonal contacts of cells are removed
// first). Walls lie within one cell of the model's faces (the cells the faces pass through are
// not the room's).
// Furniture: model triangles between a room's floor and ceiling whose centre lies in a cell of
// the room with its eight neighbours (not on a wall), horizontal ones within 5 cm of the floor or
// ceiling excepted (the model's own floor and ceiling).
// Cost: the grid (area / cell^2 bytes a few times over per storey) and a pass over the triangles
// per cut; vertical rays test the triangles of one 0.5 m bucket.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "schema/vec.h"

namespace cellar {

struct FoundTri {
  enum class Kind : uint8_t { kFloor, kWall, kCeiling, kPortal, kWindow };
  Vec3d p[3];  // facing into the room
  Kind kind = Kind::kWall;
  int32_t to = -1;  // kPortal: the index of the room behind it
};

struct FoundRoom {
  std::string name;  // "S<storey> room <k>", k from 1 in the order of the grid's rows (y, x)
  uint32_t storey = 0;
  double area = 0;  // of its cells, m^2
  Vec3d lo, hi;
  std::vector<FoundTri> shell;
  std::vector<uint32_t> furniture;  // indices of the input triangles
};

struct FoundBuilding {
  std::vector<FoundRoom> rooms;
  uint32_t storeys = 0, doors = 0, windows = 0, outer_doors = 0;
  std::vector<std::string> lines;     // per storey: its height, rooms and areas, openings
  std::vector<std::string> problems;  // what was found and not used
};

// What a triangle of the model is to the finder: structure (walls, slabs: both cuts and the
// vertical rays see it), an opening element (a door or window of the model: the high cut sees it,
// so that a window reaching above the cut still closes the envelope there; the low cut and the
// rays do not, so the opening is open), or other (furniture only).
enum class FindPart : uint8_t { kOther, kStructure, kOpening };

// `tris` holds three corners per triangle (z up, metres), `parts` one entry per triangle; every
// triangle may become furniture. `cell` > 0 metres.
void FindRooms(const std::vector<Vec3d>& tris, const std::vector<FindPart>& parts, double cell,
               FoundBuilding* out);

}  // namespace cellar
