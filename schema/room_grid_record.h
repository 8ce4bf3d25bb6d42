// A room's grid record: the paper's per-room uniform grid (Section 4.1), built once after
// generation, as stored and decoded (RoomGrid), and its payload codec. The acceleration structure
// built on it is accel/uniform_grid.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/bytes.h"
#include "engine/record.h"
#include "engine/status.h"
#include "schema/vec.h"

namespace cellar {

// grids: the paper's per-room uniform grid (Section 4.1), built once after generation

// Cells of the grid in x-fastest order: cell (x, y, z) is x + res[0] * (y + res[1] * z); its
// triangles are triangle_indices<Index>()[cell_offsets()[c], cell_offsets()[c + 1]).
// `triangle_count` and `geometry_hash` say which room geometry the grid was built for, so a stale
// grid is refused.
//
// The two cell arrays lie in one buffer of the grid's own. A decoded grid keeps the record's
// payload where the LZ4 decoder wrote it (DecodeRoomGrid(DecodeScratch*, ...)): a grid read at a
// room load was 37 bytes per triangle on the Tower's rooms (at density 1.5; about 13 at 0.75),
// and copying it out was a large part of a tail visit of a few photons. A built grid is laid out
// into it once (SetCells).
inline constexpr uint32_t kMaxGridResolution = 512;  // cells per axis a reader accepts
struct RoomGrid {
  uint32_t room = 0;
  uint32_t triangle_count = 0;  // every triangle of the room, portals included
  uint64_t geometry_hash = 0;   // XXH3-64 of the room's vertex and triangle arrays
  Vec3f bounds_lo, bounds_hi;   // room-local bounds of the room's vertices
  uint32_t resolution[3] = {1, 1, 1};

  // cells + 1 entries, non-decreasing, first 0.
  std::span<uint32_t> cell_offsets() { return Elements<uint32_t>(offsets_at_, offsets_count_); }
  std::span<const uint32_t> cell_offsets() const {
    return Elements<uint32_t>(offsets_at_, offsets_count_);
  }
  // Into Room::triangles, ascending within a cell, each index_bytes() wide: 2 (u16) for a room of
  // fewer than 65,536 triangles (NarrowGridIndices), 4 (u32) otherwise; read through
  // triangle_indices<uint16_t>() or <uint32_t>(), whichever index_bytes() says.
  size_t index_bytes() const { return index_bytes_; }
  size_t reference_count() const { return indices_count_; }
  template <typename Index>
  std::span<Index> triangle_indices() {
    static_assert(sizeof(Index) == 2 || sizeof(Index) == 4);
    if (sizeof(Index) != index_bytes_) return {};
    return Elements<Index>(indices_at_, indices_count_);
  }
  template <typename Index>
  std::span<const Index> triangle_indices() const {
    static_assert(sizeof(Index) == 2 || sizeof(Index) == 4);
    if (sizeof(Index) != index_bytes_) return {};
    return Elements<Index>(indices_at_, indices_count_);
  }
  uint32_t triangle_index(size_t i) const {
    return index_bytes_ == 2 ? triangle_indices<uint16_t>()[i] : triangle_indices<uint32_t>()[i];
  }

  // Copies `offsets` and `indices` in as the grid's cells, at the width NarrowGridIndices
  // gives `triangle_count` (set first).
  void SetCells(const std::vector<uint32_t>& offsets, const std::vector<uint32_t>& indices);
  // Hands the buffer of the cells to a reader that keeps them (UniformGridAccel), leaving the
  // grid without cells. Spans taken before stay valid: the buffer moves, its bytes do not.
  DecodeScratch ReleaseCells();

 private:
  friend Status DecodeRoomGrid(DecodeScratch* payload, RoomGrid* g, uint16_t version);
  // Reads the payload that lies in bytes_ (the header into the fields, the cells where they lie)
  // and checks it; `version` is the record's format version.
  Status Parse(uint16_t version);
  template <typename T>
  std::span<T> Elements(size_t byte_at, size_t count) {
    return {reinterpret_cast<T*>(bytes_.data() + byte_at), count};
  }
  template <typename T>
  std::span<const T> Elements(size_t byte_at, size_t count) const {
    return {reinterpret_cast<const T*>(bytes_.data() + byte_at), count};
  }
  DecodeScratch bytes_;  // 4-byte aligned (operator new)
  size_t offsets_at_ = 0, offsets_count_ = 0, indices_at_ = 0, indices_count_ = 0;  // at: bytes
  size_t index_bytes_ = 4;
};

// Grid format 2 stores a grid's triangle indices as u16 when its room has fewer than 65,536
// triangles (about four rooms in five on Tower), which halves the largest part of a grid load.
// Strictly fewer: an index no u16 holds (only an invalid grid has one) is written as 0xFFFF,
// which is then out of range too.
inline bool NarrowGridIndices(uint32_t triangle_count) { return triangle_count < 65536; }

// Checks the grid's own consistency (resolution, offsets, indices below triangle_count); whether
// it matches its room is the loader's business (accel/).
void EncodeRoomGrid(const RoomGrid& g, std::string* out);
// Decodes a copy of `payload`. `version` is the record's format version (1: every triangle
// index u32; 2: u16 when NarrowGridIndices; 3: at 2's widths, offsets and indices each stored as
// its difference from the one before).
Status DecodeRoomGrid(ByteView payload, RoomGrid* g, uint16_t version = 3);
// Decodes the payload in *payload (as DecodeRecord left it), which the grid takes as its
// buffer: nothing is copied. *payload is left empty.
Status DecodeRoomGrid(DecodeScratch* payload, RoomGrid* g, uint16_t version = 3);

}  // namespace cellar
