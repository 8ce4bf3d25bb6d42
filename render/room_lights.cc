#include "render/room_lights.h"

#include <set>

namespace cellar {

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
