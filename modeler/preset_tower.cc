// tower: the Tower_100 of Fradin, Meneveaux & Horna 2005 (Table 1: 1.074 billion triangles, 17.8K
// rooms, 61K lights, 100 floors; Table 2: 60,134 triangles per room on average, 172,772 in the
// largest; "roughly 10 million triangles per floor", furnished automatically, "rooms contain
// several light sources", "a corridor with a high number of portals").
//
// Every floor follows one plan of 178 rooms and 610 lights with ~10.74 million triangles, so N
// floors hold N/100 of the paper's totals; --floors 24 and 40 are the first floors of the 100
// (Tower_024, Tower_040). Every room is tessellated and furnished on its own from its own random
// stream: no triangle is shared or instanced.
//
// Plan of one floor (metres, 157 x 76): four corridors along x, 3 m wide, each between two rows
// of 8 m deep rooms; a spine of three short corridors (x 77..80) joins them in the middle. The
// stairs sit west of the spine in rows 1 and 5; rows 3 and 4 give way to a conference hall west
// of the spine and the library (the floor's largest room) east of it.
//
//   y=76 +-----------------------------------------------------------+  row 7: 22 rooms
//        |                      corridor D (y 65..68)                |
//        | row 6                    |CD|                    row 6    |
//        | row 5             stairs |  |                    row 5    |
//        |                      corridor C (y 46..49)                |
//        | row 4          conference|BC| library            row 4    |
//        | row 3                hall|  |                    row 3    |
//        |                      corridor B (y 27..30)                |
//        | row 2                    |AB|                    row 2    |
//        | row 1             stairs |  |                    row 1    |
//        |                      corridor A (y 8..11)                 |
//    y=0 +-----------------------------------------------------------+  row 0: 23 rooms
//       x=0                        77 80                            157
//
// Corridor A has 45 doors. Rooms of the rows have three ceiling lights, the halls eight and
// nine, the spine corridors two, the long corridors 21 each, the stairs one. Budgets: the library
// the paper's largest room, the conference hall, corridors and stairs fixed, every other room a
// share of the rest of 10.74 million in proportion to its floor area.

#include <cmath>

#include "modeler/floor_plan.h"
#include "modeler/presets.h"

namespace cellar {
namespace {

constexpr double kStorey = 3.0;
constexpr uint64_t kPaperTrianglesPerFloor = 10'740'000;  // 1.074 billion / 100
constexpr uint64_t kPaperLargestRoom = 172'772;
constexpr uint64_t kConferenceTriangles = 120'000;
constexpr uint64_t kCorridorTrianglesPerSquareMetre = 200;
constexpr uint64_t kStairsTriangles = 8'000;

constexpr double kLength = 157;
constexpr double kRoomWidth = 7;
constexpr double kSpineX0 = 77, kSpineX1 = 80;
constexpr int kRoomsPerHalfRow = 11;
// The rows of rooms and the corridors between them, south to north.
constexpr double kRowY[8][2] = {{0, 8},   {11, 19}, {19, 27}, {30, 38},
                                {38, 46}, {49, 57}, {57, 65}, {68, 76}};
constexpr double kCorridorY[4][2] = {{8, 11}, {27, 30}, {46, 49}, {65, 68}};
constexpr int kRoomLights = 3;
constexpr int kCorridorLights = 21;

FloorPlan MakeFloor(std::vector<View>* views, std::vector<std::pair<uint32_t, Box3>>* zones) {
  FloorPlan plan;
  auto box = [](double x0, double y0, double x1, double y1) {
    PlannedRoom r;
    r.lo = {x0, y0, 0};
    r.hi = {x1, y1, kStorey};
    return r;
  };
  uint32_t corridors[4];
  for (int c = 0; c < 4; ++c) {
    PlannedRoom r = box(0, kCorridorY[c][0], kLength, kCorridorY[c][1]);
    r.name = std::string("corridor ") + char('A' + c);
    r.use = RoomUse::kCorridor;
    r.lights = LightsInRow(r.lo, r.hi, kCorridorLights);
    r.target = uint64_t(std::llround(r.Area())) * kCorridorTrianglesPerSquareMetre;
    corridors[c] = plan.AddRoom(r);
  }
  uint32_t spine[3];
  for (int s = 0; s < 3; ++s) {
    PlannedRoom r = box(kSpineX0, kCorridorY[s][1], kSpineX1, kCorridorY[s + 1][0]);
    r.name = std::string("spine ") + char('A' + s) + char('B' + s);
    r.use = RoomUse::kCorridor;
    r.lights = LightsInRow(r.lo, r.hi, 2);
    r.target = uint64_t(std::llround(r.Area())) * kCorridorTrianglesPerSquareMetre;
    spine[s] = plan.AddRoom(r);
    plan.AddDoor(spine[s], corridors[s], 2.4, 2.4);
    plan.AddDoor(spine[s], corridors[s + 1], 2.4, 2.4);
  }
  // The halls west and east of spine BC, two rooms wide, rows 3 and 4 deep.
  const double hall_y0 = kRowY[3][0], hall_y1 = kRowY[4][1];
  const double hall_width = 2 * kRoomWidth;
  {
    PlannedRoom r = box(kSpineX0 - hall_width, hall_y0, kSpineX0, hall_y1);
    r.name = "conference hall";
    r.use = RoomUse::kConference;
    r.lights = LightsInGrid(r.lo, r.hi, 2, 4);
    r.target = kConferenceTriangles;
    const uint32_t h = plan.AddRoom(r);
    plan.AddDoor(h, corridors[1], 1.6, 2.4);
    plan.AddDoor(h, corridors[2], 1.6, 2.4);
    plan.AddDoor(h, spine[1], 1.6, 2.4);
  }
  {
    PlannedRoom r = box(kSpineX1, hall_y0, kSpineX1 + hall_width, hall_y1);
    r.name = "library";
    r.use = RoomUse::kLibrary;
    r.lights = LightsInGrid(r.lo, r.hi, 3, 3);
    r.target = kPaperLargestRoom;
    const uint32_t h = plan.AddRoom(r);
    plan.AddDoor(h, corridors[1], 1.6, 2.4);
    plan.AddDoor(h, corridors[2], 1.6, 2.4);
    plan.AddDoor(h, spine[1], 1.6, 2.4);
  }
  // The rows, each room with a door to the corridor beside it.
  for (int row = 0; row < 8; ++row) {
    const uint32_t corridor = corridors[row / 2];
    const double y0 = kRowY[row][0], y1 = kRowY[row][1];
    const std::string name = "room " + std::to_string(row) + "-";
    if (row == 0 || row == 7) {
      plan.AddRow(name, RoomUse::kOffice, 0, 0, kLength, row == 0 ? 23 : 22, y0, y1, corridor,
                  kRoomLights, kStorey);
      continue;
    }
    const bool halls = row == 3 || row == 4;
    const int west = halls ? kRoomsPerHalfRow - 2 : kRoomsPerHalfRow;
    for (int i = 0; i < kRoomsPerHalfRow; ++i) {
      for (int side = 0; side < 2; ++side) {
        if (halls && i >= west) continue;
        // West rooms count from the west end, east rooms from the east end.
        const double x0 = side == 0 ? kRoomWidth * i : kLength - kRoomWidth * (i + 1);
        PlannedRoom r = box(x0, y0, x0 + kRoomWidth, y1);
        r.name = name + (side == 0 ? "W" : "E") + std::to_string(i + 1);
        const bool stairs = side == 0 && i == kRoomsPerHalfRow - 1 && (row == 1 || row == 5);
        if (stairs) {
          // West of the spine, the door in the east wall 6 m from the south wall.
          r.name = row == 1 ? "stairs south" : "stairs north";
          r.use = RoomUse::kStairs;
          r.stair_core = row == 1 ? 0 : 1;
          r.target = kStairsTriangles;
          r.lights = {CeilingLight{r.lo.x + 3.9, r.lo.y + 6.6, false}};
          plan.AddDoor(plan.AddRoom(r), spine[row == 1 ? 0 : 2], 1.0, 2.1, r.lo.y + 6.0);
          continue;
        }
        // Offices; every fourth room an archive, every ninth a meeting room.
        const int kind = (row * 23 + side * 11 + i) % 36;
        r.use = kind % 4 == 3 ? RoomUse::kArchive
                              : (kind % 9 == 1 ? RoomUse::kConference : RoomUse::kOffice);
        r.lights = LightsInRow(r.lo, r.hi, kRoomLights);
        const uint32_t id = plan.AddRoom(r);
        plan.AddDoor(id, corridor, 1.0, 2.1);
        if (row == 2 && side == 0 && i == 4) {
          // The default view: from the back of this office through its door, across
          // corridor B, into room 3-W5 through the door opposite.
          PlannedRoom& v_room = plan.mutable_rooms()[id];
          v_room.use = RoomUse::kOffice;
          v_room.mirror = true;
          const double door_x = x0 + kRoomWidth / 2;
          v_room.showcase_door_x = door_x;
          View v;
          v.name = "default";
          v.room = id;
          v.eye = {door_x, y0 + 1.0, 1.55};
          v.target = {door_x, kRowY[3][1] - 1.5, 1.2};
          views->push_back(v);
          zones->push_back({id, Box3{{door_x - 0.8, y0 + 0.6, 0}, {door_x + 0.8, y1, kStorey}}});
        }
      }
    }
  }
  return plan;
}

}  // namespace

Status MakeTowerPlan(uint32_t floors, StackedPlan* plan) {
  *plan = StackedPlan();
  plan->preset = "tower";
  plan->storey = kStorey;
  plan->bytes_per_triangle = 3.05;  // measured: database file bytes / triangles
  // Taller shelves than the other presets: the tower's rooms are its most furnished on average.
  plan->office_shelf = BookshelfSpec{1.0, 0.34, 2.4, 7, 0};
  plan->library_shelf = BookshelfSpec{1.0, 0.34, 2.4, 7, 0};
  // Every floor is the same plan with the same budgets; the budgets are shared out on one floor.
  plan->floors = 1;
  plan->ground = MakeFloor(&plan->views, &plan->view_zones);
  ShareBudget(plan, kPaperTrianglesPerFloor);
  plan->upper = plan->ground;
  plan->floors = floors;
  return plan->Check();
}

}  // namespace cellar
