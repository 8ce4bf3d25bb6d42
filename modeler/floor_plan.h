// FloorPlan and StackedPlan: buildings of box rooms on stacked floors, as the zbuilding, octagon
// and tower presets describe themselves.
//
// A FloorPlan lists the rooms of one floor (boxes in floor-local coordinates, z from 0 to the
// storey height), the doors between them, their ceiling lights and their triangle budgets. A
// StackedPlan puts floors on top of each other: floor 0 follows `ground`, every other floor
// `upper`, and the stair rooms of one floor (those with the same stair core) open into the ones
// above through stairwell portals. Room ids run floor by floor, in plan order inside a floor, and
// light ids likewise, so the id of any room or light follows from the plan alone: BuildPlannedRoom
// builds room `id` without building any other, which lets generation stream rooms (and build
// several at once) while holding one floor's plan, never a floor's geometry.
//
// Thread safety: plans are values; BuildPlannedRoom may run on several threads on one plan.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/status.h"
#include "modeler/floor_space.h"
#include "modeler/furniture.h"
#include "schema/meta_records.h"
#include "schema/room.h"
#include "schema/vec.h"

namespace cellar {

// What a room is for: decides its floor covering and its furniture.
enum class RoomUse : uint8_t {
  kOffice,
  kCorridor,
  kStairs,
  kLibrary,
  kConference,
  kArchive,
  kLounge,
};

// A 1.2 x 0.6 m panel 1 cm below the ceiling, centred at (x, y) (floor-local), its long side
// along x, or along y when `along_y`.
struct CeilingLight {
  double x = 0, y = 0;
  bool along_y = false;
};

struct PlannedRoom {
  std::string name;
  RoomUse use = RoomUse::kOffice;
  Vec3d lo, hi;  // floor-local: z runs from 0 to the storey height
  std::vector<CeilingLight> lights;
  uint64_t target = 0;  // triangle budget, walls and lights included
  bool mirror = false;
  // The default view looks at the door in this room's north wall centred at this x: the wall on
  // either side of that door is furnished first.
  std::optional<double> showcase_door_x;
  // Stair rooms: the stair core they belong to (the same number on every floor), or -1. A stair
  // room spans at least 5 x 7 m and holds its flight in its west part (see stairwell.h).
  int stair_core = -1;

  double Area() const { return (hi.x - lo.x) * (hi.y - lo.y); }
};

// A door in the wall shared by rooms a and b: the plane p[axis] == plane (axis 0 or 1), spanning
// [u0, u1] along the wall and [0, height] above the floor.
struct PlannedDoor {
  uint32_t a = 0, b = 0;
  int axis = -1;  // -1: the rooms share no wall wide enough (reported by Check)
  double plane = 0, u0 = 0, u1 = 0, height = 0;
};

class FloorPlan {
 public:
  // Appends a room and returns its index on the floor.
  uint32_t AddRoom(PlannedRoom room);

  // A door `width` wide and `height` tall between rooms a and b, in the wall they share, centred
  // at `centre` along it (x for a wall of constant y, y for a wall of constant x; by default the
  // middle of the stretch they share). A door that does not fit that stretch, 15 cm from its ends,
  // is kept as invalid and reported by Check().
  void AddDoor(uint32_t a, uint32_t b, double width, double height,
               std::optional<double> centre = std::nullopt);

  // Rooms side by side: `count` equal rooms from `from` to `to` along `axis` (0: x, 1: y),
  // between `cross0` and `cross1` across it, named prefix + " 1", " 2", ...; each has a 1 m door
  // to `corridor` and `lights` ceiling panels. Returns their indices.
  std::vector<uint32_t> AddRow(const std::string& prefix, RoomUse use, int axis, double from,
                               double to, int count, double cross0, double cross1,
                               uint32_t corridor, int lights, double storey);

  // Checks that rooms do not overlap, doors are valid, lights hang inside their rooms and every
  // room can be reached from room 0 through doors. `what` names the plan in the message.
  Status Check(const std::string& what) const;

  const std::vector<PlannedRoom>& rooms() const { return rooms_; }
  std::vector<PlannedRoom>& mutable_rooms() { return rooms_; }
  const std::vector<PlannedDoor>& doors() const { return doors_; }
  uint32_t light_count() const;
  // Lights of rooms 0 .. room-1.
  uint32_t LightsBefore(uint32_t room) const;
  uint64_t PlannedTriangles() const;
  // The room of stair core `core`, or -1.
  int StairRoom(int core) const;

 private:
  std::vector<PlannedRoom> rooms_;
  std::vector<PlannedDoor> doors_;
};

// `n` panels spread evenly along the longer side of the box [lo, hi] (floor-local), in a row down
// its middle, or in two rows when `two_rows`; the panels' long side runs across the row.
std::vector<CeilingLight> LightsInRow(Vec3d lo, Vec3d hi, int n, bool two_rows = false);

// nx x ny panels on a regular grid over the box [lo, hi] (floor-local), long side along x.
std::vector<CeilingLight> LightsInGrid(Vec3d lo, Vec3d hi, int nx, int ny);

struct StackedPlan {
  std::string preset;  // names the plan in messages
  double storey = 3.0;
  uint32_t floors = 1;
  FloorPlan ground;  // floor 0
  FloorPlan upper;   // floors 1 .. floors-1
  // Shelves of the budget top-up (see RoomFurnisher::TopUp).
  BookshelfSpec office_shelf{1.0, 0.34, 2.2, 6, 0};
  BookshelfSpec library_shelf{1.0, 0.34, 2.2, 6, 0};
  // The database bytes one triangle takes (LZ4 room records and LMDB pages), measured on a few
  // floors of the preset: the size estimate that generation checks against the free disk space.
  double bytes_per_triangle = 3.0;
  // Views of floor 0, in world coordinates; View::room is the room's id (== its index on floor 0).
  std::vector<View> views;
  // Lines of sight of the views, kept free of furniture: (room id on floor 0, world box).
  std::vector<std::pair<uint32_t, Box3>> view_zones;

  const FloorPlan& PlanOf(uint32_t floor) const { return floor == 0 ? ground : upper; }
  uint32_t FirstRoomOf(uint32_t floor) const;
  uint32_t FirstLightOf(uint32_t floor) const;
  uint32_t room_count() const { return FirstRoomOf(floors); }
  uint32_t light_count() const { return FirstLightOf(floors); }
  uint64_t PlannedTriangles() const;
  // The floor of room `id` and its index on that floor. REQUIRES: id < room_count().
  void Locate(uint32_t id, uint32_t* floor, uint32_t* index) const;
  // Both floor plans, stair cores matching between them.
  Status Check() const;
};

// Builds room `id` of the plan: shell with door and stairwell portals, ceiling lights, stairs,
// furniture up to the room's budget (placed from the stream SplitMix64::ForStream(seed, id)).
Status BuildPlannedRoom(const StackedPlan& plan, uint32_t id, uint64_t seed, Room* out);

// How densely a room of this use is furnished, relative to an office of the same floor area.
double BudgetWeight(RoomUse use);

// Shares `total` triangles among the rooms whose target is still 0, in proportion to their floor
// area times BudgetWeight(use), over the floors of `plan` (floor 0 once, the upper plan floors-1
// times), so that the building's planned triangles come to `total`. Rooms with a target keep it.
void ShareBudget(StackedPlan* plan, uint64_t total);

}  // namespace cellar
