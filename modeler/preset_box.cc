// box: the analytic test scene. One closed 4 x 4 x 3 m room whose every surface is diffuse with
// albedo exactly 0.5, lit by one isotropic 100 W point light at its centre and nothing else, so
// the irradiance everywhere has a closed form (direct term plus a geometric series of bounces).

#include "modeler/presets.h"
#include "modeler/room_builder.h"

namespace cellar {

Status GenerateBox(BuildingWriter* writer, PresetResult* result) {
  writer->set_total_rooms(1);
  const Vec3d lo{0, 0, 0}, hi{4, 4, 3};
  RoomBuilder b(0, "box", 0, lo);
  Material grey;
  grey.albedo = {0.5f, 0.5f, 0.5f};
  grey.name = "grey 0.5";
  const uint16_t m = b.AddMaterial(grey);
  CELLAR_RETURN_IF_ERROR(b.AddShell(lo, hi, {m, m, m, m, m, m}, {}));
  b.AddPointLight(0, {2, 2, 1.5}, {100, 100, 100});
  CELLAR_RETURN_IF_ERROR(writer->WriteRoom(b.Finish()));

  View view;
  view.name = "default";
  view.room = 0;
  view.eye = {0.4, 0.4, 1.7};
  view.target = {3.6, 3.6, 1.2};
  view.vertical_fov_degrees = 70.0f;
  result->floors = 1;
  result->views = {view};
  return Status::OK();
}

}  // namespace cellar
