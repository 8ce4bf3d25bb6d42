// A room's photon map record (version 3): a 40-byte header, then the left-balanced kd-tree of its
// photons as PhotonNode (16 bytes each, schema/photon_packing.h) in heap order, read in place
// (render/photon_map.h); and the writer's payload. A map of more than kMapChunkNodes photons keeps
// its nodes in chunk records instead (PhotonMapChunkHeader), each no larger than a full impact
// block, so that the pages freed by the blocks a map consumes can hold it: one record of a whole
// hall's map needs a run of contiguous free pages that a file of freed blocks rarely has, and LMDB
// then writes it at the file's end. Readers see a chunked map's nodes as one array all the same
// (Transaction::AliasPages). Version 2 (the same header with 0 chunks) is read; version 1
// (24-byte PhotonImpact nodes) is refused by name ("photon map ... version 1"); `cellar maps
// --rebuild` replaces such maps from the impact blocks they kept.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "engine/bytes.h"
#include "engine/page_alias.h"
#include "engine/record.h"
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
  // 0: the nodes follow the header; otherwise PhotonMapChunks(count) chunk records hold them.
  // Writers set it (WritePhotonMap); it describes the storage, not the map (the digest omits it).
  uint32_t chunks = 0;
};
static_assert(sizeof(PhotonMapHeader) == 40);

// The nodes of one chunk record: a full chunk is exactly an impact block's 65,536 photons, so
// both take the same 257 pages (a 16-byte page header, the 24-byte record header, a payload of
// kMapChunkNodeOffset + 1 MiB).
inline constexpr uint32_t kMapChunkNodes = 65536;
// Where a chunk's nodes start in its payload: LMDB puts a value kLmdbPageHeader bytes into its
// run's first page and the record header follows, so nodes at this offset start the run's second
// page (of 4 KiB, the page size of the machines Cellar runs on; another page size copies instead
// of aliasing) and the chunks of a map can be mapped end to end (PageAlias). The bytes before them
// are the PhotonMapChunkHeader and zeros.
inline constexpr size_t kMapChunkNodeOffset = 4096 - kLmdbPageHeader - kRecordHeaderSize;
static_assert(kMapChunkNodeOffset == 4056, "the chunk layout docs/record-format.md draws");

// The head of a chunk record's payload (type 18, version 1): chunk `index` of its map holds
// nodes [index * kMapChunkNodes, index * kMapChunkNodes + count).
struct PhotonMapChunkHeader {
  uint32_t index = 0;
  uint32_t count = 0;
  uint64_t zero = 0;
};
static_assert(sizeof(PhotonMapChunkHeader) == 16);

// How many chunk records a map of `count` nodes takes: 0 (nodes inside the map record) up to
// kMapChunkNodes, else one per kMapChunkNodes.
inline uint32_t PhotonMapChunks(uint64_t count) {
  return count <= kMapChunkNodes ? 0 : uint32_t((count + kMapChunkNodes - 1) / kMapChunkNodes);
}
// The nodes of chunk `index` of a map of `count`.
inline uint32_t PhotonMapChunkNodes(uint64_t count, uint32_t index) {
  const uint64_t first = uint64_t(index) * kMapChunkNodes;
  return first >= count ? 0
                        : uint32_t(count - first < kMapChunkNodes ? count - first : kMapChunkNodes);
}
// The bytes of a chunk payload before its nodes: the header, then zeros up to kMapChunkNodeOffset.
void EncodePhotonMapChunkHead(uint32_t index, uint32_t count, uint8_t* out);

// Photon map payload of an unchunked map (header.chunks 0): the 40-byte header (so the nodes
// behind it stay 8-byte aligned), then the nodes. PhotonMapPayload gives the same bytes as two
// parts, for a writer that frames them in place (WriteTransaction::PutRawRecord) instead of joining
// them first.
void EncodePhotonMap(const PhotonMapHeader& h, const PhotonNode* nodes, std::string* out);
std::array<ByteView, 2> PhotonMapPayload(const PhotonMapHeader& h, const PhotonNode* nodes);

}  // namespace cellar
