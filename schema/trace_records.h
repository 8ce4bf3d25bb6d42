// What a trace records of its run besides impacts: its configuration (TraceConfig), each room's
// emission progress, and each room's visible lights (the lights of other rooms whose photons
// reached it without a reflection), with their payload codecs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/bytes.h"
#include "engine/record.h"
#include "engine/status.h"
#include "schema/photon_packing.h"
#include "schema/room.h"
#include "schema/vec.h"

namespace cellar {

// ---------------------------------------------------------------------------------------------
// lightvis: the lights of other rooms whose photons reached this room without a reflection

struct VisibleLight {
  uint32_t room = 0;  // the light's own room
  Vec3d room_origin;  // so the light can be placed in world coordinates without loading its room
  Light light;
};

// run: how far the trace's light rays have come (tracer/light_visibility.h). The rays of the
// lights of rooms [0, next_room) have been traced and their rooms merged into `lightvis`; the
// pass is done when next_room is the building's room count. A trace without this record (one
// made with --visibility-rays 0, or before the pass existed) has photon visibility only.
struct LightRayProgress {
  uint32_t samples_per_portal = 0;  // rays per (light, portal of a room it reaches); >= 1
  uint32_t next_room = 0;
};

// ---------------------------------------------------------------------------------------------
// run: the trace's configuration and per-room emission progress

struct TraceConfig {
  uint64_t seed = 1;
  uint32_t photons_per_light = 0;
  uint32_t max_bounces = 0;
  uint32_t pending_block_photons = 0;  // MAX_TMP_PHOTONS
  uint32_t portal_rows = 0;            // rows of the write-combining table
  uint64_t next_sequence = 0;          // unused by v1 readers; kept for layout stability
  // Version 2: how the trace stores its impact blocks. Version 1 records read as cellar24, raw.
  ImpactLayout impact_layout = ImpactLayout::kCellar24;
  Codec impact_codec = Codec::kRaw;
};

struct EmissionProgress {
  std::vector<uint32_t> emitted;  // photons emitted so far, one entry per light of the room
};

void EncodeLightVisibility(const std::vector<VisibleLight>& v, std::string* out);
// `version` 1 holds no kGoniometric light (refused as malformed); 2 may (its intensity table
// after the light's power).
Status DecodeLightVisibility(ByteView payload, std::vector<VisibleLight>* v, uint16_t version = 2);
void EncodeLightRayProgress(const LightRayProgress& p, std::string* out);
Status DecodeLightRayProgress(ByteView payload, LightRayProgress* p);
void EncodeTraceConfig(const TraceConfig& c, std::string* out);
// `version` is the record's format version (1 has no impact layout and codec).
Status DecodeTraceConfig(ByteView payload, TraceConfig* c, uint16_t version = 2);
void EncodeEmissionProgress(const EmissionProgress& e, std::string* out);
Status DecodeEmissionProgress(ByteView payload, EmissionProgress* e);

}  // namespace cellar
