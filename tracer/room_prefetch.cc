#include "tracer/room_prefetch.h"

#include <utility>

#include "tracer/visit_accel.h"

namespace cellar {

void RoomPrefetch::Start(tbb::task_arena* arena, RayDevice* device, ValidatedRooms* validated,
                         uint32_t room, std::shared_ptr<const StoredRoom> stored, uint64_t photons,
                         bool has_grid) {
  arena_ = arena;
  room_ = room;
  loaded_ = std::make_shared<LoadedRoomGeometry>();
  status_ = Status::OK();
  arena->execute([&] {
    group_.run([this, device, validated, stored, photons, has_grid] {
      status_ = DecodeStoredRoom(*stored, &loaded_->room, validated, &loaded_->record_checksum);
      if (!status_.ok()) return;
      const VisitAccel want =
          ChooseVisitAccel(AccelKind::kEmbree, has_grid, photons, loaded_->room.triangles.size());
      loaded_->kind = want.kind;
      loaded_->build = want.build;
      if (want.kind != AccelKind::kEmbree) return;
      status_ = EmbreeRoomAccel::BuildSharing(*device, &loaded_->room, &loaded_->accel, want.build);
    });
  });
}

Status RoomPrefetch::Take(std::shared_ptr<LoadedRoomGeometry>* out) {
  Wait();
  Status s = std::move(status_);
  *out = s.ok() ? std::move(loaded_) : nullptr;
  loaded_.reset();
  return s;
}

void RoomPrefetch::Wait() {
  if (arena_ == nullptr) return;
  arena_->execute([&] { group_.wait(); });
  arena_ = nullptr;
}

}  // namespace cellar
