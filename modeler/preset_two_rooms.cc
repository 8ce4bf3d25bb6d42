// two-rooms and two-rooms-merged: the portal machinery against plain tracing.
//
// two-rooms is room 0 = [0,4] x [0,4] x [0,3] and room 1 = [4,8] x [0,4] x [0,3]; the wall at x = 4
// has a 1 m x 2.1 m door centred at y = 2, covered by portal triangles in both rooms. A 100 W point
// light hangs in room 0 and a table stands in room 1. two-rooms-merged emits exactly the same
// triangles through exactly the same code, into one room with origin (0,0,0), with the door hole
// left open: the two buildings differ only by the portal, so any difference in their lighting is
// the portal's doing.

#include "modeler/presets.h"
#include "modeler/room_builder.h"

namespace cellar {
namespace {

constexpr double kDoorY0 = 1.5, kDoorY1 = 2.5, kDoorTop = 2.1;

struct TwoRoomsMaterials {
  uint16_t wall, ceiling, floor, wood;
};

TwoRoomsMaterials AddMaterials(RoomBuilder& b) {
  auto diffuse = [&](const char* name, Vec3f albedo) {
    Material m;
    m.albedo = albedo;
    m.name = name;
    return b.AddMaterial(m);
  };
  TwoRoomsMaterials m;
  m.wall = diffuse("white paint", {0.72f, 0.71f, 0.68f});
  m.ceiling = diffuse("ceiling paint", {0.78f, 0.78f, 0.76f});
  m.floor = diffuse("oak floor", {0.42f, 0.32f, 0.22f});
  m.wood = diffuse("walnut", {0.52f, 0.38f, 0.24f});
  return m;
}

// One of the two 4 x 4 x 3 m cells; `door_face` is its wall at x = 4 and `door_to` the room behind
// the door (empty: the door is left open).
Status AddCell(RoomBuilder& b, const TwoRoomsMaterials& m, double x0, ShellFace door_face,
               std::optional<uint32_t> door_to) {
  ShellOpening door;
  door.face = door_face;
  door.hole = WallOpening{kDoorY0, kDoorY1, 0.0, kDoorTop, door_to};
  return b.AddShell({x0, 0, 0}, {x0 + 4, 4, 3},
                    {m.wall, m.wall, m.wall, m.wall, m.floor, m.ceiling}, {door});
}

// A table in room 1: a box top on four cylindrical legs.
void AddTable(RoomBuilder& b, const TwoRoomsMaterials& m) {
  // 2 mm above the floor, so the legs' end caps are not coplanar with it.
  const Frame f = Frame::At({5.4, 1.4, 0.002});
  const double w = 1.2, d = 1.2, h = 0.75;
  b.AddBox(f, {0, 0, h - 0.04}, {w, d, h}, m.wood);
  for (double x : {0.07, w - 0.07}) {
    for (double y : {0.07, d - 0.07}) b.AddCylinder(f, {x, y, 0}, 0.03, h - 0.04, 16, m.wood);
  }
}

}  // namespace

Status GenerateTwoRooms(bool merged, BuildingWriter* writer, PresetResult* result) {
  const Vec3f power{100, 100, 100};
  const Vec3d light_at{2, 2, 2.5};
  if (merged) {
    writer->set_total_rooms(1);
    RoomBuilder b(0, "two rooms merged", 0, {0, 0, 0});
    const TwoRoomsMaterials m = AddMaterials(b);
    CELLAR_RETURN_IF_ERROR(AddCell(b, m, 0, ShellFace::kEast, std::nullopt));
    CELLAR_RETURN_IF_ERROR(AddCell(b, m, 4, ShellFace::kWest, std::nullopt));
    AddTable(b, m);
    b.AddPointLight(0, light_at, power);
    CELLAR_RETURN_IF_ERROR(writer->WriteRoom(b.Finish()));
  } else {
    writer->set_total_rooms(2);
    RoomBuilder b0(0, "room 0", 0, {0, 0, 0});
    const TwoRoomsMaterials m0 = AddMaterials(b0);
    CELLAR_RETURN_IF_ERROR(AddCell(b0, m0, 0, ShellFace::kEast, 1u));
    b0.AddPointLight(0, light_at, power);
    CELLAR_RETURN_IF_ERROR(writer->WriteRoom(b0.Finish()));

    RoomBuilder b1(1, "room 1", 0, {4, 0, 0});
    const TwoRoomsMaterials m1 = AddMaterials(b1);
    CELLAR_RETURN_IF_ERROR(AddCell(b1, m1, 4, ShellFace::kWest, 0u));
    AddTable(b1, m1);
    CELLAR_RETURN_IF_ERROR(writer->WriteRoom(b1.Finish()));
  }

  View view;
  view.name = "default";
  view.room = 0;
  view.eye = {0.6, 2.0, 1.5};
  view.target = {7.0, 2.0, 0.9};
  view.vertical_fov_degrees = 60.0f;
  result->floors = 1;
  result->views = {view};
  return Status::OK();
}

}  // namespace cellar
