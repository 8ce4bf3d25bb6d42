#include "modeler/floor_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "modeler/palette.h"
#include "modeler/presets.h"
#include "base/split_mix64.h"
#include "modeler/room_builder.h"
#include "modeler/room_furnisher.h"
#include "modeler/stairwell.h"

namespace cellar {
namespace {

constexpr Vec3f kLightPower{110, 100, 85};  // watts, warm white (as lshape)
constexpr double kLightLength = 1.2, kLightWidth = 0.6;
constexpr double kDoorMargin = 0.15;  // between a door and the end of the wall stretch it is in

double Axis(const Vec3d& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }

std::string Describe(const PlannedRoom& r) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "'%s' [%g, %g] x [%g, %g]", r.name.c_str(), r.lo.x, r.hi.x,
                r.lo.y, r.hi.y);
  return buf;
}

// The rectangle a ceiling light covers, in floor-local x and y.
void LightRect(const CeilingLight& l, double* x0, double* y0, double* x1, double* y1) {
  const double lx = l.along_y ? kLightWidth : kLightLength;
  const double ly = l.along_y ? kLightLength : kLightWidth;
  *x0 = l.x - lx / 2;
  *x1 = l.x + lx / 2;
  *y0 = l.y - ly / 2;
  *y1 = l.y + ly / 2;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FloorPlan

uint32_t FloorPlan::AddRoom(PlannedRoom room) {
  rooms_.push_back(std::move(room));
  return uint32_t(rooms_.size() - 1);
}

void FloorPlan::AddDoor(uint32_t a, uint32_t b, double width, double height,
                        std::optional<double> centre) {
  PlannedDoor d;
  d.a = a;
  d.b = b;
  d.height = height;
  const PlannedRoom& ra = rooms_[a];
  const PlannedRoom& rb = rooms_[b];
  for (int axis = 0; axis < 2 && d.axis < 0; ++axis) {
    double plane;
    if (Axis(ra.hi, axis) == Axis(rb.lo, axis)) {
      plane = Axis(ra.hi, axis);
    } else if (Axis(ra.lo, axis) == Axis(rb.hi, axis)) {
      plane = Axis(ra.lo, axis);
    } else {
      continue;
    }
    const int along = 1 - axis;
    const double lo = std::max(Axis(ra.lo, along), Axis(rb.lo, along));
    const double hi = std::min(Axis(ra.hi, along), Axis(rb.hi, along));
    const double c = centre.value_or(0.5 * (lo + hi));
    if (c - width / 2 < lo + kDoorMargin || c + width / 2 > hi - kDoorMargin) continue;
    d.axis = axis;
    d.plane = plane;
    d.u0 = c - width / 2;
    d.u1 = c + width / 2;
  }
  doors_.push_back(d);
}

std::vector<uint32_t> FloorPlan::AddRow(const std::string& prefix, RoomUse use, int axis,
                                        double from, double to, int count, double cross0,
                                        double cross1, uint32_t corridor, int lights,
                                        double storey) {
  std::vector<uint32_t> ids;
  std::vector<double> edges;
  for (int i = 0; i <= count; ++i)
    edges.push_back(i == count ? to : from + (to - from) * i / count);
  for (int i = 0; i < count; ++i) {
    PlannedRoom r;
    r.name = prefix + " " + std::to_string(i + 1);
    r.use = use;
    r.lo = axis == 0 ? Vec3d{edges[i], cross0, 0} : Vec3d{cross0, edges[i], 0};
    r.hi = axis == 0 ? Vec3d{edges[i + 1], cross1, storey} : Vec3d{cross1, edges[i + 1], storey};
    r.lights = LightsInRow(r.lo, r.hi, lights);
    const uint32_t id = AddRoom(r);
    AddDoor(id, corridor, 1.0, 2.1);
    ids.push_back(id);
  }
  return ids;
}

uint32_t FloorPlan::light_count() const { return LightsBefore(uint32_t(rooms_.size())); }

uint32_t FloorPlan::LightsBefore(uint32_t room) const {
  uint32_t n = 0;
  for (uint32_t i = 0; i < room; ++i) n += uint32_t(rooms_[i].lights.size());
  return n;
}

uint64_t FloorPlan::PlannedTriangles() const {
  uint64_t n = 0;
  for (const PlannedRoom& r : rooms_) n += r.target;
  return n;
}

int FloorPlan::StairRoom(int core) const {
  for (size_t i = 0; i < rooms_.size(); ++i) {
    if (rooms_[i].stair_core == core) return int(i);
  }
  return -1;
}

Status FloorPlan::Check(const std::string& what) const {
  for (size_t i = 0; i < rooms_.size(); ++i) {
    const PlannedRoom& r = rooms_[i];
    if (!(r.lo.x < r.hi.x && r.lo.y < r.hi.y && r.lo.z < r.hi.z)) {
      return Status::InvalidArgument(what + ": room " + Describe(r) + " is empty");
    }
    for (size_t j = 0; j < i; ++j) {
      const PlannedRoom& o = rooms_[j];
      if (r.lo.x < o.hi.x && o.lo.x < r.hi.x && r.lo.y < o.hi.y && o.lo.y < r.hi.y) {
        return Status::InvalidArgument(what + ": rooms " + Describe(r) + " and " + Describe(o) +
                                       " overlap");
      }
    }
    for (const CeilingLight& l : r.lights) {
      double x0, y0, x1, y1;
      LightRect(l, &x0, &y0, &x1, &y1);
      if (x0 < r.lo.x + 0.05 || x1 > r.hi.x - 0.05 || y0 < r.lo.y + 0.05 || y1 > r.hi.y - 0.05) {
        return Status::InvalidArgument(what + ": a light of room " + Describe(r) +
                                       " is not inside it");
      }
      // Over a stairwell a light would shine through the portal.
      if (r.stair_core >= 0 && x0 < r.lo.x + 3.1 && y0 < r.lo.y + 5.6 && y1 > r.lo.y + 2.0) {
        return Status::InvalidArgument(what + ": a light of stair room " + Describe(r) +
                                       " hangs over the stairwells");
      }
    }
    if (r.stair_core >= 0 && (r.hi.x - r.lo.x < 5.0 || r.hi.y - r.lo.y < 7.0)) {
      return Status::InvalidArgument(what + ": stair room " + Describe(r) +
                                     " is smaller than 5 x 7 m");
    }
  }
  std::vector<std::vector<uint32_t>> next(rooms_.size());
  for (const PlannedDoor& d : doors_) {
    if (d.axis < 0) {
      return Status::InvalidArgument(what + ": no room for a door between " +
                                     Describe(rooms_[d.a]) + " and " + Describe(rooms_[d.b]));
    }
    next[d.a].push_back(d.b);
    next[d.b].push_back(d.a);
  }
  std::vector<bool> seen(rooms_.size(), false);
  std::vector<uint32_t> todo = {0};
  seen[0] = true;
  while (!todo.empty()) {
    const uint32_t r = todo.back();
    todo.pop_back();
    for (uint32_t n : next[r]) {
      if (!seen[n]) {
        seen[n] = true;
        todo.push_back(n);
      }
    }
  }
  for (size_t i = 0; i < rooms_.size(); ++i) {
    if (!seen[i]) {
      return Status::InvalidArgument(what + ": room " + Describe(rooms_[i]) + " cannot be reached");
    }
  }
  return Status::OK();
}

std::vector<CeilingLight> LightsInRow(Vec3d lo, Vec3d hi, int n, bool two_rows) {
  std::vector<CeilingLight> lights;
  const bool along_x = hi.x - lo.x >= hi.y - lo.y;
  const int rows = two_rows ? 2 : 1;
  for (int row = 0; row < rows; ++row) {
    const double t = (row + 0.5) / rows;
    for (int i = 0; i < n; ++i) {
      const double s = (i + 0.5) / n;
      CeilingLight l;
      l.x = along_x ? lo.x + (hi.x - lo.x) * s : lo.x + (hi.x - lo.x) * t;
      l.y = along_x ? lo.y + (hi.y - lo.y) * t : lo.y + (hi.y - lo.y) * s;
      l.along_y = along_x;  // the long side across the row
      lights.push_back(l);
    }
  }
  return lights;
}

std::vector<CeilingLight> LightsInGrid(Vec3d lo, Vec3d hi, int nx, int ny) {
  std::vector<CeilingLight> lights;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      lights.push_back(
          {lo.x + (hi.x - lo.x) * (i + 0.5) / nx, lo.y + (hi.y - lo.y) * (j + 0.5) / ny, false});
    }
  }
  return lights;
}

// ---------------------------------------------------------------------------------------------
// StackedPlan

uint32_t StackedPlan::FirstRoomOf(uint32_t floor) const {
  if (floor == 0) return 0;
  return uint32_t(ground.rooms().size() + uint64_t(floor - 1) * upper.rooms().size());
}

uint32_t StackedPlan::FirstLightOf(uint32_t floor) const {
  if (floor == 0) return 0;
  return uint32_t(ground.light_count() + uint64_t(floor - 1) * upper.light_count());
}

uint64_t StackedPlan::PlannedTriangles() const {
  return ground.PlannedTriangles() + uint64_t(floors - 1) * upper.PlannedTriangles();
}

void StackedPlan::Locate(uint32_t id, uint32_t* floor, uint32_t* index) const {
  const uint32_t g = uint32_t(ground.rooms().size());
  if (id < g) {
    *floor = 0;
    *index = id;
    return;
  }
  const uint32_t u = uint32_t(upper.rooms().size());
  *floor = 1 + (id - g) / u;
  *index = (id - g) % u;
}

Status StackedPlan::Check() const {
  CELLAR_RETURN_IF_ERROR(ground.Check(preset + " ground floor"));
  if (floors < 2) return Status::OK();
  CELLAR_RETURN_IF_ERROR(upper.Check(preset + " upper floor"));
  for (const FloorPlan* p : {&ground, &upper}) {
    const FloorPlan& other = p == &ground ? upper : ground;
    for (const PlannedRoom& r : p->rooms()) {
      if (r.stair_core < 0) continue;
      const int o = other.StairRoom(r.stair_core);
      if (o < 0 || other.rooms()[o].lo.x != r.lo.x || other.rooms()[o].lo.y != r.lo.y) {
        return Status::InvalidArgument(preset + ": stair core " + std::to_string(r.stair_core) +
                                       " is not in the same place on every floor");
      }
    }
  }
  return Status::OK();
}

double BudgetWeight(RoomUse use) {
  switch (use) {
    case RoomUse::kArchive:
    case RoomUse::kLibrary:
      return 1.5;  // shelves wall to wall and in the open
    case RoomUse::kConference:
      return 0.6;  // a table in the middle, shelves on the walls only
    case RoomUse::kLounge:
      return 0.8;
    case RoomUse::kOffice:
    case RoomUse::kCorridor:
    case RoomUse::kStairs:
      break;
  }
  return 1.0;
}

void ShareBudget(StackedPlan* plan, uint64_t total) {
  double fixed = 0, weighted_area = 0;
  auto tally = [&](const FloorPlan& p, double copies) {
    for (const PlannedRoom& r : p.rooms()) {
      if (r.target != 0) {
        fixed += copies * double(r.target);
      } else {
        weighted_area += copies * r.Area() * BudgetWeight(r.use);
      }
    }
  };
  tally(plan->ground, 1);
  if (plan->floors > 1) tally(plan->upper, plan->floors - 1);
  const double density =
      weighted_area > 0 ? std::max(0.0, double(total) - fixed) / weighted_area : 0;
  for (FloorPlan* p : {&plan->ground, &plan->upper}) {
    for (PlannedRoom& r : p->mutable_rooms()) {
      if (r.target == 0)
        r.target = uint64_t(std::llround(density * r.Area() * BudgetWeight(r.use)));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Building one room

namespace {

void Furnish(const PlannedRoom& r, const StackedPlan& plan, RoomFurnisher& fu) {
  const double area = r.Area();
  RoomBuilder& b = fu.builder();
  const Palette& p = fu.palette();
  if (r.showcase_door_x) {
    // In sight of the default view, on either side of the door: a workstation and a plant to
    // the west (left), a full bookshelf to the east. Positions along the north wall run west
    // from its east end; the door's clear zone reaches 0.8 m from the door's centre.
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
  const double length = std::max(r.hi.x - r.lo.x, r.hi.y - r.lo.y);
  const double width = std::min(r.hi.x - r.lo.x, r.hi.y - r.lo.y);
  switch (r.use) {
    case RoomUse::kOffice: {
      const int workstations = std::clamp(int(std::lround(area / 16)), 1, 8);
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
      fu.TopUp(r.target, plan.office_shelf, area > 40);
      break;
    }
    case RoomUse::kArchive:
      for (int i = 0; i < 6; ++i) fu.FilingCabinet();
      fu.Workstation();
      fu.TopUp(r.target, plan.library_shelf, true);
      break;
    case RoomUse::kLibrary: {
      const int tables = std::clamp(int(area / 60), 1, 10);
      for (int i = 0; i < tables; ++i) {
        fu.Free(kReadingTableSize, int(fu.rng().Below(2)), 0.7, 1.2,
                [&](const Frame& f) { AddReadingTable(b, f, p, fu.rng()); });
      }
      fu.Free(kGlobeSize, 0, 0.5, 1.2, [&](const Frame& f) { AddGlobe(b, f, p); });
      fu.Lounge();
      fu.FloorLamp();
      fu.FloorLamp();
      fu.Plant();
      fu.Plant();
      fu.TopUp(r.target, plan.library_shelf, true);
      break;
    }
    case RoomUse::kConference: {
      // The longest table that leaves a metre around it.
      const int per_side = std::clamp(int((length - 2.0 - 1.5) / 0.7), 2, 10);
      const bool along_x = r.hi.x - r.lo.x >= r.hi.y - r.lo.y;
      fu.Free(ConferenceTableSize(per_side), along_x ? 0 : 1, 0.6, 1.0,
              [&](const Frame& f) { AddConferenceTable(b, f, per_side, p, fu.rng()); });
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
      if (width > 6) fu.Lounge();
      fu.TopUp(r.target, plan.office_shelf, false);
      break;
    }
    case RoomUse::kLounge:
      fu.Lounge();
      fu.Lounge();
      fu.FloorLamp();
      fu.FloorLamp();
      for (int i = 0; i < 3; ++i) fu.Plant();
      fu.Bench();
      fu.LowCabinet();
      fu.TrashBin();
      fu.TopUp(r.target, plan.office_shelf, area > 50);
      break;
    case RoomUse::kCorridor:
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
    case RoomUse::kStairs:
      fu.Plant();
      fu.Bench();
      fu.FireExtinguisher();
      fu.NoticeBoard();
      fu.CoatStand();
      fu.TopUp(r.target, plan.office_shelf, false);
      break;
  }
}

}  // namespace

Status BuildPlannedRoom(const StackedPlan& plan, uint32_t id, uint64_t seed, Room* out) {
  uint32_t floor, index;
  plan.Locate(id, &floor, &index);
  const FloorPlan& fp = plan.PlanOf(floor);
  const double z0 = floor * plan.storey;
  PlannedRoom r = fp.rooms()[index];
  r.lo.z += z0;
  r.hi.z += z0;
  const uint32_t first_room = plan.FirstRoomOf(floor);
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) about "F" + std::to_string(...).
  std::string name = "F";
  name += std::to_string(floor);
  name += ' ';
  name += r.name;

  RoomBuilder b(id, name, floor, r.lo);
  const Palette p = Palette::AddTo(b);
  SplitMix64 rng = SplitMix64::ForStream(seed, id);
  FloorSpace space(r.lo, r.hi);

  std::vector<ShellOpening> openings;
  for (const PlannedDoor& d : fp.doors()) {
    if (d.a != index && d.b != index) continue;
    const uint32_t other = first_room + (d.a == index ? d.b : d.a);
    const bool min_side = d.plane == Axis(r.lo, d.axis);
    if (!min_side && d.plane != Axis(r.hi, d.axis)) {
      return Status::InvalidArgument(plan.preset + ": a door of " + name + " is not on its walls");
    }
    ShellOpening so;
    so.face = ShellFace(2 * d.axis + (min_side ? 0 : 1));
    so.hole = WallOpening{d.u0, d.u1, r.lo.z, r.lo.z + d.height, other};
    openings.push_back(so);
    // Keep the doorway free on this side: 30 cm beyond each jamb, 1.3 m into the room.
    const double d0 = d.plane, d1 = d.plane + (min_side ? 1.3 : -1.3);
    const double u0 = d.u0 - 0.3, u1 = d.u1 + 0.3;
    space.KeepClear(d.axis == 0
                        ? Box3{{std::min(d0, d1), u0, r.lo.z}, {std::max(d0, d1), u1, r.hi.z}}
                        : Box3{{u0, std::min(d0, d1), r.lo.z}, {u1, std::max(d0, d1), r.hi.z}});
  }
  // Stairwells: up through the ceiling to the same core on the floor above, down through the
  // floor to the one below.
  std::optional<StairwellGeometry> up, down;
  if (r.stair_core >= 0) {
    if (floor + 1 < plan.floors) {
      up = kStairwells[floor % 2].Shifted(r.lo.x, r.lo.y);
      const uint32_t above =
          plan.FirstRoomOf(floor + 1) + uint32_t(plan.PlanOf(floor + 1).StairRoom(r.stair_core));
      openings.push_back({ShellFace::kCeiling,
                          WallOpening{up->hole_x0, up->hole_x1, up->hole_y0, up->hole_y1, above}});
    }
    if (floor > 0) {
      down = kStairwells[(floor - 1) % 2].Shifted(r.lo.x, r.lo.y);
      const uint32_t below =
          plan.FirstRoomOf(floor - 1) + uint32_t(plan.PlanOf(floor - 1).StairRoom(r.stair_core));
      openings.push_back({ShellFace::kFloor, WallOpening{down->hole_x0, down->hole_x1,
                                                         down->hole_y0, down->hole_y1, below}});
      space.KeepClear(Box3{{down->hole_x0 - 0.05, down->hole_y0 - 0.05, r.lo.z},
                           {down->hole_x1 + 0.05, down->hole_y1 + 0.05, r.hi.z}});
    }
  }
  if (floor == 0) {
    for (const auto& [room, zone] : plan.view_zones) {
      if (room == id) space.KeepClear(zone);
    }
  }

  uint16_t floor_material = p.carpet;
  switch (r.use) {
    case RoomUse::kCorridor:
    case RoomUse::kStairs:
      floor_material = p.tiles;
      break;
    case RoomUse::kLibrary:
    case RoomUse::kConference:
    case RoomUse::kLounge:
      floor_material = p.wood_floor;
      break;
    case RoomUse::kOffice:
    case RoomUse::kArchive:
      break;
  }
  CELLAR_RETURN_IF_ERROR(b.AddShell(r.lo, r.hi,
                                    {p.wall_paint, p.wall_paint, p.wall_paint, p.wall_paint,
                                     floor_material, p.ceiling_paint},
                                    openings)
                             .WithContext(name));
  uint32_t light = plan.FirstLightOf(floor) + fp.LightsBefore(index);
  for (const CeilingLight& l : r.lights) {
    double x0, y0, x1, y1;
    LightRect(l, &x0, &y0, &x1, &y1);
    // Emitting downward: Cross(edge_u, edge_v) = -z.
    b.AddRectLight(light++, {x0, y0, r.hi.z - 0.01}, {0, y1 - y0, 0}, {x1 - x0, 0, 0}, kLightPower);
  }
  if (up) AddStairFlight(b, space, p, r.lo.z, *up);
  if (down) AddStairwellRailing(b, space, p, r.lo.z, *down);

  RoomFurnisher furnisher(b, space, p, rng);
  Furnish(r, plan, furnisher);
  if (b.dropped_triangles() != 0) {
    return Status::InvalidArgument(name + ": " + std::to_string(b.dropped_triangles()) +
                                   " degenerate triangles");
  }
  *out = b.Finish();
  return Status::OK();
}

Status GenerateStacked(const StackedPlan& plan, uint64_t seed, int threads, BuildingWriter* writer,
                       PresetResult* result) {
  writer->set_total_rooms(plan.room_count());
  CELLAR_RETURN_IF_ERROR(writer->WriteRooms(
      0, plan.room_count(), threads,
      [&](uint32_t id, Room* room) { return BuildPlannedRoom(plan, id, seed, room); }));
  result->floors = plan.floors;
  result->views = plan.views;
  return Status::OK();
}

}  // namespace cellar
