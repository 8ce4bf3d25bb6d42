// A room's photon map record: a 32-byte header, then the left-balanced kd-tree of its photon
// impacts in heap order, read in place (render/photon_map.h); and the writer's payload.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "engine/bytes.h"
#include "schema/photon_packing.h"

namespace cellar {

// The header of a photon map record; the left-balanced kd-tree of `count` PhotonImpact follows,
// in heap order (node i has children 2i+1 and 2i+2).
struct PhotonMapHeader {
  uint64_t count = 0;
  float bounds_lo[3] = {0, 0, 0};
  float bounds_hi[3] = {0, 0, 0};
};
static_assert(sizeof(PhotonMapHeader) == 32);

// Photon map payload: the 32-byte header (so the nodes behind it stay 8-byte aligned), then the
// nodes. PhotonMapPayload gives the same bytes as two parts, for a writer that frames them in
// place (WriteTransaction::PutRawRecord) instead of joining them first.
void EncodePhotonMap(const PhotonMapHeader& h, const PhotonImpact* nodes, std::string* out);
std::array<ByteView, 2> PhotonMapPayload(const PhotonMapHeader& h, const PhotonImpact* nodes);

}  // namespace cellar
