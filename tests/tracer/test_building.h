// Hand-built buildings for the plan and effect tests: a room builder (axis-aligned quads, boxes,
// portals, point lights) and a writer that stores the rooms as a building database, so that every
// expected number follows from geometry written in the test.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "schema/building_db.h"
#include "tests/engine/test_util.h"

namespace cellar::test_building {

class RoomBuilder {
 public:
  RoomBuilder(uint32_t id, Vec3d origin) {
    room_.id = id;
    room_.name = "room" + std::to_string(id);
    room_.origin = origin;
  }

  uint16_t AddMaterial(Vec3f albedo, MaterialKind kind = MaterialKind::kDiffuse) {
    Material m;
    m.kind = kind;
    m.albedo = albedo;
    m.name = std::to_string(room_.materials.size());  // ("m" + ... trips GCC 12's -Wrestrict)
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
  // (cyclic order).
  void AxisQuad(int axis, float at, float lo0, float hi0, float lo1, float hi1, uint16_t mat) {
    auto point = [&](float u, float v) {
      Vec3f p;
      p[axis] = at;
      p[(axis + 1) % 3] = u;
      p[(axis + 2) % 3] = v;
      return p;
    };
    Quad(point(lo0, lo1), point(hi0, lo1), point(hi0, hi1), point(lo0, hi1), mat);
  }

  // The faces of the box [lo, hi], each with its own material: floor (z = lo), ceiling (z = hi),
  // walls. `skip_x_hi` leaves the wall x = hi.x to the caller.
  void Box(Vec3f lo, Vec3f hi, uint16_t floor, uint16_t ceiling, uint16_t walls,
           bool skip_x_hi = false) {
    AxisQuad(2, lo.z, lo.x, hi.x, lo.y, hi.y, floor);
    AxisQuad(2, hi.z, lo.x, hi.x, lo.y, hi.y, ceiling);
    AxisQuad(0, lo.x, lo.y, hi.y, lo.z, hi.z, walls);
    AxisQuad(1, lo.y, lo.z, hi.z, lo.x, hi.x, walls);
    AxisQuad(1, hi.y, lo.z, hi.z, lo.x, hi.x, walls);
    if (!skip_x_hi) AxisQuad(0, hi.x, lo.y, hi.y, lo.z, hi.z, walls);
  }

  // Portal triangles come after every other triangle.
  void Portal(int axis, float at, float lo0, float hi0, float lo1, float hi1, uint32_t to) {
    cellar::Portal p;
    p.neighbour = to;
    p.first_triangle = uint32_t(room_.triangles.size());
    p.triangle_count = 2;
    AxisQuad(axis, at, lo0, hi0, lo1, hi1, kPortalMaterial);
    room_.portals.push_back(p);
  }

  void PointLight(uint32_t id, Vec3f position, Vec3f power) {
    Light l;
    l.id = id;
    l.kind = LightKind::kPoint;
    l.position = position;
    l.power = power;
    room_.lights.push_back(l);
  }

  Room& room() { return room_; }

 private:
  Room room_;
};

// A 4 x 4 x 3 m room at `origin` with a door (y in [1.5, 2.5], z in [0, 2.1]) to `to` in its wall
// x = 4 when `door_at_x_hi`, in its wall x = 0 otherwise (then the wall x = 4 is closed).
inline RoomBuilder RoomWithDoor(uint32_t id, Vec3d origin, uint32_t to, bool door_at_x_hi,
                                Vec3f albedo) {
  RoomBuilder b(id, origin);
  const uint16_t m = b.AddMaterial(albedo);
  const float x = door_at_x_hi ? 4.0f : 0.0f;
  b.AxisQuad(2, 0, 0, 4, 0, 4, m);
  b.AxisQuad(2, 3, 0, 4, 0, 4, m);
  b.AxisQuad(1, 0, 0, 3, 0, 4, m);
  b.AxisQuad(1, 4, 0, 3, 0, 4, m);
  b.AxisQuad(0, door_at_x_hi ? 0.0f : 4.0f, 0, 4, 0, 3, m);
  b.AxisQuad(0, x, 0, 1.5f, 0, 3, m);
  b.AxisQuad(0, x, 2.5f, 4, 0, 3, m);
  b.AxisQuad(0, x, 1.5f, 2.5f, 2.1f, 3, m);
  b.Portal(0, x, 1.5f, 2.5f, 0, 2.1f, to);
  return b;
}

// A closed 3 m box at `origin` with one material.
inline RoomBuilder ClosedBox(uint32_t id, Vec3d origin, Vec3f albedo) {
  RoomBuilder b(id, origin);
  const uint16_t m = b.AddMaterial(albedo);
  b.Box({0, 0, 0}, {3, 3, 3}, m, m, m);
  return b;
}

// Five rooms: 0 (a 100 W light and a floor mirror) joined by a door to 1 (dark); 2 closed, dark,
// with a mirror; 3 closed with a light of zero power; 4 closed with a 50 W light, no mirror.
inline std::vector<Room> FiveRooms() {
  RoomBuilder r0 = RoomWithDoor(0, {0, 0, 0}, 1, /*door_at_x_hi=*/true, {0.5f, 0.5f, 0.5f});
  const uint16_t mirror = r0.AddMaterial({0.9f, 0.9f, 0.9f}, MaterialKind::kMirror);
  r0.AxisQuad(2, 0.01f, 1.5f, 2.5f, 1.5f, 2.5f, mirror);
  r0.PointLight(0, {2, 2, 2.5f}, {100, 100, 100});
  RoomBuilder r1 = RoomWithDoor(1, {4, 0, 0}, 0, /*door_at_x_hi=*/false, {0.5f, 0.5f, 0.5f});
  RoomBuilder r2 = ClosedBox(2, {20, 0, 0}, {0.5f, 0.5f, 0.5f});
  const uint16_t m2 = r2.AddMaterial({0.9f, 0.9f, 0.9f}, MaterialKind::kMirror);
  r2.AxisQuad(2, 0.01f, 1, 2, 1, 2, m2);
  RoomBuilder r3 = ClosedBox(3, {40, 0, 0}, {0.5f, 0.5f, 0.5f});
  r3.PointLight(1, {1.5f, 1.5f, 1.5f}, {0, 0, 0});
  RoomBuilder r4 = ClosedBox(4, {60, 0, 0}, {0.5f, 0.5f, 0.5f});
  r4.PointLight(2, {1.5f, 1.5f, 1.5f}, {50, 50, 50});
  return {r0.room(), r1.room(), r2.room(), r3.room(), r4.room()};
}

// Writes the rooms as a building (ids must be 0..n-1 in order) and opens it again.
inline std::unique_ptr<BuildingDb> WriteBuilding(const std::string& dir,
                                                 const std::vector<Room>& rooms) {
  std::unique_ptr<BuildingDb> db;
  BuildingOpenOptions o;
  o.sync = SyncMode::kNone;
  EXPECT_OK(BuildingDb::Create(dir, o, &db));
  EXPECT_OK(db->env().Update([&](WriteTransaction& txn) -> Status {
    BuildingMeta meta;
    meta.room_count = uint32_t(rooms.size());
    meta.generator = "test_building";
    for (const Room& r : rooms) {
      CELLAR_RETURN_IF_ERROR(WriteRoom(txn, db->tables(), r));
      meta.light_count += uint32_t(r.lights.size());
    }
    return WriteBuildingMeta(txn, db->tables(), meta);
  }));
  db.reset();
  EXPECT_OK(BuildingDb::Open(dir, o, &db));
  return db;
}

}  // namespace cellar::test_building
