// RoomPrefetch: one room decoded, and its BVH built, by a task of the tracer's arena while the
// scheduler's thread goes on, on a guess of the scheduler's next picks.
//
// The task runs beside the propagation of the visit before the room's, or beside that visit's
// commit. It is one more item of work for the arena's threads, so it never takes a core from the
// propagation's chunks beyond its own share. It works on a copy of the room's record and never
// begins a transaction, so a thread holding one may wait for it (Take). A guess affects only the
// time: the visit checks the room and its structure, and drops a wrong one.
//
// Thread safety: Start, Take and the accessors are called from one thread (the scheduler's).
// Internal to tracer/.
#pragma once

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <cstdint>
#include <memory>

#include "accel/room_accel.h"
#include "accel/room_cache.h"
#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

class RoomPrefetch {
 public:
  RoomPrefetch() = default;
  RoomPrefetch(const RoomPrefetch&) = delete;
  RoomPrefetch& operator=(const RoomPrefetch&) = delete;
  ~RoomPrefetch() { Wait(); }

  // A task was started and its room not yet taken.
  bool active() const { return arena_ != nullptr; }
  uint32_t room() const { return room_; }

  // Decodes `stored` on `arena` and, when a visit of `photons` photons would build a BVH
  // (ChooseVisitAccel with `--accel embree`), builds it; a room whose visit reads its grid is
  // handed over decoded, without `accel`: the grid is read through the visit's transaction.
  // REQUIRES: !active(); `arena`, `device` and `validated` outlive the task (Take or the
  // destructor).
  void Start(tbb::task_arena* arena, RayDevice* device, ValidatedRooms* validated, uint32_t room,
             std::shared_ptr<const StoredRoom> stored, uint64_t photons, bool has_grid);

  // Waits for the task and hands over its room (null when it failed, with the error returned);
  // inactive afterwards. REQUIRES: active().
  Status Take(std::shared_ptr<LoadedRoomGeometry>* out);

 private:
  void Wait();

  tbb::task_arena* arena_ = nullptr;  // non-null while a task was started and not taken
  tbb::task_group group_;
  uint32_t room_ = 0;
  std::shared_ptr<LoadedRoomGeometry> loaded_;
  Status status_;
};

}  // namespace cellar
