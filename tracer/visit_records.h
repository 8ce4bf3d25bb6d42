// What a room visit reads and what it commits: VisitPlan, gathered from the visit's records
// before any photon moves, and VisitWrite, everything its write transaction stores, owned so that
// the transaction can run on the commit thread while the next visit traces.
//
// Thread safety: plain data and functions of their arguments; a VisitPlan's pending photons are
// views into its transaction's pages. Internal to tracer/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include "engine/env.h"
#include "engine/status.h"
#include "schema/building_db.h"
#include "tracer/portal_queue.h"
#include "tracer/propagate.h"

namespace cellar {

// Photons per parallel work item. Fixed (not derived from the thread count) so that the merged
// output is the same for any number of threads.
inline constexpr uint32_t kChunkPhotons = 512;

// One parallel work item of a visit: either a run of a light's photons or a run of pending ones.
struct WorkChunk {
  bool emission;
  uint32_t light_index;          // emission
  uint32_t first, count;         // emission
  const PendingPhoton* pending;  // pending: points into the map (valid while the read txn lives)
  size_t pending_count;
};

// What a visit traces and what it read, gathered before any photon moves. Pending photons are
// views into the transaction's pages (valid until its next write), or copies of blocks that were
// not aligned.
struct VisitPlan {
  EmissionProgress progress;  // as it will be after this visit's emission
  std::vector<VisibleLight> visible;
  std::vector<WorkChunk> chunks;
  std::vector<uint64_t> consumed_seqs;  // pending blocks to delete
  MisalignedBlocks<PendingPhoton> misaligned;
  RoomStats delta;  // photons in, per neighbour
  uint64_t emitted_now = 0;
  uint64_t consumed_photons = 0;
  uint64_t photons() const { return emitted_now + consumed_photons; }
};

// Everything a visit writes, owned, so that its transaction can run on the writer thread while
// the next visit traces. `results` is the buffer of chunk results the visit filled; it stays
// untouched until the write is done.
struct VisitWrite {
  uint32_t room = 0;
  uint64_t photons = 0;                 // traced by the visit: emitted + consumed
  uint64_t emitted = 0;                 // from the room's lights
  uint64_t consumed = 0;                // from its pending blocks
  std::vector<uint64_t> consumed_seqs;  // pending blocks of `room` to delete
  const std::vector<ChunkResult>* results = nullptr;
  size_t chunk_count = 0;
  uint64_t impacts = 0;
  // The frame room16 impact blocks are written in: RoomImpactFrame of the room's vertex bounds
  // (RoomImpactFrameOf), the same for every visit of the room.
  PhotonFrame impact_frame;
  std::vector<PendingPhotonBlock> blocks;  // for the neighbours
  RoomStats delta;
  bool write_progress = false;  // the room has lights
  EmissionProgress progress;
  // Lights that reached a neighbour unreflected, by neighbour: (neighbour, light as seen from it).
  std::vector<std::pair<uint32_t, VisibleLight>> visibility;

  // Whether a visit of `other` reads anything this write changes (its pending blocks, emission
  // progress or light visibility).
  bool Touches(uint32_t other) const {
    if (other == room) return true;
    for (const PendingPhotonBlock& b : blocks) {
      if (b.room == other) return true;
    }
    for (const auto& v : visibility) {
      if (v.first == other) return true;
    }
    return false;
  }
};

// Reads what a visit of `room` traces (its lights' next photons, then its pending blocks in key
// order: `max_photons_per_visit` photons, at least 1, passed by less than a block since blocks
// are taken whole) and what it
// needs to write (emission progress, lights seen), through `txn`, which must stay open (and, for
// a write transaction, unwritten) while the plan's pending views are used.
Status PlanVisit(const Transaction& txn, const BuildingTables& t, uint32_t photons_per_light,
                 uint64_t max_photons_per_visit, uint32_t room, VisitPlan* plan);

// Corruption unless `room`'s emission progress lists one count per light of the room.
Status CheckEmissionProgress(uint32_t id, const EmissionProgress& progress, const Room& room);

// RoomImpactFrame (schema/impact_layouts.h) of the bounds of `room`'s vertices.
PhotonFrame RoomImpactFrameOf(const Room& room);

// The visit's chunk results merged in chunk order into what it writes (w.results left unset):
// the outgoing photons go through `queue` into blocks for the neighbours (the queue flushed, its
// finished blocks taken), the caustic impacts are added to *caustic_impacts.
VisitWrite MergeVisit(uint32_t id, const Room& room, VisitPlan&& plan,
                      const std::vector<ChunkResult>& results, bool from_disk, PortalQueue* queue,
                      uint64_t* caustic_impacts);

// The visit's transaction body: deletes the consumed pending blocks, writes the impact blocks
// (in `coding`, staged one block at a time in *staged), the neighbours' pending blocks, the
// room's statistics, emission progress and the neighbours' light visibility, and deletes the
// room's photon maps when it stored impacts. REQUIRES: w.results holds w.chunk_count results.
Status WriteVisit(WriteTransaction& txn, const BuildingTables& t, const ImpactBlockCoding& coding,
                  const VisitWrite& w, std::vector<PhotonImpact>* staged);

}  // namespace cellar
