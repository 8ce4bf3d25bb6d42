#include "render/room_lights.h"

#include <set>

#include "base/math.h"

namespace cellar {

ShadingLight PlaceLight(const Light& l, Vec3f offset) {
  ShadingLight s;
  s.id = l.id;
  s.rect = l.kind == LightKind::kRect;
  s.position = l.position + offset;
  s.edge_u = l.edge_u;
  s.edge_v = l.edge_v;
  if (s.rect) {
    const Vec3f n = Cross(l.edge_u, l.edge_v);
    const float len = Length(n);
    s.normal = len > 0 ? n / len : Vec3f{0, 0, 1};
    s.scale = l.power / kPiF;
    if (!(len > 0)) s.scale = {0, 0, 0};  // a degenerate rectangle emits nothing
  } else if (l.kind == LightKind::kGoniometric && l.intensity) {
    s.intensity = l.intensity;
    s.scale = l.power / float(l.intensity->total());
  } else {
    s.scale = l.power / (4 * kPiF);
  }
  return s;
}

Status ReadRoomLights(const Transaction& txn, const BuildingTables& tables, uint32_t room_id,
                      const Room& room, std::vector<RoomLight>* lights) {
  lights->clear();
  std::set<uint32_t> ids;
  for (const Light& l : room.lights) {
    if (ids.insert(l.id).second) lights->push_back({l, room.origin});
  }
  std::vector<VisibleLight> visible;
  CELLAR_RETURN_IF_ERROR(ReadLightVisibility(txn, tables, room_id, &visible));
  for (const VisibleLight& v : visible) {
    if (ids.insert(v.light.id).second) lights->push_back({v.light, v.room_origin});
  }
  return Status::OK();
}

}  // namespace cellar
