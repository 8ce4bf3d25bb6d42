#include "schema/photon_map_record.h"

#include <cstring>

#include "engine/coding.h"

namespace cellar {

std::array<ByteView, 2> PhotonMapPayload(const PhotonMapHeader& h, const PhotonNode* nodes) {
  return {ByteView(&h, sizeof(h)), ByteView(nodes, size_t(h.count) * sizeof(PhotonNode))};
}

void EncodePhotonMap(const PhotonMapHeader& h, const PhotonNode* nodes, std::string* out) {
  ByteWriter w(out);
  for (ByteView part : PhotonMapPayload(h, nodes)) w.Raw(part.data(), part.size());
}

void EncodePhotonMapChunkHead(uint32_t index, uint32_t count, uint8_t* out) {
  PhotonMapChunkHeader h;
  h.index = index;
  h.count = count;
  std::memset(out, 0, kMapChunkNodeOffset);
  std::memcpy(out, &h, sizeof h);
}

}  // namespace cellar
