// The record types of a building database and the format (type, version, codec) each is written
// in: the one table of what this build writes and what its readers accept. The byte layouts are
// drawn in docs/record-format.md.
//
// Every payload codec of schema/ (room_codec.h, room_grid_record.h, ...) follows one contract:
// encoders append the payload (no record header) to *out; decoders check that every byte was
// consumed and name the record type on failure. Record headers are added by the engine.
#pragma once

#include <cstdint>

#include "engine/record.h"

namespace cellar {

// Record type numbers (the header's first field). Never reuse a number.
enum class RecordType : uint16_t {
  kBuildingMeta = 1,
  kRoom = 2,
  kGrid = 3,
  kPendingBlock = 4,
  kImpactBlock = 5,
  kPhotonMap = 6,
  kRayBlock = 7,
  kLightVisibility = 8,
  kRoomStats = 9,
  kTraceConfig = 10,
  kEmissionProgress = 11,
  kView = 12,
  kImpactBlockJensen20 = 13,     // impact block, 20-byte Jensen layout (schema/impact_layouts.h)
  kImpactBlockQuantized16 = 14,  // impact block, 16-byte quantized layout
  kRoomFacts = 15,
  kLightRayProgress = 16,
  kImpactBlockRoom16 = 17,  // impact block, 16-byte layout over the room's frame (the default)
  kPhotonMapChunk = 18,     // a part of a photon map too large for one record
};

struct RecordFormat {
  RecordType type;
  uint16_t version;
  Codec codec;
  RecordExpectation expect;  // what readers of this build accept
};
extern const RecordFormat kBuildingMetaFormat;
extern const RecordFormat kRoomFormat;
extern const RecordFormat kPendingBlockFormat;
extern const RecordFormat kImpactBlockFormat;
extern const RecordFormat kPhotonMapFormat;
extern const RecordFormat kPhotonMapChunkFormat;
extern const RecordFormat kRayBlockFormat;
extern const RecordFormat kLightVisibilityFormat;
extern const RecordFormat kRoomStatsFormat;
extern const RecordFormat kTraceConfigFormat;
extern const RecordFormat kEmissionProgressFormat;
extern const RecordFormat kViewFormat;
extern const RecordFormat kGridFormat;
extern const RecordFormat kRoomFactsFormat;
extern const RecordFormat kLightRayProgressFormat;

}  // namespace cellar
