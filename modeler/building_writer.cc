#include "modeler/building_writer.h"

#include <utility>

namespace cellar {

BuildingWriter::BuildingWriter(BuildingDb* db, uint32_t total_rooms,
                               std::function<void(uint32_t, uint32_t)> progress)
    : db_(db), total_rooms_(total_rooms), progress_(std::move(progress)) {}

Status BuildingWriter::WriteRoom(const Room& room) {
  if (room.id != meta_.room_count) {
    return Status::InvalidArgument("room " + std::to_string(room.id) + " written as number " +
                                   std::to_string(meta_.room_count));
  }
  CELLAR_RETURN_IF_ERROR(room.Validate());
  for (const Light& l : room.lights) {
    if (l.id != meta_.light_count) {
      return Status::InvalidArgument("room " + std::to_string(room.id) + ": light " +
                                     std::to_string(l.id) + " should be number " +
                                     std::to_string(meta_.light_count));
    }
    ++meta_.light_count;
  }
  uint64_t raw = 0, stored = 0;
  CELLAR_RETURN_IF_ERROR(db_->env().Update([&](WriteTransaction& txn) {
    return cellar::WriteRoom(txn, db_->tables(), room, &raw, &stored);
  }));
  meta_.uncompressed_room_bytes += raw;
  meta_.compressed_room_bytes += stored;

  const uint64_t surface = room.SurfaceTriangleCount();
  meta_.triangle_count += surface;
  if (meta_.room_count == 0 || surface > meta_.largest_room_triangles) {
    meta_.largest_room_triangles = surface;
    meta_.largest_room = room.id;
  }
  for (const Vec3f& v : room.vertices) {
    const Vec3d p = room.origin + Vec3d(v);
    meta_.bounds_lo = have_bounds_ ? Min(meta_.bounds_lo, p) : p;
    meta_.bounds_hi = have_bounds_ ? Max(meta_.bounds_hi, p) : p;
    have_bounds_ = true;
  }
  ++meta_.room_count;
  if (progress_) progress_(meta_.room_count, total_rooms_);
  return Status::OK();
}

Status BuildingWriter::Finish(const std::string& generator, const std::string& generator_params,
                              uint64_t seed, uint32_t floor_count, const std::vector<View>& views) {
  meta_.generator = generator;
  meta_.generator_params = generator_params;
  meta_.seed = seed;
  meta_.floor_count = floor_count;
  return db_->env().Update([&](WriteTransaction& txn) {
    CELLAR_RETURN_IF_ERROR(WriteBuildingMeta(txn, db_->tables(), meta_));
    for (const View& v : views) CELLAR_RETURN_IF_ERROR(WriteView(txn, db_->tables(), v));
    return Status::OK();
  });
}

}  // namespace cellar
