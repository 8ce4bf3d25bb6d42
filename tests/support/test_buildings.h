// Small buildings written by hand or generated, for the tests of every module above schema/: a
// room builder (axis-aligned quads, boxes, portals, point and rect lights) whose rooms
// WriteBuilding stores as a building database, so that every expected number follows from
// geometry written in the test, and GeneratedBuilding, a preset of the modeler in a fresh database.
//
// (modeler/room_builder.h is the modeler's own builder, in world coordinates with shared vertices;
// this one writes each quad's four vertices as given, in the room's frame, so that a test controls
// every triangle.)
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "base/math.h"
#include "modeler/generate.h"
#include "schema/building_db.h"
#include "schema/room.h"
#include "schema/trace_records.h"

namespace cellar::test_building {

// The walls x = lo.x and x = hi.x that RoomBuilder::Box leaves out.
struct BoxOpenings {
  bool x_lo = false;
  bool x_hi = false;
};

// Builds one room in its local frame. Each quad is two triangles, (a, b, c) and (a, c, d).
class RoomBuilder {
 public:
  RoomBuilder(uint32_t id, Vec3d origin) {
    room_.id = id;
    room_.name = "room" + std::to_string(id);
    room_.origin = origin;
  }

  // Materials are named "m0", "m1", ... in the order they are added.
  uint16_t AddMaterial(Vec3f albedo, MaterialKind kind = MaterialKind::kDiffuse,
                       Vec3f emission = {0, 0, 0}) {
    Material m;
    m.kind = kind;
    m.albedo = albedo;
    m.emission = emission;
    m.name = "m";  // (not "m" + std::to_string(...), which trips GCC 12's -Wrestrict)
    m.name += std::to_string(room_.materials.size());
    room_.materials.push_back(m);
    return uint16_t(room_.materials.size() - 1);
  }

  void Quad(Vec3f a, Vec3f b, Vec3f c, Vec3f d, uint16_t material) {
    const uint32_t base = uint32_t(room_.vertices.size());
    for (Vec3f v : {a, b, c, d}) room_.vertices.push_back(v);
    room_.triangles.push_back(Triangle{{base, base + 1, base + 2}});
    room_.triangles.push_back(Triangle{{base, base + 2, base + 3}});
    room_.triangle_material.push_back(material);
    room_.triangle_material.push_back(material);
  }

  // The rectangle on the plane `axis` = at spanning [lo0, hi0] x [lo1, hi1] in the next two axes
  // in cyclic order: (y, z) for axis 0, (z, x) for axis 1, (x, y) for axis 2. It is cut into
  // cuts x cuts quads (inner edges for rays to graze) whose outer corners are exactly the
  // rectangle's.
  void AxisQuad(int axis, float at, float lo0, float hi0, float lo1, float hi1, uint16_t mat,
                int cuts = 1) {
    auto point = [&](float u, float v) {
      Vec3f p;
      p[axis] = at;
      p[(axis + 1) % 3] = u;
      p[(axis + 2) % 3] = v;
      return p;
    };
    auto cut = [cuts](float lo, float hi, int i) {
      if (i == 0) return lo;
      if (i == cuts) return hi;
      return lo + (hi - lo) * float(i) / float(cuts);
    };
    for (int i = 0; i < cuts; ++i) {
      for (int j = 0; j < cuts; ++j) {
        const float u0 = cut(lo0, hi0, i), u1 = cut(lo0, hi0, i + 1);
        const float v0 = cut(lo1, hi1, j), v1 = cut(lo1, hi1, j + 1);
        Quad(point(u0, v0), point(u1, v0), point(u1, v1), point(u0, v1), mat);
      }
    }
  }

  // The faces of the box [lo, hi], each cut into cuts x cuts quads, in this order: floor
  // (z = lo.z), ceiling (z = hi.z), then the walls x = lo.x, y = lo.y, y = hi.y and x = hi.x.
  // The walls `open` names are left to the caller (a wall with a door, say).
  void Box(Vec3f lo, Vec3f hi, uint16_t floor, uint16_t ceiling, uint16_t walls,
           BoxOpenings open = {}, int cuts = 1) {
    AxisQuad(2, lo.z, lo.x, hi.x, lo.y, hi.y, floor, cuts);
    AxisQuad(2, hi.z, lo.x, hi.x, lo.y, hi.y, ceiling, cuts);
    if (!open.x_lo) AxisQuad(0, lo.x, lo.y, hi.y, lo.z, hi.z, walls, cuts);
    AxisQuad(1, lo.y, lo.z, hi.z, lo.x, hi.x, walls, cuts);
    AxisQuad(1, hi.y, lo.z, hi.z, lo.x, hi.x, walls, cuts);
    if (!open.x_hi) AxisQuad(0, hi.x, lo.y, hi.y, lo.z, hi.z, walls, cuts);
  }
  // The same six faces, all of one material.
  void Box(Vec3f lo, Vec3f hi, uint16_t material, int cuts = 1) {
    Box(lo, hi, material, material, material, BoxOpenings{}, cuts);
  }

  // A portal to room `to` over the rectangle of AxisQuad. Portal triangles must be contiguous and
  // come after every other triangle: add portals last.
  void Portal(int axis, float at, float lo0, float hi0, float lo1, float hi1, uint32_t to) {
    cellar::Portal p;
    p.neighbour = to;
    p.first_triangle = uint32_t(room_.triangles.size());
    p.triangle_count = 2;
    AxisQuad(axis, at, lo0, hi0, lo1, hi1, kPortalMaterial);
    room_.portals.push_back(p);
  }

  // An isotropic point light at a room-local position.
  void PointLight(uint32_t id, Vec3f position, Vec3f power) {
    Light l;
    l.id = id;
    l.kind = LightKind::kPoint;
    l.position = position;
    l.power = power;
    room_.lights.push_back(l);
  }

  // A rect light facing down (-z) at height z over [x0, x0 + sx] x [y0, y0 + sy], and its visible
  // panel: a quad of a new black material whose emission is the light's radiance.
  void CeilingRectLight(uint32_t id, float x0, float y0, float z, float sx, float sy, Vec3f power) {
    Light l;
    l.id = id;
    l.kind = LightKind::kRect;
    l.position = {x0, y0, z};
    l.edge_u = {0, sy, 0};  // Cross(+y, +x) = -z: emits downwards
    l.edge_v = {sx, 0, 0};
    l.power = power;
    room_.lights.push_back(l);
    const Vec3f radiance = power / float(kPi * sx * sy);
    const uint16_t panel = AddMaterial({0, 0, 0}, MaterialKind::kDiffuse, radiance);
    AxisQuad(2, z, x0, x0 + sx, y0, y0 + sy, panel);
  }

  Room& room() { return room_; }

 private:
  Room room_;
};

// The door of the rooms below: y in [1.5, 2.5], z in [0, 2.1], in a wall x = const of a room
// 4 m deep (y) and 3 m high.
constexpr float kDoorY0 = 1.5f, kDoorY1 = 2.5f, kDoorZ1 = 2.1f;

// The wall x = `at` of such a room around the door, which is left open (the caller adds a portal
// or nothing).
void WallWithDoor(RoomBuilder* b, float at, uint16_t mat);

// A 4 x 4 x 3 m room at `origin` with a door (y in [1.5, 2.5], z in [0, 2.1]) to `to` in its wall
// x = 4 when `door_at_x_hi`, in its wall x = 0 otherwise (then the wall x = 4 is closed).
RoomBuilder RoomWithDoor(uint32_t id, Vec3d origin, uint32_t to, bool door_at_x_hi, Vec3f albedo);

// A closed 3 m box at `origin` with one material.
RoomBuilder ClosedBox(uint32_t id, Vec3d origin, Vec3f albedo);

// Five rooms: 0 (a 100 W light and a floor mirror) joined by a door to 1 (dark); 2 closed, dark,
// with a mirror; 3 closed with a light of zero power; 4 closed with a 50 W light, no mirror.
std::vector<Room> FiveRooms();

// What WriteBuilding stores beside the rooms.
struct BuildingContents {
  // Each room is checked by Room::Validate first, and nothing is written when one fails. Off by
  // default: a test of broken rooms needs the loader to refuse them.
  bool validate = false;
  // The light-visibility record of room i (rooms without one get none), as if a trace had found it.
  std::vector<std::vector<VisibleLight>> light_visibility;
  // A finished trace that stored no photon (a default TraceConfig, no emission progress, no
  // pending block): the light visibility above stands for what it found.
  bool traced = false;
  // The building's bounds in its meta record.
  Vec3d bounds_lo{0, 0, 0}, bounds_hi{0, 0, 0};
};

// Writes the rooms as a building (ids must be 0..n-1 in order) in a new database at `dir` and
// opens it again; nullptr (and a failed test) on error.
std::unique_ptr<BuildingDb> WriteBuilding(const std::string& dir, const std::vector<Room>& rooms,
                                          const BuildingContents& contents = {});

// Rooms 0 and 1 of RoomWithDoor side by side (room 1's frame at x = 4), dark, written as a
// building, and a 100 W point light 1 m under room 1's floor, at (6, 2, -1), in room 0's
// light-visibility record, as if photons had brought it: the renderer and `probe --direct rays`
// send shadow rays to it from room 0. None of its light reaches room 0: a segment from room 0 to
// it meets room 0's floor or, through the door, room 1's floor. From the point (0, y, 2 + 3 h) of
// room 0's wall x = 0 the segment crosses the door plane at ((y + 4) / 3, h): a point with h just
// above 0 sends its shadow ray over the threshold, heading down to room 1's floor.
constexpr float kLightUnderTheFloorPower = 100;
std::unique_ptr<BuildingDb> TwoRoomsOverALight(const std::string& dir);

}  // namespace cellar::test_building

namespace cellar {

// `options` generated into a new database at `dir` (SyncMode::kNone), reopened so that its meta is
// loaded; nullptr (and a failed test) when it cannot be created, generated or opened.
std::unique_ptr<BuildingDb> GeneratedBuilding(const std::string& dir,
                                              const GenerateOptions& options);
// The preset `preset` with the default seed and floors.
std::unique_ptr<BuildingDb> GeneratedBuilding(const std::string& dir, const std::string& preset);

// The ids of the lights in each room's light-visibility record (empty for a room without one).
std::vector<std::vector<uint32_t>> LightIdsByRoom(BuildingDb& db);

}  // namespace cellar
