#include "modeler/building_writer.h"

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>


namespace cellar {

BuildingWriter::BuildingWriter(BuildingDb* db, uint32_t total_rooms,
                               std::function<void(uint32_t, uint32_t)> progress)
    : db_(db), total_rooms_(total_rooms), progress_(std::move(progress)) {}

Status BuildingWriter::Prepare(const Room& room, PreparedRoom* out) {
  CELLAR_RETURN_IF_ERROR(room.Validate());
  out->id = room.id;
  out->name = room.name;
  // Framed here, off the writing thread; WritePrepared only stores the records.
  FrameRoom(room, &out->framed);
  out->surface_triangles = room.SurfaceTriangleCount();
  out->light_ids.clear();
  for (const Light& l : room.lights) out->light_ids.push_back(l.id);
  out->has_vertices = !room.vertices.empty();
  for (size_t i = 0; i < room.vertices.size(); ++i) {
    const Vec3d p = room.origin + Vec3d(room.vertices[i]);
    out->lo = i == 0 ? p : Min(out->lo, p);
    out->hi = i == 0 ? p : Max(out->hi, p);
  }
  return Status::OK();
}

Status BuildingWriter::WritePrepared(const std::vector<PreparedRoom>& rooms) {
  uint32_t next_room = meta_.room_count, next_light = meta_.light_count;
  for (const PreparedRoom& room : rooms) {
    if (room.id != next_room) {
      return Status::InvalidArgument("room " + std::to_string(room.id) + " written as number " +
                                     std::to_string(next_room));
    }
    ++next_room;
    for (uint32_t id : room.light_ids) {
      if (id != next_light) {
        return Status::InvalidArgument("room " + std::to_string(room.id) + ": light " +
                                       std::to_string(id) + " should be number " +
                                       std::to_string(next_light));
      }
      ++next_light;
    }
  }
  CELLAR_RETURN_IF_ERROR(db_->env().Update([&](WriteTransaction& txn) {
    for (const PreparedRoom& room : rooms) {
      CELLAR_RETURN_IF_ERROR(PutFramedRoom(txn, db_->tables(), room.framed));
    }
    return Status::OK();
  }));
  for (const PreparedRoom& room : rooms) {
    meta_.light_count += uint32_t(room.light_ids.size());
    meta_.uncompressed_room_bytes += room.framed.raw_bytes;
    meta_.compressed_room_bytes += room.framed.stored_bytes;
    meta_.triangle_count += room.surface_triangles;
    if (meta_.room_count == 0 || room.surface_triangles > meta_.largest_room_triangles) {
      meta_.largest_room_triangles = room.surface_triangles;
      meta_.largest_room = room.id;
    }
    if (room.has_vertices) {
      meta_.bounds_lo = have_bounds_ ? Min(meta_.bounds_lo, room.lo) : room.lo;
      meta_.bounds_hi = have_bounds_ ? Max(meta_.bounds_hi, room.hi) : room.hi;
      have_bounds_ = true;
    }
    ++meta_.room_count;
    if (progress_) progress_(meta_.room_count, total_rooms_);
  }
  return Status::OK();
}

Status BuildingWriter::WriteRoom(const Room& room) {
  std::vector<PreparedRoom> one(1);
  CELLAR_RETURN_IF_ERROR(Prepare(room, &one[0]));
  return WritePrepared(one);
}

Status BuildingWriter::WriteRooms(uint32_t first_id, uint32_t count, int threads,
                                  const std::function<Status(uint32_t id, Room* room)>& build) {
  auto make = [&](uint32_t id, PreparedRoom* out) {
    Room room;
    CELLAR_RETURN_IF_ERROR(build(id, &room));
    return Prepare(room, out);
  };
  // Rooms wait in `batch` until their records pass kBatchRecordBytes (or the last room is in).
  std::vector<PreparedRoom> batch;
  uint64_t batch_bytes = 0;
  auto add = [&](PreparedRoom&& room, bool last) -> Status {
    batch_bytes += room.framed.room_record.size() + room.framed.facts_record.size();
    batch.push_back(std::move(room));
    if (batch_bytes < kBatchRecordBytes && !last) return Status::OK();
    Status s = WritePrepared(batch);
    batch.clear();
    batch_bytes = 0;
    return s;
  };
  if (threads <= 1) {
    for (uint32_t i = 0; i < count; ++i) {
      PreparedRoom prepared;
      CELLAR_RETURN_IF_ERROR(make(first_id + i, &prepared));
      CELLAR_RETURN_IF_ERROR(add(std::move(prepared), i + 1 == count));
    }
    return Status::OK();
  }

  // Slot i % window holds room i once built: a worker claims room i only when i is less than
  // `window` ahead of the next room to write, so the slot is free.
  const uint32_t window = uint32_t(2 * threads + 8);
  struct Slot {
    bool ready = false;
    Status status;
    PreparedRoom room;
  };
  std::vector<Slot> slots(window);
  std::mutex mu;
  std::condition_variable slot_ready, slot_free;
  uint32_t next_claim = 0, next_write = 0;
  bool stop = false;

  auto work = [&] {
    for (;;) {
      uint32_t i;
      {
        std::unique_lock<std::mutex> lock(mu);
        slot_free.wait(
            lock, [&] { return stop || next_claim >= count || next_claim < next_write + window; });
        if (stop || next_claim >= count) return;
        i = next_claim++;
      }
      PreparedRoom prepared;
      Status s = make(first_id + i, &prepared);
      std::lock_guard<std::mutex> lock(mu);
      Slot& slot = slots[i % window];
      slot.room = std::move(prepared);
      slot.status = std::move(s);
      slot.ready = true;
      slot_ready.notify_all();
    }
  };
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) workers.emplace_back(work);

  Status result;
  while (next_write < count) {
    PreparedRoom prepared;
    {
      std::unique_lock<std::mutex> lock(mu);
      Slot& slot = slots[next_write % window];
      slot_ready.wait(lock, [&] { return slot.ready; });
      result = std::move(slot.status);
      prepared = std::move(slot.room);
      slot = Slot();
      // The slot is free as soon as its room is taken: the batch holds it from here.
      if (result.ok()) {
        ++next_write;
        slot_free.notify_all();
      }
    }
    if (result.ok()) result = add(std::move(prepared), next_write == count);
    if (!result.ok()) {
      std::lock_guard<std::mutex> lock(mu);
      stop = true;
      slot_free.notify_all();
      break;
    }
  }
  for (std::thread& t : workers) t.join();
  return result;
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
