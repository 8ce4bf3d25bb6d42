// The paper's acceleration structure (Fradin et al. 2005, Sections 4.1 and 5): one uniform grid
// per room, built once after the building is generated, stored LZ4-compressed in `grids` and read
// back at every room load without any rebuilding.
//
// Building (BuildRoomGrid): the grid spans the bounds of the room's vertices. Its resolution
// follows the triangle count N: for a cube, k * N^(1/3) cells per axis with k = kGridDensity
// (so about k^3 = 0.42 cells per triangle); for other shapes the cells stay as close to cubes as
// the room allows (res_i = extent_i * cbrt(k^3 N / volume)), each axis capped at
// kGridMaxResolution and the whole grid at kGridMaxCells. A triangle is listed in every cell its
// surface overlaps (exact separating-axis triangle-box test, Akenine-Moeller 2001), with each cell
// box grown by a small margin so that a hit on a cell face is found from both cells.
//
// Traversal: a 3D DDA (Amanatides & Woo 1987) visits the cells along the ray in order; each cell's
// triangles are tested with the watertight ray-triangle test of Woop, Benthin & Wald (2013), so a
// ray aimed at an edge or vertex shared by two triangles hits at least one of them: no photon slips
// between two triangles of a wall. The nearest hit found is final once it lies before the current
// cell's exit. A triangle spanning several cells is tested again in each (no mailbox: duplicates
// cost a test, not a wrong answer).
//
// Thread safety: a built UniformGridAccel is immutable; Intersect and Occluded may be called from
// any number of threads at once.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "accel/room_accel.h"
#include "engine/status.h"
#include "schema/room.h"
#include "schema/room_grid_record.h"

namespace cellar {

// k: cells per axis = k * N^(1/3) for a cube. The grids are chosen for the tracer's default
// (`--accel embree`), where only visits of a few photons read a grid (tracer/trace.cc,
// kGridImpactsPerTriangle): such a visit casts a few hundred rays and decodes the whole grid, so
// its cost is the grid's bytes, not its rays. A coarser grid (0.75 rather than the fastest-ray
// 1.5) decodes about a third of the bytes for rays about 15% slower, which makes whole traces a
// few percent faster and smaller in memory; below 0.75, `--accel grid` (every ray through the
// grid) slows down markedly. Measured by bench_accel BM_GridDensity and whole traces
// (docs/design-measurements.md, "Design figures").
inline constexpr double kGridDensity = 0.75;
inline constexpr uint32_t kGridMaxResolution = 256;  // cells per axis (<= kMaxGridResolution)
inline constexpr uint64_t kGridMaxCells = uint64_t(1) << 22;

// Bins every triangle of `room` (portal triangles included) into a new grid of about
// density^3 * N cells (bench_accel sweeps the density; the stored grids use kGridDensity).
void BuildRoomGrid(const Room& room, RoomGrid* grid, double density = kGridDensity);

// InvalidArgument naming the room when `grid` was not built for `room`'s current geometry
// (room id, triangle count, geometry hash, bounds): "grid of room 5 does not match its room
// (built for 1,234 triangles, room has 1,240): run `cellar reindex DB`". `fingerprint`
// (optional) is FingerprintOf(room), known already; without it the check computes it.
Status CheckGridMatchesRoom(const RoomGrid& grid, const Room& room,
                            const RoomFingerprint* fingerprint = nullptr);

class UniformGridAccel final : public RoomAccel {
 public:
  // Takes the cells of `grid` (moved from: their buffer, not copied); the room's vertex and
  // triangle arrays are read in place, never copied (a copy of every triangle's vertices was the
  // largest part of a grid load: 36 bytes per triangle, written for a tail visit that tests a few
  // hundred of them). REQUIRES: CheckGridMatchesRoom(*grid, room) is OK; `room` outlives the accel
  // and its vertex and triangle arrays are not modified while the accel lives.
  static std::unique_ptr<UniformGridAccel> Create(const Room& room, RoomGrid&& grid);

  std::optional<RayHit> Intersect(Vec3f origin, Vec3f dir, float t_near,
                                  float t_far) const override;
  bool Occluded(Vec3f origin, Vec3f dir, float t_near, float t_far) const override;
  size_t MemoryBytes() const override;

  const uint32_t* resolution() const { return res_; }

 private:
  UniformGridAccel() = default;
  // Walks the cells along the ray; `kAny` stops at the first hit in range. `Index`: the width of
  // the grid's triangle indices (RoomGrid::index_bytes).
  template <bool kAny, typename Index>
  bool Traverse(Vec3f origin, Vec3f dir, float t_near, float t_far, float* t_hit,
                uint32_t* triangle) const;

  // The room's arrays (see Create).
  const Vec3f* vertices_ = nullptr;
  const Triangle* triangles_ = nullptr;
  size_t triangle_count_ = 0;
  // The grid's cells, read where they lie in `cells_` (RoomGrid::ReleaseCells).
  DecodeScratch cells_;
  const uint32_t* cell_offsets_ = nullptr;
  const void* cell_triangles_ = nullptr;  // uint16_t when narrow_indices_, else uint32_t
  bool narrow_indices_ = false;
  Vec3f lo_, hi_;
  Vec3f cell_size_, inv_cell_size_;
  uint32_t res_[3] = {1, 1, 1};
};

}  // namespace cellar
