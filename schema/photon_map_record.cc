#include "schema/photon_map_record.h"

#include "engine/coding.h"

namespace cellar {

std::array<ByteView, 2> PhotonMapPayload(const PhotonMapHeader& h, const PhotonNode* nodes) {
  return {ByteView(&h, sizeof(h)), ByteView(nodes, size_t(h.count) * sizeof(PhotonNode))};
}

void EncodePhotonMap(const PhotonMapHeader& h, const PhotonNode* nodes, std::string* out) {
  ByteWriter w(out);
  for (ByteView part : PhotonMapPayload(h, nodes)) w.Raw(part.data(), part.size());
}

}  // namespace cellar
