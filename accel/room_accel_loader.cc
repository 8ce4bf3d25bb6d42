#include "accel/room_accel_loader.h"

#include <chrono>

#include "accel/uniform_grid.h"

namespace cellar {

const char* AccelKindName(AccelKind kind) { return kind == AccelKind::kGrid ? "grid" : "embree"; }

Status ParseAccelKind(const std::string& name, AccelKind* kind) {
  if (name == "embree") {
    *kind = AccelKind::kEmbree;
  } else if (name == "grid") {
    *kind = AccelKind::kGrid;
  } else {
    return Status::InvalidArgument("--accel takes embree or grid, not '" + name + "'");
  }
  return Status::OK();
}

Status LoadRoomAccel(AccelKind kind, RayDevice& device, const Transaction& txn,
                     const BuildingTables& tables, const Room& room,
                     std::unique_ptr<RoomAccel>* out) {
  if (kind == AccelKind::kEmbree) return EmbreeRoomAccel::Build(device, room, out);
  RoomGrid grid;
  Status s = ReadRoomGrid(txn, tables, room.id, &grid);
  if (s.IsNotFound()) return Status::NotFound(s.message() + ": run `cellar reindex DB`");
  if (!s.ok()) {
    return s.WithContext("grid of room " + std::to_string(room.id) +
                         " is unreadable (run `cellar reindex DB`)");
  }
  CELLAR_RETURN_IF_ERROR(CheckGridMatchesRoom(grid, room));
  *out = UniformGridAccel::Create(room, std::move(grid));
  return Status::OK();
}

Status BuildGrids(BuildingDb& db, const std::function<void(uint32_t, uint32_t)>& progress,
                  GridBuildSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  GridBuildSummary local;
  if (!summary) summary = &local;
  *summary = GridBuildSummary();
  // The meta as stored now: db.meta() is empty when the database was created by this handle.
  BuildingMeta meta;
  {
    ReadTransaction rt;
    CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&rt));
    CELLAR_RETURN_IF_ERROR(ReadBuildingMeta(rt, db.tables(), &meta));
  }
  const uint32_t rooms = meta.room_count;
  Room room;
  RoomGrid grid;
  for (uint32_t r = 0; r < rooms; ++r) {
    {
      ReadTransaction rt;
      CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&rt));
      CELLAR_RETURN_IF_ERROR(ReadRoom(rt, db.tables(), r, &room));
    }
    BuildRoomGrid(room, &grid);
    uint64_t bytes = 0;
    CELLAR_RETURN_IF_ERROR(db.env().Update(
        [&](WriteTransaction& txn) { return WriteRoomGrid(txn, db.tables(), grid, &bytes); }));
    summary->rooms++;
    summary->cells += grid.cell_offsets.size() - 1;
    summary->triangle_references += grid.triangle_indices.size();
    summary->stored_bytes += bytes;
    if (progress) progress(r + 1, rooms);
  }
  summary->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status::OK();
}

}  // namespace cellar
