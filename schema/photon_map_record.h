// A room's photon map record (version 2): a 40-byte header, then the left-balanced kd-tree of its
// photons as PhotonNode (16 bytes each, schema/photon_packing.h) in heap order, read in place
// (render/photon_map.h); and the writer's payload. Version 1 (24-byte PhotonImpact nodes) is
// refused by name ("photon map ... version 1"); `cellar maps --rebuild` replaces such maps from
// the impact blocks they kept.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "engine/bytes.h"
#include "schema/photon_packing.h"

namespace cellar {

// PhotonMapHeader::flags: the room's impact blocks were deleted in the transaction that wrote
// this map (and its caustic map): the map holds the room's photons, and nothing else does.
// Without it the map is a copy (a preview of an unfinished trace) and the blocks stay.
inline constexpr uint32_t kMapConsumedImpacts = 1;

// The header of a photon map record; the left-balanced kd-tree of `count` PhotonNode follows,
// in heap order (node i has children 2i+1 and 2i+2), their positions in `frame`.
struct PhotonMapHeader {
  uint64_t count = 0;
  PhotonFrame frame;
  uint32_t flags = 0;  // kMapConsumedImpacts
  uint32_t reserved = 0;
};
static_assert(sizeof(PhotonMapHeader) == 40);

// Photon map payload: the 40-byte header (so the nodes behind it stay 8-byte aligned), then the
// nodes. PhotonMapPayload gives the same bytes as two parts, for a writer that frames them in
// place (WriteTransaction::PutRawRecord) instead of joining them first.
void EncodePhotonMap(const PhotonMapHeader& h, const PhotonNode* nodes, std::string* out);
std::array<ByteView, 2> PhotonMapPayload(const PhotonMapHeader& h, const PhotonNode* nodes);

}  // namespace cellar
