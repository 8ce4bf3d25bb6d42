// libFuzzer harness: every decoder of stored bytes on arbitrary input. The input is used both as
// a whole framed value (DecodeRecord, DecodeRecordHeader, DecodeBlock, as a reader of any table
// would see it) and, after the first byte that picks a decoder, as a bare payload (what a record
// whose checksum happens to match would hand the payload decoders). Decoders must return a
// Status, never crash, read out of bounds or hit undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "engine/record.h"
#include "schema/building_db.h"
#include "schema/meta_records.h"
#include "schema/pending_records.h"
#include "schema/photon_packing.h"
#include "schema/record_format.h"
#include "schema/room.h"
#include "schema/room_codec.h"
#include "schema/room_grid_record.h"
#include "schema/room_stats.h"
#include "schema/trace_records.h"

namespace cellar {
namespace {

const RecordFormat* const kFormats[] = {
    &kBuildingMetaFormat,     &kRoomFormat,      &kPendingBlockFormat,
    &kImpactBlockFormat,      &kPhotonMapFormat, &kRayBlockFormat,
    &kLightVisibilityFormat,  &kRoomStatsFormat, &kTraceConfigFormat,
    &kEmissionProgressFormat, &kViewFormat,      &kGridFormat,
};

// Decodes `payload` as the payload of record kind `which`.
void DecodePayload(int which, ByteView payload, uint16_t version) {
  switch (which) {
    case 0: {
      BuildingMeta m;
      (void)DecodeBuildingMeta(payload, &m);
      break;
    }
    case 1: {
      Room r;
      if (DecodeRoom(payload, &r, version).ok()) {
        (void)r.SurfaceTriangleCount();
        for (uint32_t t = 0; t < r.triangles.size() && t < 64; ++t) (void)r.PortalOfTriangle(t);
      }
      break;
    }
    case 2:
    case 3:
    case 4:
    case 5: {
      // Blocks and maps: arrays of plain structs; decode the fields the readers decode.
      for (size_t i = 0; i + sizeof(PhotonImpact) <= payload.size() && i < 4096; i += 24) {
        PhotonImpact p;
        std::memcpy(&p, payload.data() + i, sizeof p);
        (void)DecodeRgbe(p.power);
        (void)DecodeDirection(p.theta, p.phi);
        (void)DecodeOctahedral(p.normal);
      }
      break;
    }
    case 6: {
      std::vector<VisibleLight> v;
      (void)DecodeLightVisibility(payload, &v, version);
      break;
    }
    case 7: {
      RoomStats s;
      (void)DecodeRoomStats(payload, &s, version);
      break;
    }
    case 8: {
      TraceConfig c;
      (void)DecodeTraceConfig(payload, &c, version);
      break;
    }
    case 9: {
      EmissionProgress e;
      (void)DecodeEmissionProgress(payload, &e);
      break;
    }
    case 10: {
      View v;
      (void)DecodeView(payload, &v);
      break;
    }
    case 11: {
      RoomGrid g;
      (void)DecodeRoomGrid(payload, &g, version);
      break;
    }
  }
}

}  // namespace
}  // namespace cellar

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cellar;
  if (size == 0) return 0;
  constexpr int kKinds = int(sizeof(kFormats) / sizeof(kFormats[0]));
  const int which = data[0] % kKinds;
  const ByteView rest(data + 1, size - 1);

  // As a bare payload, at each version this build reads.
  for (uint16_t v = kFormats[which]->expect.min_version; v <= kFormats[which]->expect.max_version;
       ++v) {
    DecodePayload(which, rest, v);
  }

  // As a framed value: the checksum almost never matches random bytes, so the header checks are
  // also run on their own.
  DecodeScratch scratch;
  ByteView payload;
  uint16_t version = 0;
  const RecordFormat& f = *kFormats[which];
  RecordHeader h;
  (void)DecodeRecordHeader(rest, f.expect, "fuzz", &h);
  if (DecodeRecord(rest, f.expect, "fuzz", &scratch, &payload, &version).ok()) {
    DecodePayload(which, payload, version);
  }
  std::vector<PendingPhoton> pending_copy;
  MappedArray<PendingPhoton> pending;
  (void)DecodeBlock(rest, kPendingBlockFormat, "fuzz", &pending_copy, &pending);
  std::vector<PhotonImpact> impact_copy;
  MappedArray<PhotonImpact> impacts;
  (void)DecodeBlock(rest, kImpactBlockFormat, "fuzz", &impact_copy, &impacts);
  ImpactBlockScratch impact_scratch;  // every impact layout (schema/impact_layouts.h)
  uint64_t impact_count;
  (void)PeekImpactBlockCount(rest, "fuzz", &impact_count);
  (void)DecodeImpactBlock(rest, "fuzz", &impact_scratch, &impacts);
  std::vector<QueuedRay> ray_copy;
  MappedArray<QueuedRay> rays;
  (void)DecodeBlock(rest, kRayBlockFormat, "fuzz", &ray_copy, &rays);
  return 0;
}
