// zbuilding: the Z-Building of Fradin, Meneveaux & Horna 2005 (Table 1: 1,074,000 triangles,
// 22 rooms, 15 lights, 1 floor; Table 2: 48,816 triangles per room on average, 217,429 in the
// largest), furnished automatically as in the paper.
//
// Plan of one floor (metres, not to scale): three wings 14 m deep, each a 2 m corridor between
// two rows of 6 m deep rooms, drawn as a Z, and a library hall closing the south wing's east end:
//
//   y=50 +---------+---------+---------+
//        |   N1    |   N2    |   N3    |
//   y=44 +-----+---+---------+---------+
//        |     |      corridor N       |
//   y=42 |stair+------+------+--+------+
//        |s    | NS1  | NS2  |  |  NE  |
//   y=36 +-----+------+------+  +------+
//                     | SW1  |  | SE1  |
//                     |------| s|------|
//                     | SW2  | p| SE2  |
//   y=14              +------+ i+------+------+-------------+
//                     | SW3  | n| S-N1 | S-N2 |             |
//    y=8              +------+ e+------+------+   library   |
//                     |     corridor S        |    hall     |
//    y=6              +-----+-----+-----+-----+             |
//                     | S1  | S2  | S3  | S4  |             |
//    y=0              +-----+-----+-----+-----+-------------+
//       x=0    6     16    22 24 30          46            60
//
// 22 rooms: 3 corridors, the stairs, the hall, 17 offices, archives, store rooms, a meeting room
// and a lounge. Every room but the stairs and the six archives and store rooms has one ceiling
// light (15). The hall gets the paper's
// largest room, corridors and stairs fixed budgets, every other room a share of the rest of the
// paper's total in proportion to its floor area. `--floors N` stacks N copies of the floor; the
// stair rooms open into each other through stairwell portals.

#include "modeler/floor_plan.h"
#include "modeler/presets.h"

namespace cellar {
namespace {

constexpr double kStorey = 3.0;
constexpr uint64_t kPaperTrianglesPerFloor = 1'074'000;
constexpr uint64_t kPaperLargestRoom = 217'429;
constexpr uint64_t kCorridorTrianglesPerSquareMetre = 200;
constexpr uint64_t kStairsTriangles = 8'000;

FloorPlan MakeFloor(std::vector<View>* views, std::vector<std::pair<uint32_t, Box3>>* zones) {
  FloorPlan plan;
  auto room = [&](const std::string& name, RoomUse use, double x0, double y0, double x1, double y1,
                  int lights) {
    PlannedRoom r;
    r.name = name;
    r.use = use;
    r.lo = {x0, y0, 0};
    r.hi = {x1, y1, kStorey};
    r.lights = LightsInRow(r.lo, r.hi, lights);
    if (use == RoomUse::kCorridor) {
      r.target = uint64_t(r.Area()) * kCorridorTrianglesPerSquareMetre;
    }
    return plan.AddRoom(r);
  };
  const uint32_t corridor_n = room("corridor N", RoomUse::kCorridor, 6, 42, 30, 44, 1);
  const uint32_t corridor_spine = room("corridor spine", RoomUse::kCorridor, 22, 8, 24, 42, 1);
  const uint32_t corridor_s = room("corridor S", RoomUse::kCorridor, 16, 6, 46, 8, 1);
  plan.AddDoor(corridor_n, corridor_spine, 1.6, 2.4);
  plan.AddDoor(corridor_spine, corridor_s, 1.6, 2.4);

  PlannedRoom stairs;
  stairs.name = "stairs";
  stairs.use = RoomUse::kStairs;
  stairs.lo = {0, 36, 0};
  stairs.hi = {6, 44, kStorey};
  stairs.stair_core = 0;
  stairs.target = kStairsTriangles;
  plan.AddDoor(plan.AddRoom(stairs), corridor_n, 1.0, 2.1, 43.0);

  PlannedRoom hall;
  hall.name = "library hall";
  hall.use = RoomUse::kLibrary;
  hall.lo = {46, 0, 0};
  hall.hi = {60, 14, kStorey};
  hall.lights = {CeilingLight{53, 7, false}};
  hall.target = kPaperLargestRoom;
  plan.AddDoor(plan.AddRoom(hall), corridor_s, 1.2, 2.2);

  // North wing.
  for (int i = 0; i < 3; ++i) {
    const uint32_t r = room("office N" + std::to_string(i + 1), RoomUse::kOffice, 10.0 * i, 44,
                            10.0 * (i + 1), 50, 1);
    plan.AddDoor(r, corridor_n, 1.0, 2.1, i == 0 ? std::optional<double>(8.0) : std::nullopt);
  }
  plan.AddDoor(room("office NS1", RoomUse::kOffice, 6, 36, 14, 42, 1), corridor_n, 1.0, 2.1);
  plan.AddDoor(room("meeting room NS2", RoomUse::kConference, 14, 36, 22, 42, 1), corridor_n, 1.0,
               2.1);
  plan.AddDoor(room("archive NE", RoomUse::kArchive, 24, 36, 30, 42, 0), corridor_n, 1.0, 2.1);
  // Spine.
  plan.AddDoor(room("office SW1", RoomUse::kOffice, 16, 25, 22, 36, 1), corridor_spine, 1.0, 2.1);
  plan.AddDoor(room("office SW2", RoomUse::kOffice, 16, 14, 22, 25, 1), corridor_spine, 1.0, 2.1);
  plan.AddDoor(room("lounge SE1", RoomUse::kLounge, 24, 25, 30, 36, 1), corridor_spine, 1.0, 2.1);
  plan.AddDoor(room("archive SE2", RoomUse::kArchive, 24, 14, 30, 25, 0), corridor_spine, 1.0, 2.1);
  // South wing, north row: the first office faces the view room's door.
  plan.AddDoor(room("archive SW3", RoomUse::kArchive, 16, 8, 22, 14, 0), corridor_s, 1.0, 2.1);
  plan.AddDoor(room("office S-N1", RoomUse::kOffice, 24, 8, 35, 14, 1), corridor_s, 1.0, 2.1,
               27.25);
  plan.AddDoor(room("store room S-N2", RoomUse::kArchive, 35, 8, 46, 14, 0), corridor_s, 1.0, 2.1);
  // South wing, south row.
  for (int i = 0; i < 4; ++i) {
    const double x0 = 16 + 7.5 * i, x1 = 16 + 7.5 * (i + 1);
    const bool archive = i == 2 || i == 3;
    const uint32_t r =
        room((archive ? "archive S" : "office S") + std::to_string(i + 1),
             archive ? RoomUse::kArchive : RoomUse::kOffice, x0, 0, x1, 6, archive ? 0 : 1);
    plan.AddDoor(r, corridor_s, 1.0, 2.1);
    if (i == 1) {
      // The default view: from the back of this office through its door, across corridor S,
      // into office S-N1 through the door opposite.
      plan.mutable_rooms()[r].showcase_door_x = 27.25;
      plan.mutable_rooms()[r].mirror = true;
      View v;
      v.name = "default";
      v.room = r;
      v.eye = {27.25, 1.0, 1.55};
      v.target = {27.25, 12.5, 1.2};
      views->push_back(v);
      zones->push_back({r, Box3{{26.45, 0.6, 0}, {28.05, 6.0, kStorey}}});
    }
  }
  return plan;
}

}  // namespace

Status MakeZBuildingPlan(uint32_t floors, StackedPlan* plan) {
  *plan = StackedPlan();
  plan->preset = "zbuilding";
  plan->storey = kStorey;
  plan->bytes_per_triangle = 3.13;  // measured: database file bytes / triangles
  // Every floor is the same plan with the same budgets; the budgets are shared out on one floor.
  plan->floors = 1;
  plan->ground = MakeFloor(&plan->views, &plan->view_zones);
  ShareBudget(plan, kPaperTrianglesPerFloor);
  plan->upper = plan->ground;
  plan->floors = floors;
  return plan->Check();
}

}  // namespace cellar
