#include "accel/room_accel_loader.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <vector>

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

namespace {

// The accel of a grid read with outcome `read`: the read's error said the way both loaders say
// it, else the grid checked against its room (`matched`: already found to match it).
Status GridAccelOf(Status read, RoomGrid&& grid, const Room& room, bool matched,
                   const RoomFingerprint* fingerprint, std::unique_ptr<RoomAccel>* out) {
  if (read.IsNotFound()) return Status::NotFound(read.message() + ": run `cellar reindex DB`");
  if (!read.ok()) {
    return read.WithContext("grid of room " + std::to_string(room.id) +
                            " is unreadable (run `cellar reindex DB`)");
  }
  if (!matched) CELLAR_RETURN_IF_ERROR(CheckGridMatchesRoom(grid, room, fingerprint));
  *out = UniformGridAccel::Create(room, std::move(grid));
  return Status::OK();
}

}  // namespace

Status LoadRoomAccel(AccelKind kind, RayDevice& device, const Transaction& txn,
                     const BuildingTables& tables, const Room& room,
                     std::unique_ptr<RoomAccel>* out) {
  if (kind == AccelKind::kEmbree) return EmbreeRoomAccel::Build(device, room, out);
  RoomGrid grid;
  Status s = ReadRoomGrid(txn, tables, room.id, &grid);
  return GridAccelOf(std::move(s), std::move(grid), room, false, nullptr, out);
}

Status LoadGridFromRecord(ByteView framed, const std::string& where, const Room& room,
                          std::unique_ptr<RoomAccel>* out, ValidatedRooms* validated,
                          uint64_t room_checksum) {
  RoomGrid grid;
  uint64_t grid_checksum = 0;
  Status s = framed.empty() ? Status::NotFound("room " + std::to_string(room.id) + " has no grid")
                            : DecodeRoomGridRecord(framed, where, &grid, &grid_checksum);
  const bool matched = s.ok() && validated != nullptr &&
                       validated->ContainsGrid(room.id, room_checksum, grid_checksum);
  // The room's fingerprint, taken when its record was validated, spares the check a pass over
  // the whole room.
  RoomFingerprint fingerprint;
  const bool known =
      validated != nullptr && validated->Fingerprint(room.id, room_checksum, &fingerprint);
  CELLAR_RETURN_IF_ERROR(GridAccelOf(std::move(s), std::move(grid), room, matched,
                                     known ? &fingerprint : nullptr, out));
  if (validated != nullptr && !matched) validated->AddGrid(room.id, room_checksum, grid_checksum);
  return Status::OK();
}

Status LoadRoomAccelSharing(AccelKind kind, RayDevice& device, const Transaction& txn,
                            const BuildingTables& tables, Room* room,
                            std::unique_ptr<RoomAccel>* out, BvhBuild build) {
  if (kind == AccelKind::kEmbree) return EmbreeRoomAccel::BuildSharing(device, room, out, build);
  return LoadRoomAccel(kind, device, txn, tables, *room, out);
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
  // Batches of rooms: read in one read transaction, built on every core, written in one write
  // transaction (one commit, one sync, per batch rather than per room). A batch ends after
  // kBatchTriangles triangles or kBatchRooms rooms, which bounds its memory.
  constexpr uint64_t kBatchTriangles = uint64_t(1) << 20;
  constexpr uint32_t kBatchRooms = 64;
  std::vector<Room> batch;
  std::vector<RoomGrid> grids;
  for (uint32_t first = 0; first < rooms;) {
    batch.clear();
    {
      ReadTransaction rt;
      CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&rt));
      uint64_t triangles = 0;
      for (uint32_t r = first; r < rooms && batch.size() < kBatchRooms &&
                               (batch.empty() || triangles < kBatchTriangles);
           ++r) {
        batch.emplace_back();
        CELLAR_RETURN_IF_ERROR(ReadRoom(rt, db.tables(), r, &batch.back()));
        triangles += batch.back().triangles.size();
      }
    }
    grids.resize(batch.size());
    tbb::parallel_for(size_t(0), batch.size(),
                      [&](size_t i) { BuildRoomGrid(batch[i], &grids[i]); });
    uint64_t bytes = 0;
    CELLAR_RETURN_IF_ERROR(db.env().Update([&](WriteTransaction& txn) -> Status {
      bytes = 0;
      for (const RoomGrid& g : grids) {
        uint64_t b = 0;
        CELLAR_RETURN_IF_ERROR(WriteRoomGrid(txn, db.tables(), g, &b));
        bytes += b;
      }
      return Status::OK();
    }));
    for (const RoomGrid& g : grids) {
      summary->cells += g.cell_offsets().size() - 1;
      summary->triangle_references += g.reference_count();
    }
    summary->rooms += uint32_t(batch.size());
    summary->stored_bytes += bytes;
    first += uint32_t(batch.size());
    if (progress) progress(first, rooms);
  }
  summary->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status::OK();
}

}  // namespace cellar
