#include "tests/support/test_buildings.h"

#include <gtest/gtest.h>

#include "schema/meta_records.h"
#include "schema/trace_records.h"
#include "tests/support/status_matchers.h"

namespace cellar::test_building {

void WallWithDoor(RoomBuilder* b, float at, uint16_t mat) {
  b->AxisQuad(0, at, 0, kDoorY0, 0, 3, mat);
  b->AxisQuad(0, at, kDoorY1, 4, 0, 3, mat);
  b->AxisQuad(0, at, kDoorY0, kDoorY1, kDoorZ1, 3, mat);
}

RoomBuilder RoomWithDoor(uint32_t id, Vec3d origin, uint32_t to, bool door_at_x_hi, Vec3f albedo) {
  RoomBuilder b(id, origin);
  const uint16_t m = b.AddMaterial(albedo);
  const float x = door_at_x_hi ? 4.0f : 0.0f;
  b.Box({0, 0, 0}, {4, 4, 3}, m, m, m, {.x_lo = !door_at_x_hi, .x_hi = door_at_x_hi});
  WallWithDoor(&b, x, m);
  b.Portal(0, x, kDoorY0, kDoorY1, 0, kDoorZ1, to);
  return b;
}

RoomBuilder ClosedBox(uint32_t id, Vec3d origin, Vec3f albedo) {
  RoomBuilder b(id, origin);
  const uint16_t m = b.AddMaterial(albedo);
  b.Box({0, 0, 0}, {3, 3, 3}, m);
  return b;
}

std::vector<Room> FiveRooms() {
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

std::unique_ptr<BuildingDb> WriteBuilding(const std::string& dir, const std::vector<Room>& rooms,
                                          const BuildingContents& contents) {
  std::unique_ptr<BuildingDb> db;
  BuildingOpenOptions o;
  o.sync = SyncMode::kNone;
  Status s = BuildingDb::Create(dir, o, &db);
  EXPECT_OK(s);
  if (!s.ok()) return nullptr;
  s = db->env().Update([&](WriteTransaction& txn) -> Status {
    BuildingMeta meta;
    meta.room_count = uint32_t(rooms.size());
    meta.bounds_lo = contents.bounds_lo;
    meta.bounds_hi = contents.bounds_hi;
    meta.generator = "test_building";
    for (const Room& r : rooms) {
      if (contents.validate) CELLAR_RETURN_IF_ERROR(r.Validate());
      CELLAR_RETURN_IF_ERROR(WriteRoom(txn, db->tables(), r));
      meta.light_count += uint32_t(r.lights.size());
    }
    for (size_t i = 0; i < contents.light_visibility.size(); ++i) {
      CELLAR_RETURN_IF_ERROR(
          WriteLightVisibility(txn, db->tables(), uint32_t(i), contents.light_visibility[i]));
    }
    if (contents.traced) CELLAR_RETURN_IF_ERROR(WriteTraceConfig(txn, db->tables(), TraceConfig()));
    return WriteBuildingMeta(txn, db->tables(), meta);
  });
  EXPECT_OK(s);
  if (!s.ok()) return nullptr;
  db.reset();
  s = BuildingDb::Open(dir, o, &db);
  EXPECT_OK(s);
  if (!s.ok()) return nullptr;
  return db;
}

std::unique_ptr<BuildingDb> TwoRoomsOverALight(const std::string& dir) {
  const Vec3f grey{0.5f, 0.5f, 0.5f};
  std::unique_ptr<BuildingDb> db =
      WriteBuilding(dir, {RoomWithDoor(0, {0, 0, 0}, 1, /*door_at_x_hi=*/true, grey).room(),
                          RoomWithDoor(1, {4, 0, 0}, 0, /*door_at_x_hi=*/false, grey).room()});
  VisibleLight v;
  v.room = 1;
  v.room_origin = {4, 0, 0};
  v.light.id = 0;
  v.light.kind = LightKind::kPoint;
  v.light.position = {2, 2, -1};
  v.light.power = {kLightUnderTheFloorPower, kLightUnderTheFloorPower, kLightUnderTheFloorPower};
  EXPECT_OK(db->env().Update(
      [&](WriteTransaction& txn) { return WriteLightVisibility(txn, db->tables(), 0, {v}); }));
  return db;
}

}  // namespace cellar::test_building

namespace cellar {

std::unique_ptr<BuildingDb> GeneratedBuilding(const std::string& dir,
                                              const GenerateOptions& options) {
  BuildingOpenOptions open;
  open.sync = SyncMode::kNone;
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Create(dir, open, &db);
  EXPECT_OK(s);
  if (!s.ok()) return nullptr;
  s = Generate(options, db.get());
  EXPECT_TRUE(s.ok()) << options.preset << ": " << s.ToString();
  if (!s.ok()) return nullptr;
  db.reset();
  s = BuildingDb::Open(dir, open, &db);
  EXPECT_OK(s);
  if (!s.ok()) return nullptr;
  return db;
}

std::unique_ptr<BuildingDb> GeneratedBuilding(const std::string& dir, const std::string& preset) {
  GenerateOptions options;
  options.preset = preset;
  return GeneratedBuilding(dir, options);
}

std::vector<std::vector<uint32_t>> LightIdsByRoom(BuildingDb& db) {
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  std::vector<std::vector<uint32_t>> out(db.meta().room_count);
  for (uint32_t r = 0; r < out.size(); ++r) {
    std::vector<VisibleLight> v;
    EXPECT_OK(ReadLightVisibility(rt, db.tables(), r, &v));
    for (const VisibleLight& l : v) out[r].push_back(l.light.id);
  }
  return out;
}

}  // namespace cellar
