#include "schema/digest.h"

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "engine/hash.h"
#include "schema/block_scan.h"

namespace cellar {

std::string BuildingDigest::ToString() const {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", (unsigned long long)impacts,
                (unsigned long long)maps);
  return buf;
}

Status ComputeDigest(BuildingDb& db, BuildingDigest* digest) {
  *digest = BuildingDigest();
  Xxh3Stream impacts, maps;
  Status status = [&]() -> Status {
    ReadTransaction rt;
    CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&rt));
    std::vector<PhotonImpact> room_impacts;
    PhotonMapMemory fallback;
    // A map's header (count, frame, flags) and nodes as stored, after the room id. How the nodes
    // are stored (in the record or in chunks) is left out: the same map gives the same digest.
    auto hash_map = [&](uint64_t id, const PhotonMapView& view) {
      maps.Update(&id, sizeof id);
      PhotonMapHeader header = view.header;
      header.chunks = 0;
      maps.Update(&header, sizeof header);
      maps.Update(view.nodes.data(), view.nodes.size() * sizeof(PhotonNode));
    };
    ImpactBlockScratch block_scratch;
    for (uint32_t r = 0; r < db.meta().room_count; ++r) {
      room_impacts.clear();
      CELLAR_RETURN_IF_ERROR(ForEachRoomBlock(
          rt, db.tables().impacts, r,
          [&](uint64_t, ByteView value, const std::string& where) -> Status {
            MappedArray<PhotonImpact> block;
            CELLAR_RETURN_IF_ERROR(DecodeImpactBlock(value, where, &block_scratch, &block));
            room_impacts.insert(room_impacts.end(), block.begin(), block.end());
            return Status::OK();
          }));
      // The kd byte of an impact is kKdLeaf, or that with the caustic flag, which is kept.
      for (PhotonImpact& p : room_impacts) p.kd_axis = kKdLeaf | (p.kd_axis & kImpactCausticFlag);
      std::sort(room_impacts.begin(), room_impacts.end(),
                [](const PhotonImpact& a, const PhotonImpact& b) {
                  return std::memcmp(&a, &b, sizeof(PhotonImpact)) < 0;
                });
      const uint64_t header[2] = {r, room_impacts.size()};
      impacts.Update(header, sizeof header);
      impacts.Update(room_impacts.data(), room_impacts.size() * sizeof(PhotonImpact));
      digest->impact_count += room_impacts.size();

      PhotonMapView view;
      Status s = ReadPhotonMap(rt, db.tables(), r, &fallback, &view);
      if (s.IsNotFound()) continue;
      CELLAR_RETURN_IF_ERROR(s);
      hash_map(r, view);
      digest->map_count++;
      digest->map_photons += view.header.count;
      s = ReadCausticMap(rt, db.tables(), r, &fallback, &view);
      if (s.IsNotFound()) continue;
      CELLAR_RETURN_IF_ERROR(s);
      hash_map(r | (uint64_t(1) << 32), view);
      digest->map_photons += view.header.count;
    }
    return Status::OK();
  }();
  digest->impacts = impacts.Digest();
  digest->maps = maps.Digest();
  return status;
}

}  // namespace cellar
