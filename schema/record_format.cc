#include "schema/record_format.h"

namespace cellar {

namespace {

constexpr RecordFormat MakeFormat(RecordType type, uint16_t version, Codec codec,
                                  const char* name) {
  return RecordFormat{type, version, codec, RecordExpectation{uint16_t(type), 1, version, name}};
}

}  // namespace

const RecordFormat kBuildingMetaFormat =
    MakeFormat(RecordType::kBuildingMeta, 1, Codec::kRaw, "building meta");
const RecordFormat kRoomFormat = MakeFormat(RecordType::kRoom, 5, Codec::kLz4, "room");
const RecordFormat kPendingBlockFormat =
    MakeFormat(RecordType::kPendingBlock, 1, Codec::kRaw, "pending photon block");
const RecordFormat kImpactBlockFormat =
    MakeFormat(RecordType::kImpactBlock, 1, Codec::kRaw, "impact block");
// Version 3 gives the header's last word a meaning (the map's chunk count); a version 2 record
// has 0 there and reads as an unchunked map.
const RecordFormat kPhotonMapFormat =
    RecordFormat{RecordType::kPhotonMap, 3, Codec::kRaw,
                 RecordExpectation{uint16_t(RecordType::kPhotonMap), 2, 3, "photon map"}};
const RecordFormat kPhotonMapChunkFormat =
    MakeFormat(RecordType::kPhotonMapChunk, 1, Codec::kRaw, "photon map chunk");
const RecordFormat kRayBlockFormat = MakeFormat(RecordType::kRayBlock, 1, Codec::kRaw, "ray block");
const RecordFormat kLightVisibilityFormat =
    MakeFormat(RecordType::kLightVisibility, 2, Codec::kRaw, "light visibility");
const RecordFormat kRoomStatsFormat =
    MakeFormat(RecordType::kRoomStats, 4, Codec::kRaw, "room statistics");
const RecordFormat kTraceConfigFormat =
    MakeFormat(RecordType::kTraceConfig, 2, Codec::kRaw, "trace configuration");
const RecordFormat kEmissionProgressFormat =
    MakeFormat(RecordType::kEmissionProgress, 1, Codec::kRaw, "emission progress");
const RecordFormat kViewFormat = MakeFormat(RecordType::kView, 1, Codec::kRaw, "view");
const RecordFormat kGridFormat = MakeFormat(RecordType::kGrid, 3, Codec::kLz4, "grid");
const RecordFormat kRoomFactsFormat =
    MakeFormat(RecordType::kRoomFacts, 2, Codec::kRaw, "room facts");
const RecordFormat kLightRayProgressFormat =
    MakeFormat(RecordType::kLightRayProgress, 1, Codec::kRaw, "light ray progress");

}  // namespace cellar
