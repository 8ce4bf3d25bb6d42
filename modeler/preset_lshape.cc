// lshape: the L-Shape building of Fradin, Meneveaux & Horna 2005 (Table 1: 336,500 polygons,
// 27 rooms, 24 lights, 2 floors; Table 2: 12,020 triangles per room on average, 68,400 in the
// largest).
//
// Plan of one floor (metres; the footprint is two 12 m wings meeting at the stairs):
//
//   y=32 +-----+--+-----+          wing B: corridor B (x 5..7) with rooms west (x 0..5) and
//        |  W  |B |  E  |                  east (x 7..12) of it
//   y=12 |     |  +-----+-----------+-------+
//        |     |  |  N  |  N  |  N  |       |   wing A: corridor A (y 5..7) with rooms south
//    y=7 +-----+--+-----+-----+-----+  hall |           (y 0..5) and north (y 7..12); the hall
//        |stair|  corridor A        |       |           (library below, conference room above)
//    y=5 |     +-----+-----+--------+       |           closes its east end
//        |     |  S  |  S  |   S    |       |
//    y=0 +-----+-----+-----+--------+-------+
//       x=0    5                   24      32
//
// Floor 0 has 16 rooms, every upper floor 11 (larger offices); the stair room of each floor opens
// into the one above through a stairwell portal. Every room but three (the archive, the upper
// landing and the upper corridor B) has one rectangular ceiling light. Rooms are furnished up to a
// triangle budget drawn from the paper's figures: the library to 68,400, the other rooms in
// proportion to their floor area, so the building totals ~336,500.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "modeler/floor_space.h"
#include "modeler/furniture.h"
#include "modeler/palette.h"
#include "modeler/presets.h"
#include "base/split_mix64.h"
#include "modeler/room_builder.h"
#include "modeler/room_furnisher.h"
#include "modeler/stairwell.h"

namespace cellar {
namespace {

constexpr double kStorey = 3.0;
constexpr uint64_t kPaperTriangles = 336'500;
constexpr uint64_t kPaperLargestRoom = 68'400;
constexpr Vec3f kLightPower{110, 100, 85};  // watts, warm white
constexpr double kLightLength = 1.2, kLightWidth = 0.6;

// Triangle budgets of the rooms that are not offices; offices share what is left of the paper's
// total in proportion to their floor area.
constexpr uint64_t kConferenceTriangles = 24'000;
constexpr uint64_t kCorridorTrianglesPerSquareMetre = 160;
constexpr uint64_t kStairsTriangles = 5'200;

enum class RoomKind : uint8_t { kStairs, kCorridor, kOffice, kArchive, kLibrary, kConference };

struct RoomPlan {
  std::string name;
  uint32_t floor = 0;
  Vec3d lo, hi;
  RoomKind kind = RoomKind::kOffice;
  bool lit = true;
  bool mirror = false;
  // The default view looks at the door in this room's north wall, centred at this x: the wall
  // on either side of that door is furnished first.
  std::optional<double> showcase_door_x;
  double light_x = 0, light_y = 0;  // centre of the ceiling light
  uint64_t target = 0;              // triangle budget
  double Area() const { return (hi.x - lo.x) * (hi.y - lo.y); }
};

// A hole shared by rooms a and b in the plane p[axis] == plane, spanning [u0, u1] x [v0, v1] in
// the plane's tangent axes (TangentAxes(axis)).
struct OpeningPlan {
  uint32_t a = 0, b = 0;
  int axis = 0;
  double plane = 0;
  double u0 = 0, u1 = 0, v0 = 0, v1 = 0;
};

struct StairwellPlan {
  uint32_t lower = 0, upper = 0;
  int geometry = 0;
};

struct ViewZone {
  uint32_t room;
  Box3 zone;
};

struct BuildingPlan {
  std::vector<RoomPlan> rooms;
  std::vector<OpeningPlan> openings;
  std::vector<StairwellPlan> stairwells;
  std::vector<View> views;
  std::vector<ViewZone> view_zones;  // lines of sight kept free of furniture
};

BuildingPlan MakeLayout(uint32_t floors) {
  BuildingPlan plan;
  std::vector<uint32_t> stair_rooms;
  for (uint32_t f = 0; f < floors; ++f) {
    const double z0 = f * kStorey, z1 = z0 + kStorey;
    const bool upper = f > 0;
    const std::string prefix = "F" + std::to_string(f) + " ";
    auto add = [&](const std::string& name, double x0, double y0, double x1, double y1,
                   RoomKind kind) {
      RoomPlan r;
      r.name = prefix + name;
      r.floor = f;
      r.lo = {x0, y0, z0};
      r.hi = {x1, y1, z1};
      r.kind = kind;
      r.light_x = 0.5 * (x0 + x1);
      r.light_y = 0.5 * (y0 + y1);
      plan.rooms.push_back(r);
      return uint32_t(plan.rooms.size() - 1);
    };
    auto door = [&](uint32_t a, uint32_t b, int axis, double plane, double centre, double width,
                    double height) {
      plan.openings.push_back(
          {a, b, axis, plane, centre - width / 2, centre + width / 2, z0, z0 + height});
    };

    const uint32_t stairs = add(upper ? "landing" : "stairs", 0, 0, 5, 7, RoomKind::kStairs);
    plan.rooms[stairs].lit = !upper;
    stair_rooms.push_back(stairs);
    const uint32_t corridor_a = add("corridor A", 5, 5, 24, 7, RoomKind::kCorridor);
    const uint32_t corridor_b = add("corridor B", 5, 7, 7, 32, RoomKind::kCorridor);
    plan.rooms[corridor_b].lit = !upper;
    const uint32_t hall = add(upper ? "conference room" : "library", 24, 0, 32, 12,
                              upper ? RoomKind::kConference : RoomKind::kLibrary);
    door(stairs, corridor_a, 0, 5, 6.0, 1.0, 2.1);
    door(corridor_a, corridor_b, 1, 7, 6.0, 1.2, 2.4);
    door(corridor_a, hall, 0, 24, 6.0, 1.2, 2.2);

    struct Span {
      double lo, hi, door;
    };
    const std::vector<Span> south =
        upper ? std::vector<Span>{{5, 14.5, 9.75}, {14.5, 24, 19.25}}
              : std::vector<Span>{{5, 11.5, 8.25}, {11.5, 18, 15}, {18, 24, 21}};
    const std::vector<Span> north =
        upper ? std::vector<Span>{{7, 15.5, 11.25}, {15.5, 24, 19.75}}
              : std::vector<Span>{{7, 12, 9.5}, {12, 18, 15}, {18, 24, 21}};
    const std::vector<Span> west =
        upper ? std::vector<Span>{{7, 19.5, 13.25}, {19.5, 32, 25.75}}
              : std::vector<Span>{{7, 15, 11}, {15, 23, 19}, {23, 32, 27.5}};
    const std::vector<Span> east =
        upper ? std::vector<Span>{{12, 32, 16}}
              : std::vector<Span>{{12, 19, 15.5}, {19, 26, 22.5}, {26, 32, 29}};
    for (size_t i = 0; i < south.size(); ++i) {
      const uint32_t r = add("office S" + std::to_string(i + 1), south[i].lo, 0, south[i].hi, 5,
                             RoomKind::kOffice);
      door(r, corridor_a, 1, 5, south[i].door, 1.0, 2.1);
      // A mirror in the view room of floor 0 and in the first south office upstairs.
      plan.rooms[r].mirror = upper ? i == 0 : i == 1;
      if (!upper && i == 1) {
        // The default view: from the back of this office through its door, across corridor A,
        // into office N2 through the door opposite.
        View v;
        v.name = "default";
        v.room = r;
        v.eye = {15.0, 1.0, z0 + 1.55};
        v.target = {15.0, 11.0, z0 + 1.2};
        plan.views.push_back(v);
        plan.view_zones.push_back({r, Box3{{14.2, 0.6, z0}, {15.8, 5.0, z1}}});
        plan.rooms[r].showcase_door_x = south[i].door;
      }
    }
    for (size_t i = 0; i < north.size(); ++i) {
      const uint32_t r = add("office N" + std::to_string(i + 1), north[i].lo, 7, north[i].hi, 12,
                             RoomKind::kOffice);
      door(corridor_a, r, 1, 7, north[i].door, 1.0, 2.1);
    }
    for (size_t i = 0; i < west.size(); ++i) {
      const bool archive = !upper && i == 0;
      const uint32_t r =
          add(archive ? "archive" : "office W" + std::to_string(i + 1), 0, west[i].lo, 5,
              west[i].hi, archive ? RoomKind::kArchive : RoomKind::kOffice);
      plan.rooms[r].lit = !archive;
      door(r, corridor_b, 0, 5, west[i].door, 1.0, 2.1);
    }
    for (size_t i = 0; i < east.size(); ++i) {
      const uint32_t r = add((upper ? "open office E" : "office E") + std::to_string(i + 1), 7,
                             east[i].lo, 12, east[i].hi, RoomKind::kOffice);
      door(corridor_b, r, 0, 7, east[i].door, 1.0, 2.1);
      // The open office has a second door at its far end.
      if (upper) door(corridor_b, r, 0, 7, 27.0, 1.0, 2.1);
    }
    if (!upper) {
      View v;
      v.name = "library";
      v.room = hall;
      v.eye = {31.1, 0.9, z0 + 1.6};
      v.target = {25.5, 10.5, z0 + 1.0};
      v.vertical_fov_degrees = 70.0f;
      plan.views.push_back(v);
      plan.view_zones.push_back({hall, Box3{{30.6, 0.4, z0}, {31.6, 1.4, z1}}});
    }
  }
  for (uint32_t f = 0; f + 1 < floors; ++f) {
    const int g = int(f % 2);
    const StairwellGeometry& s = kStairwells[g];
    plan.stairwells.push_back({stair_rooms[f], stair_rooms[f + 1], g});
    plan.openings.push_back({stair_rooms[f], stair_rooms[f + 1], 2, (f + 1) * kStorey, s.hole_x0,
                             s.hole_x1, s.hole_y0, s.hole_y1});
    // Keep the ceiling light of a stair room clear of its stairwell.
    RoomPlan& lower = plan.rooms[stair_rooms[f]];
    if (g == 1) {
      lower.light_x = 3.9;
      lower.light_y = 5.9;
    }
  }

  return plan;
}

// The budget of a room that is not an office; offices get nothing here.
std::optional<uint64_t> FixedBudget(const RoomPlan& r) {
  switch (r.kind) {
    case RoomKind::kLibrary:
      return kPaperLargestRoom;
    case RoomKind::kConference:
      return kConferenceTriangles;
    case RoomKind::kCorridor:
      return uint64_t(std::llround(r.Area())) * kCorridorTrianglesPerSquareMetre;
    case RoomKind::kStairs:
      return kStairsTriangles;
    case RoomKind::kOffice:
    case RoomKind::kArchive:
      break;
  }
  return std::nullopt;
}

// The plan with every room's triangle budget: fixed for the special rooms, and for offices the
// rest of the paper's total shared by floor area as in the two-floor building, so every floor of a
// taller building is furnished alike.
BuildingPlan MakePlan(uint32_t floors) {
  static const double office_density = [] {
    double fixed = 0, office_area = 0;
    for (const RoomPlan& r : MakeLayout(2).rooms) {
      if (std::optional<uint64_t> t = FixedBudget(r)) {
        fixed += double(*t);
      } else {
        office_area += r.Area();
      }
    }
    return (double(kPaperTriangles) - fixed) / office_area;
  }();
  BuildingPlan plan = MakeLayout(floors);
  for (RoomPlan& r : plan.rooms) {
    r.target = FixedBudget(r).value_or(uint64_t(std::llround(office_density * r.Area())));
  }
  return plan;
}

void Furnish(const RoomPlan& r, RoomFurnisher& fu) {
  const double area = r.Area();
  if (r.showcase_door_x) {
    // In sight of the default view, on either side of the door: a workstation and a plant to
    // the west (left), a full bookshelf to the east. Positions along the north wall run west
    // from its east end; the door's clear zone reaches 0.8 m from the door's centre.
    RoomBuilder& b = fu.builder();
    const Palette& p = fu.palette();
    const double west_of_door = r.hi.x - (*r.showcase_door_x - 0.85);
    fu.At(RoomWall::kNorth, west_of_door, kPlantSize, 0,
          [&](const Frame& f) { AddPlant(b, f, p, fu.rng()); });
    fu.At(RoomWall::kNorth, west_of_door + kPlantSize.x + 0.05, kWorkstationSize, 0,
          [&](const Frame& f) { AddWorkstation(b, f, p, fu.rng()); });
    BookshelfSpec shelf{0.8, 0.32, 2.0, 5, 0};
    shelf.books = BookshelfCapacity(shelf);
    const double east_of_door = r.hi.x - (*r.showcase_door_x + 0.85) - shelf.width;
    fu.At(RoomWall::kNorth, east_of_door, {shelf.width, shelf.depth, shelf.height}, 0,
          [&](const Frame& f) { AddBookshelf(b, f, shelf, p, fu.rng()); });
  }
  switch (r.kind) {
    case RoomKind::kOffice: {
      const int workstations = std::clamp(int(std::lround(area / 16)), 1, 8);
      // The showcase placed one workstation and a plant already.
      const bool showcase = r.showcase_door_x.has_value();
      for (int i = showcase ? 1 : 0; i < workstations; ++i) fu.Workstation();
      fu.Radiator(1.2);
      for (int i = 0; i < (workstations + 1) / 2; ++i) fu.FilingCabinet();
      if (!showcase) fu.Plant();
      if (area > 40) fu.Plant();
      fu.CoatStand();
      for (int i = 0; i < workstations; ++i) fu.TrashBin();
      fu.Whiteboard();
      if (r.mirror) fu.Mirror();
      if (area > 35) fu.LowCabinet();
      if (area > 60) {
        fu.Lounge();
        fu.FloorLamp();
      }
      fu.TopUp(r.target, BookshelfSpec{1.0, 0.32, 2.0, 5, 0}, area > 60);
      break;
    }
    case RoomKind::kArchive:
      for (int i = 0; i < 6; ++i) fu.FilingCabinet();
      fu.Workstation();
      fu.TopUp(r.target, BookshelfSpec{1.0, 0.34, 2.2, 6, 0}, true);
      break;
    case RoomKind::kLibrary:
      for (int i = 0; i < 3; ++i) {
        fu.Free(kReadingTableSize, 0, 0.7, 1.2,
                [&](const Frame& f) { AddReadingTable(fu.builder(), f, fu.palette(), fu.rng()); });
      }
      fu.Free(kGlobeSize, 0, 0.5, 1.2,
              [&](const Frame& f) { AddGlobe(fu.builder(), f, fu.palette()); });
      fu.Lounge();
      fu.FloorLamp();
      fu.FloorLamp();
      fu.Plant();
      fu.Plant();
      fu.TopUp(r.target, BookshelfSpec{1.0, 0.34, 2.2, 6, 0}, true);
      break;
    case RoomKind::kConference:
      fu.Free(ConferenceTableSize(5), 1, 0.6, 1.0, [&](const Frame& f) {
        AddConferenceTable(fu.builder(), f, 5, fu.palette(), fu.rng());
      });
      fu.Whiteboard();
      fu.Whiteboard();
      fu.Radiator(1.6);
      fu.Radiator(1.6);
      for (int i = 0; i < 3; ++i) fu.Plant();
      fu.LowCabinet();
      fu.LowCabinet();
      fu.CoatStand();
      fu.FloorLamp();
      fu.FloorLamp();
      fu.Lounge();
      fu.TopUp(r.target, BookshelfSpec{1.0, 0.32, 2.0, 5, 0}, false);
      break;
    case RoomKind::kCorridor: {
      const double length = std::max(r.hi.x - r.lo.x, r.hi.y - r.lo.y);
      for (int i = 0; i < int(length / 8); ++i) fu.Bench();
      for (int i = 0; i < int(length / 8); ++i) fu.Plant();
      fu.FireExtinguisher();
      fu.NoticeBoard();
      fu.NoticeBoard();
      fu.TrashBin();
      fu.TrashBin();
      fu.Radiator(1.0);
      fu.TopUp(r.target, BookshelfSpec{0.8, 0.30, 1.8, 5, 0}, false);
      break;
    }
    case RoomKind::kStairs:
      fu.Plant();
      fu.Bench();
      fu.FireExtinguisher();
      fu.NoticeBoard();
      fu.CoatStand();
      fu.TopUp(r.target, BookshelfSpec{1.0, 0.32, 2.0, 5, 0}, false);
      break;
  }
}

Status BuildRoom(const BuildingPlan& plan, uint32_t id, uint64_t seed, uint32_t* next_light,
                 Room* out) {
  const RoomPlan& r = plan.rooms[id];
  RoomBuilder b(id, r.name, r.floor, r.lo);
  const Palette p = Palette::AddTo(b);
  SplitMix64 rng = SplitMix64::ForStream(seed, id);
  FloorSpace space(r.lo, r.hi);

  std::vector<ShellOpening> openings;
  for (const OpeningPlan& o : plan.openings) {
    if (o.a != id && o.b != id) continue;
    const uint32_t other = o.a == id ? o.b : o.a;
    const double lo = o.axis == 0 ? r.lo.x : (o.axis == 1 ? r.lo.y : r.lo.z);
    const double hi = o.axis == 0 ? r.hi.x : (o.axis == 1 ? r.hi.y : r.hi.z);
    if (o.plane != lo && o.plane != hi) {
      return Status::InvalidArgument("lshape plan: an opening of room " + std::to_string(id) +
                                     " is not on its walls");
    }
    const bool min_side = o.plane == lo;
    ShellOpening so;
    so.face = ShellFace(2 * o.axis + (min_side ? 0 : 1));
    so.hole = WallOpening{o.u0, o.u1, o.v0, o.v1, other};
    openings.push_back(so);
    // Keep the doorway free on this side: 30 cm beyond each jamb, 1.3 m into the room.
    const double into = min_side ? 1.0 : -1.0;
    Box3 zone;
    if (o.axis == 2) {
      zone = Box3{{o.u0 - 0.05, o.v0 - 0.05, r.lo.z}, {o.u1 + 0.05, o.v1 + 0.05, r.hi.z}};
    } else {
      const double d0 = o.plane, d1 = o.plane + into * 1.3;
      const double u0 = o.u0 - 0.3, u1 = o.u1 + 0.3;
      zone = o.axis == 0 ? Box3{{std::min(d0, d1), u0, r.lo.z}, {std::max(d0, d1), u1, r.hi.z}}
                         : Box3{{u0, std::min(d0, d1), r.lo.z}, {u1, std::max(d0, d1), r.hi.z}};
    }
    space.KeepClear(zone);
  }
  for (const ViewZone& v : plan.view_zones) {
    if (v.room == id) space.KeepClear(v.zone);
  }

  const uint16_t floor_material =
      r.kind == RoomKind::kCorridor || r.kind == RoomKind::kStairs
          ? p.tiles
          : (r.kind == RoomKind::kLibrary || r.kind == RoomKind::kConference ? p.wood_floor
                                                                             : p.carpet);
  CELLAR_RETURN_IF_ERROR(b.AddShell(r.lo, r.hi,
                                    {p.wall_paint, p.wall_paint, p.wall_paint, p.wall_paint,
                                     floor_material, p.ceiling_paint},
                                    openings)
                             .WithContext(r.name));
  if (r.lit) {
    // Long side along the room's long side; 1 cm below the ceiling, emitting downward:
    // Cross(edge_u, edge_v) = -z.
    const bool along_y = (r.hi.y - r.lo.y) > (r.hi.x - r.lo.x) && r.kind == RoomKind::kCorridor;
    const double lx = along_y ? kLightWidth : kLightLength;
    const double ly = along_y ? kLightLength : kLightWidth;
    const Vec3d corner{r.light_x - lx / 2, r.light_y - ly / 2, r.hi.z - 0.01};
    b.AddRectLight((*next_light)++, corner, {0, ly, 0}, {lx, 0, 0}, kLightPower);
  }
  for (const StairwellPlan& s : plan.stairwells) {
    if (s.lower == id) AddStairFlight(b, space, p, r.lo.z, kStairwells[s.geometry]);
    if (s.upper == id) AddStairwellRailing(b, space, p, r.lo.z, kStairwells[s.geometry]);
  }
  RoomFurnisher furnisher(b, space, p, rng);
  Furnish(r, furnisher);
  if (b.dropped_triangles() != 0) {
    return Status::InvalidArgument(r.name + ": " + std::to_string(b.dropped_triangles()) +
                                   " degenerate triangles");
  }
  *out = b.Finish();
  return Status::OK();
}

}  // namespace

Status GenerateLShape(uint64_t seed, uint32_t floors, BuildingWriter* writer,
                      PresetResult* result) {
  const BuildingPlan plan = MakePlan(floors);
  writer->set_total_rooms(uint32_t(plan.rooms.size()));
  uint32_t next_light = 0;
  for (uint32_t id = 0; id < plan.rooms.size(); ++id) {
    Room room;
    CELLAR_RETURN_IF_ERROR(BuildRoom(plan, id, seed, &next_light, &room));
    CELLAR_RETURN_IF_ERROR(writer->WriteRoom(room));
  }
  result->floors = floors;
  result->views = plan.views;
  return Status::OK();
}

}  // namespace cellar
