// In-room photon propagation: the tracer's hot loop.
//
// PropagateChunk traces a run of photons through one loaded room until each one is absorbed,
// escapes, reaches the reflection limit or reaches a portal. Diffuse hits store an impact and
// continue by Russian roulette; mirrors reflect; a portal stops the photon and hands it to the
// adjacent room (the caller queues it). An impact whose path went from the light through mirrors
// only is flagged as a caustic photon (kImpactCausticFlag); the flag travels across portals in
// PendingPhoton::flags (kPendingCaustic). A chunk keeps kRayLanes photons in flight and casts
// their rays together (RoomAccel::IntersectLanes, one Embree packet): faster than rays cast one at
// a time, with the same digest on every preset compared (docs/design-measurements.md, "Design figures"). Everything a chunk produces goes into its ChunkResult, so chunks can run on
// any thread and their results are merged in chunk order: the output does not depend on the
// number of threads.
#pragma once

#include <cstdint>
#include <vector>

#include "accel/room_accel.h"
#include "schema/pending_records.h"
#include "schema/photon_packing.h"
#include "schema/room.h"
#include "schema/room_stats.h"

namespace cellar {

// Everything a chunk reads; immutable during a visit.
struct RoomContext {
  const Room* room = nullptr;
  const RoomAccel* accel = nullptr;
  uint64_t seed = 1;
  uint32_t max_bounces = 64;
  // The room has a mirror triangle (tracer/plan.h RoomHasMirrors). When false the hot loop treats
  // every hit as diffuse without looking at the material's kind.
  bool has_mirrors = true;
  // The room has an opening to the outside (RoomHasOutside); when false the hot loop does not
  // look for one.
  bool has_outside = true;
  // Offsets used to leave a surface and to enter through a portal: metres. Rooms are at most a
  // few hundred metres across, where a float's spacing is below 3e-5 m.
  float surface_offset = 1e-4f;
};

// A photon leaving the room through a portal.
struct OutgoingPhoton {
  uint32_t to_room;
  uint32_t light_id;  // for light-to-room visibility of unreflected photons
  PendingPhoton photon;
};

// Counters of one chunk (plain integers; summed into RoomStats by the caller).
struct ChunkCounters {
  uint64_t emitted = 0, entered = 0, impacts = 0, absorbed = 0, escaped = 0, capped = 0,
           portal_out = 0, exited = 0;
  uint64_t caustic_impacts = 0;  // of `impacts`, those flagged kImpactCausticFlag
  double stored_power[3] = {0, 0, 0};
  uint64_t bounce_histogram[kBounceHistogramSize] = {};
  uint64_t path_hits_histogram[kPathHitsHistogramSize] = {};
};

struct ChunkResult {
  std::vector<PhotonImpact> impacts;
  std::vector<OutgoingPhoton> outgoing;
  ChunkCounters counters;
  void Clear() {
    impacts.clear();
    outgoing.clear();
    counters = ChunkCounters();
  }
};

// Emits photons [first, first + count) of `light` (index into ctx.room->lights), each carrying
// power / photons_per_light, and traces them.
void EmitAndPropagate(const RoomContext& ctx, uint32_t light_index, uint32_t first, uint32_t count,
                      uint32_t photons_per_light, ChunkResult* out);

// Traces photons that entered the room through a portal (world coordinates in the records). Each
// starts inside the room: its crossing point moved onto this room's portal back to from_room, at
// least surface_offset inside the portal's edges and surface_offset beyond its plane
// (PortalEntryPoint, accel/portal_entry.h).
void PropagatePending(const RoomContext& ctx, const PendingPhoton* photons, size_t count,
                      ChunkResult* out);

}  // namespace cellar
