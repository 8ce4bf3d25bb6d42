#include "schema/room_grid_record.h"

#include <utility>

#include "engine/coding.h"
#include "schema/payload_coding.h"

namespace cellar {

void RoomGrid::SetCells(const std::vector<uint32_t>& offsets,
                        const std::vector<uint32_t>& indices) {
  index_bytes_ = NarrowGridIndices(triangle_count) ? 2 : 4;
  bytes_.resize(offsets.size() * sizeof(uint32_t) + indices.size() * index_bytes_);
  offsets_at_ = 0;
  offsets_count_ = offsets.size();
  indices_at_ = offsets.size() * sizeof(uint32_t);
  indices_count_ = indices.size();
  std::copy(offsets.begin(), offsets.end(), cell_offsets().begin());
  if (index_bytes_ == 4) {
    std::copy(indices.begin(), indices.end(), triangle_indices<uint32_t>().begin());
    return;
  }
  std::transform(indices.begin(), indices.end(), triangle_indices<uint16_t>().begin(), NarrowIndex);
}

DecodeScratch RoomGrid::ReleaseCells() {
  DecodeScratch out = std::move(bytes_);
  bytes_ = DecodeScratch();
  offsets_at_ = offsets_count_ = indices_at_ = indices_count_ = 0;
  index_bytes_ = 4;
  return out;
}

void EncodeRoomGrid(const RoomGrid& g, std::string* out) {
  ByteWriter w(out);
  w.U32(g.room);
  w.U32(g.triangle_count);
  w.U64(g.geometry_hash);
  PutVec3f(w, g.bounds_lo);
  PutVec3f(w, g.bounds_hi);
  for (uint32_t r : g.resolution) w.U32(r);
  // Format 3: each offset and each index as its difference from the one before it (modulo 2^32
  // or the indices' width; see StoreDifferences), the indices at the width format 2 gives the
  // room's triangle count, whatever the grid holds (format 1's u32 when read from it).
  const std::span<const uint32_t> offsets = g.cell_offsets();
  std::vector<uint32_t> offset_differences(offsets.begin(), offsets.end());
  StoreDifferences(std::span<uint32_t>(offset_differences));
  w.U32(uint32_t(offsets.size()));
  w.Raw(offset_differences.data(), offset_differences.size() * sizeof(uint32_t));
  w.U32(uint32_t(g.reference_count()));
  auto write_indices = [&](auto index) {
    using Index = decltype(index);
    std::vector<Index> differences(g.reference_count());
    for (size_t i = 0; i < differences.size(); ++i) {
      differences[i] =
          Index(sizeof(Index) == 2 ? NarrowIndex(g.triangle_index(i)) : g.triangle_index(i));
    }
    StoreDifferences(std::span<Index>(differences));
    w.Raw(differences.data(), differences.size() * sizeof(Index));
  };
  if (NarrowGridIndices(g.triangle_count)) {
    write_indices(uint16_t{});
  } else {
    write_indices(uint32_t{});
  }
}

Status RoomGrid::Parse(uint16_t version) {
  RoomGrid* g = this;
  const ByteView payload(g->bytes_.data(), g->bytes_.size());
  ByteReader r(payload);
  g->room = r.U32();
  g->triangle_count = r.U32();
  g->geometry_hash = r.U64();
  g->bounds_lo = GetVec3f(r);
  g->bounds_hi = GetVec3f(r);
  uint64_t cells = 1;
  for (uint32_t& res : g->resolution) {
    res = r.U32();
    cells *= std::max<uint32_t>(res, 1);
  }
  // Each array: its u32 count, then its elements, which lie at 4-byte offsets of the payload.
  auto array = [&](size_t element_bytes, size_t* at, size_t* count) {
    const uint32_t n = r.U32();
    const ByteView elements = r.View(size_t(n) * element_bytes);
    *at = r.ok() ? size_t(elements.data() - payload.data()) : 0;
    *count = r.ok() ? n : 0;
  };
  g->index_bytes_ = version >= 2 && NarrowGridIndices(g->triangle_count) ? 2 : 4;
  array(sizeof(uint32_t), &g->offsets_at_, &g->offsets_count_);
  array(g->index_bytes_, &g->indices_at_, &g->indices_count_);
  if (!r.Done()) return Malformed("grid");
  if (version >= 3) {
    // Back from differences to values, in place; the checks below then see what format 2 stored.
    RestoreDifferences(g->cell_offsets());
    if (g->index_bytes_ == 2) {
      RestoreDifferences(g->triangle_indices<uint16_t>());
    } else {
      RestoreDifferences(g->triangle_indices<uint32_t>());
    }
  }
  for (uint32_t res : g->resolution) {
    if (res == 0 || res > kMaxGridResolution) {
      return Status::Corruption("grid of room " + std::to_string(g->room) + ": resolution " +
                                std::to_string(res) + " outside [1, " +
                                std::to_string(kMaxGridResolution) + "]");
    }
  }
  // Every grid load runs these checks over the whole grid (a tail visit of a few photons too), so
  // they are branch-free passes the compiler vectorizes; only a failure looks for the culprit.
  const std::span<const uint32_t> offsets = std::as_const(*g).cell_offsets();
  const size_t references = g->indices_count_;
  bool descending = false;
  for (size_t i = 1; i < offsets.size(); ++i) descending |= offsets[i - 1] > offsets[i];
  if (offsets.size() != cells + 1 || offsets.front() != 0 || offsets.back() != references ||
      descending) {
    return Status::Corruption("grid of room " + std::to_string(g->room) +
                              ": cell offsets do not describe " + std::to_string(cells) +
                              " cells of " + std::to_string(references) + " triangle references");
  }
  auto check_indices = [g](auto indices) {
    uint32_t largest = 0;
    for (uint32_t t : indices) largest = std::max(largest, t);
    if (indices.empty() || largest < g->triangle_count) return Status::OK();
    for (uint32_t t : indices) {
      if (t >= g->triangle_count) {
        return Status::Corruption("grid of room " + std::to_string(g->room) + ": triangle index " +
                                  std::to_string(t) + " of " + std::to_string(g->triangle_count));
      }
    }
    return Status::OK();
  };
  CELLAR_RETURN_IF_ERROR(g->index_bytes_ == 2
                             ? check_indices(std::as_const(*g).triangle_indices<uint16_t>())
                             : check_indices(std::as_const(*g).triangle_indices<uint32_t>()));
  for (int a = 0; a < 3; ++a) {
    if (!(g->bounds_lo[a] <= g->bounds_hi[a]) || !std::isfinite(g->bounds_lo[a]) ||
        !std::isfinite(g->bounds_hi[a])) {
      return Status::Corruption("grid of room " + std::to_string(g->room) + ": empty bounds");
    }
  }
  return Status::OK();
}

Status DecodeRoomGrid(ByteView payload, RoomGrid* g, uint16_t version) {
  DecodeScratch copy(payload.data(), payload.data() + payload.size());
  return DecodeRoomGrid(&copy, g, version);
}

Status DecodeRoomGrid(DecodeScratch* payload, RoomGrid* g, uint16_t version) {
  *g = RoomGrid();
  g->bytes_ = std::move(*payload);
  *payload = DecodeScratch();
  Status s = g->Parse(version);
  if (!s.ok()) *g = RoomGrid();
  return s;
}

}  // namespace cellar
