// octagon: the Octagon building of Fradin, Meneveaux & Horna 2005 (Table 1: 5,250,000 triangles,
// 232 rooms, 155 lights, 3 floors; Table 2: 22,621 triangles per room on average, 451,606 in the
// largest: "a few rooms with a high number of triangles (the most furnished room contains more
// than 400K triangles)", the method's worst case).
//
// Plan of one floor, centred on (0, 0) (metres): a central hall (24 x 24 m) inside a ring of four
// 3 m corridors; eight wings around it. Four straight wings leave the middle of the ring's sides
// (N, E, S, W: a 3 m corridor from 15 to 39 m out, 5.25 m deep rooms on both sides); four corner
// wings leave the ring's corners, each a pair of corridors at right angles (one parallel to each
// neighbouring straight wing) with rooms along them and a corner room where they meet. Rooms are
// axis-aligned boxes (the room builder's shells are), so the octagon's diagonal sides are drawn
// as steps: the outline runs out to 39 m along the axes and cuts each corner at (29, 29).
//
//            NW wing       N wing       NE wing
//                 +--+----+--+--+--+----+--+
//            ...  |  |    |  |N |  |    |  | corner room
//                 |  | NW |  |  |  | NE |  +----+
//   W wing ...    +--+----+--+--+--+----+--+ ... east arm of NE
//                 |     ring N (y 12..15)      |
//                 |  +----------------------+  |
//                 |  |                      |  |
//                 |  |     central hall     |  |  E wing ...
//                 |  |                      |  |
//
// The ground floor has one more room (an entrance hall at the south end) and one more light; its
// hall is the library (451,600 triangles), the upper floors' halls are reading rooms. Stairs in
// the N and S wings join the floors. Corridors of the ring and of the straight wings have a light,
// the corner wings' corridors, the stairs and two store rooms per wing none (ground: 78 rooms, 53
// lights; upper floors 77 and 51). Budgets: the hall and stairs fixed, corridors by length, every
// other room a share of the rest of the paper's total in proportion to its floor area.

#include <algorithm>
#include <array>
#include <cmath>

#include "modeler/floor_plan.h"
#include "modeler/presets.h"

namespace cellar {
namespace {

constexpr double kStorey = 3.0;
constexpr uint64_t kPaperTriangles = 5'250'000;  // on the paper's 3 floors
constexpr uint32_t kPaperFloors = 3;
constexpr uint64_t kPaperLargestRoom = 451'606;
constexpr uint64_t kReadingRoomTriangles = 120'000;
constexpr uint64_t kCorridorTrianglesPerSquareMetre = 200;
constexpr uint64_t kStairsTriangles = 8'000;

constexpr double kHall = 12;     // the hall spans [-12, 12]^2
constexpr double kRing = 15;     // the ring corridors reach 15 m out
constexpr double kWingEnd = 39;  // the wings end 39 m out
constexpr double kCorridorHalf = 1.5;
constexpr double kRoomDepth = 5.25;

class OctagonFloor {
 public:
  explicit OctagonFloor(bool ground) : ground_(ground) {}

  FloorPlan Make(std::vector<View>* views, std::vector<std::pair<uint32_t, Box3>>* zones) {
    views_ = views;
    zones_ = zones;
    PlannedRoom hall = Room(ground_ ? "library hall" : "reading room", RoomUse::kLibrary, -kHall,
                            -kHall, kHall, kHall, 1);
    hall.target = ground_ ? kPaperLargestRoom : kReadingRoomTriangles;
    const uint32_t h = plan_.AddRoom(hall);
    ring_s_ = Corridor("ring S", -kRing, -kRing, kRing, -kHall, 1);
    ring_n_ = Corridor("ring N", -kRing, kHall, kRing, kRing, 1);
    ring_w_ = Corridor("ring W", -kRing, -kHall, -kHall, kHall, 1);
    ring_e_ = Corridor("ring E", kHall, -kHall, kRing, kHall, 1);
    for (uint32_t side : {ring_s_, ring_n_, ring_w_, ring_e_}) {
      plan_.AddDoor(h, side, 1.8, 2.6, -6.0);
      plan_.AddDoor(h, side, 1.8, 2.6, 6.0);
    }
    plan_.AddDoor(ring_w_, ring_s_, 2.4, 2.4);
    plan_.AddDoor(ring_w_, ring_n_, 2.4, 2.4);
    plan_.AddDoor(ring_e_, ring_s_, 2.4, 2.4);
    plan_.AddDoor(ring_e_, ring_n_, 2.4, 2.4);

    NorthSouthWing(+1);
    NorthSouthWing(-1);
    EastWestWing(+1);
    EastWestWing(-1);
    for (int sx : {+1, -1}) {
      for (int sy : {+1, -1}) CornerWing(sx, sy);
    }
    if (ground_) {
      // The entrance hall at the south end of the S wing.
      const uint32_t e =
          plan_.AddRoom(Room("entrance hall", RoomUse::kLounge, -kCorridorHalf - kRoomDepth,
                             -kWingEnd - 4, kCorridorHalf + kRoomDepth, -kWingEnd, 1));
      plan_.AddDoor(e, wing_corridor_s_, 2.0, 2.4);
    }
    return std::move(plan_);
  }

 private:
  PlannedRoom Room(const std::string& name, RoomUse use, double x0, double y0, double x1, double y1,
                   int lights) {
    PlannedRoom r;
    r.name = name;
    r.use = use;
    r.lo = {std::min(x0, x1), std::min(y0, y1), 0};
    r.hi = {std::max(x0, x1), std::max(y0, y1), kStorey};
    r.lights = LightsInRow(r.lo, r.hi, lights);
    return r;
  }
  uint32_t Corridor(const std::string& name, double x0, double y0, double x1, double y1,
                    int lights) {
    PlannedRoom r = Room(name, RoomUse::kCorridor, x0, y0, x1, y1, lights);
    r.target = uint64_t(std::llround(r.Area())) * kCorridorTrianglesPerSquareMetre;
    return plan_.AddRoom(r);
  }
  // An office, or an unlit store room.
  uint32_t Office(const std::string& name, bool store, double x0, double y0, double x1, double y1) {
    return plan_.AddRoom(Room((store ? "store room " : "office ") + name,
                              store ? RoomUse::kArchive : RoomUse::kOffice, x0, y0, x1, y1,
                              store ? 0 : 1));
  }

  // The N (sy = +1) or S (sy = -1) wing: a corridor along y, the stairs and two rooms on its
  // west side, three rooms on its east side; the far room on each side is a store room.
  void NorthSouthWing(int sy) {
    const std::string w = sy > 0 ? "N" : "S";
    const uint32_t c =
        Corridor("corridor " + w, -kCorridorHalf, sy * kRing, kCorridorHalf, sy * kWingEnd, 1);
    plan_.AddDoor(c, sy > 0 ? ring_n_ : ring_s_, 2.4, 2.4);
    if (sy < 0) wing_corridor_s_ = c;
    // Stairs: 5.25 x 7 m next to the ring, the door in their east wall 6 m from their south wall.
    PlannedRoom stairs = Room("stairs " + w, RoomUse::kStairs, -kCorridorHalf - kRoomDepth,
                              sy * kRing, -kCorridorHalf, sy * (kRing + 7), 0);
    stairs.stair_core = sy > 0 ? 0 : 1;
    stairs.target = kStairsTriangles;
    const double stairs_door = stairs.lo.y + 6.0;
    plan_.AddDoor(plan_.AddRoom(stairs), c, 1.0, 2.1, stairs_door);
    const double west[3] = {kRing + 7, 30.5, kWingEnd};
    for (int i = 0; i < 2; ++i) {
      plan_.AddDoor(Office(w + "W" + std::to_string(i + 1), i == 1, -kCorridorHalf - kRoomDepth,
                           sy * west[i], -kCorridorHalf, sy * west[i + 1]),
                    c, 1.0, 2.1);
    }
    const double east[4] = {kRing, 23, 31, kWingEnd};
    for (int i = 0; i < 3; ++i) {
      plan_.AddDoor(Office(w + "E" + std::to_string(i + 1), i == 2, kCorridorHalf, sy * east[i],
                           kCorridorHalf + kRoomDepth, sy * east[i + 1]),
                    c, 1.0, 2.1);
    }
  }

  // The E (sx = +1) or W (sx = -1) wing: a corridor along x, three rooms on each side; the far
  // rooms are store rooms (on the ground floor only the one on the W wing's north side).
  void EastWestWing(int sx) {
    const std::string w = sx > 0 ? "E" : "W";
    const uint32_t c =
        Corridor("corridor " + w, sx * kRing, -kCorridorHalf, sx * kWingEnd, kCorridorHalf, 1);
    plan_.AddDoor(c, sx > 0 ? ring_e_ : ring_w_, 2.4, 2.4);
    const double along[4] = {kRing, 23, 31, kWingEnd};
    for (int side : {-1, +1}) {
      for (int i = 0; i < 3; ++i) {
        const bool store = i == 2 && !(ground_ && sx < 0 && side < 0);
        const std::string name = w + (side > 0 ? "N" : "S") + std::to_string(i + 1);
        const uint32_t r = Office(name, store, sx * along[i], side * kCorridorHalf,
                                  sx * along[i + 1], side * (kCorridorHalf + kRoomDepth));
        plan_.AddDoor(r, c, 1.0, 2.1);
        if (ground_ && sx > 0 && side < 0 && i == 1) {
          // The default view: from the back of this office through its door, across
          // corridor E, into office EN2 through the door opposite.
          const PlannedRoom& room = plan_.rooms()[r];
          const double door_x = 0.5 * (room.lo.x + room.hi.x);
          plan_.mutable_rooms()[r].showcase_door_x = door_x;
          plan_.mutable_rooms()[r].mirror = true;
          View v;
          v.name = "default";
          v.room = r;
          v.eye = {door_x, room.lo.y + 1.0, 1.55};
          v.target = {door_x, kCorridorHalf + kRoomDepth - 1.0, 1.2};
          views_->push_back(v);
          zones_->push_back(
              {r, Box3{{door_x - 0.8, room.lo.y + 0.6, 0}, {door_x + 0.8, room.hi.y, kStorey}}});
        }
      }
    }
  }

  // The corner wing in the quadrant (sx, sy): an arm along y beside the N/S wing and an arm
  // along x beside the E/W wing, both leaving the ring N/S corridor, and a corner room reached
  // through the first office east (or west) of the y arm. Coordinates are drawn for the NE
  // quadrant and mirrored.
  void CornerWing(int sx, int sy) {
    const std::string w = std::string(sy > 0 ? "N" : "S") + (sx > 0 ? "E" : "W");
    const uint32_t ring = sy > 0 ? ring_n_ : ring_s_;
    auto box = [&](double x0, double y0, double x1, double y1) {
      return std::array<double, 4>{sx * x0, sy * y0, sx * x1, sy * y1};
    };
    auto corridor = [&](const std::string& name, std::array<double, 4> b) {
      return Corridor(name, b[0], b[1], b[2], b[3], 0);
    };
    auto office = [&](const std::string& name, bool store, std::array<double, 4> b) {
      return Office(name, store, b[0], b[1], b[2], b[3]);
    };
    const uint32_t arm_y = corridor("corridor " + w + " arm 1", box(kHall, kRing, kRing, kWingEnd));
    const uint32_t arm_x = corridor("corridor " + w + " arm 2", box(kRing, kHall, kWingEnd, kRing));
    plan_.AddDoor(arm_y, ring, 2.4, 2.4);
    plan_.AddDoor(arm_x, ring, 2.4, 2.4);
    const double inner = kCorridorHalf + kRoomDepth;  // 6.75: where the straight wings end
    const double outer = kRing + kRoomDepth;          // 20.25
    // Along the y arm: two rooms on each side.
    plan_.AddDoor(office(w + "1", false, box(inner, kRing, kHall, 27)), arm_y, 1.0, 2.1);
    plan_.AddDoor(office(w + "2", true, box(inner, 27, kHall, kWingEnd)), arm_y, 1.0, 2.1);
    const uint32_t gate = office(w + "3", false, box(kRing, kRing, outer, 27));
    plan_.AddDoor(gate, arm_y, 1.0, 2.1);
    plan_.AddDoor(office(w + "4", false, box(kRing, 27, outer, kWingEnd)), arm_y, 1.0, 2.1);
    // Along the x arm: two rooms on each side.
    plan_.AddDoor(office(w + "5", false, box(kRing, inner, 27, kHall)), arm_x, 1.0, 2.1);
    plan_.AddDoor(office(w + "6", true, box(27, inner, kWingEnd, kHall)), arm_x, 1.0, 2.1);
    plan_.AddDoor(office(w + "7", false, box(outer, kRing, 29.625, outer)), arm_x, 1.0, 2.1);
    plan_.AddDoor(office(w + "8", false, box(29.625, kRing, kWingEnd, outer)), arm_x, 1.0, 2.1);
    // The corner room, where the octagon's diagonal side cuts the quadrant.
    const std::array<double, 4> c = box(outer, outer, 29, 29);
    const uint32_t corner =
        plan_.AddRoom(Room("corner room " + w, RoomUse::kLounge, c[0], c[1], c[2], c[3], 1));
    plan_.AddDoor(corner, gate, 1.0, 2.1);
  }

  bool ground_;
  FloorPlan plan_;
  std::vector<View>* views_ = nullptr;
  std::vector<std::pair<uint32_t, Box3>>* zones_ = nullptr;
  uint32_t ring_s_ = 0, ring_n_ = 0, ring_w_ = 0, ring_e_ = 0, wing_corridor_s_ = 0;
};

}  // namespace

Status MakeOctagonPlan(uint32_t floors, StackedPlan* plan) {
  *plan = StackedPlan();
  plan->preset = "octagon";
  plan->storey = kStorey;
  plan->bytes_per_triangle = 2.98;  // measured: database file bytes / triangles
  plan->ground = OctagonFloor(true).Make(&plan->views, &plan->view_zones);
  std::vector<View> upper_views;
  std::vector<std::pair<uint32_t, Box3>> upper_zones;
  plan->upper = OctagonFloor(false).Make(&upper_views, &upper_zones);
  // Budgets are shared out on the paper's three floors; more or fewer floors repeat or drop
  // upper floors furnished alike.
  plan->floors = kPaperFloors;
  ShareBudget(plan, kPaperTriangles);
  plan->floors = floors;
  return plan->Check();
}

}  // namespace cellar
