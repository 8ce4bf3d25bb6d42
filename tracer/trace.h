// The photon tracer: the paper's room-by-room propagation, one LMDB write transaction per room
// visit.
//
// TraceBuilding repeatedly picks the room with the most photons waiting (not yet emitted from its
// lights, plus pending photons that entered through portals), loads it, traces those photons in
// it on several threads, and commits in one transaction: the impact blocks stored in the room,
// the pending blocks for its neighbours, the consumed pending blocks deleted, the room's
// statistics and its lights' emission progress. The commit runs on a writer thread while the next
// visit traces; the commits happen in visit order, one at a time. A crash leaves the database at
// the last commit; running TraceBuilding again continues from there.
//
// Thread safety: one TraceBuilding per database at a time.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "accel/room_accel_loader.h"
#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct TraceOptions {
  uint32_t photons_per_light = 50000;
  int threads = 0;            // 0: every core
  uint32_t max_bounces = 64;  // a path reflected this many times stops (counted as capped)
  uint64_t seed = 1;
  uint32_t pending_block_photons = 16384;  // MAX_TMP_PHOTONS: photons per pending record
  uint32_t portal_rows = 32;               // rows of the write-combining table TP
  // Layout and codec of the impact blocks (schema/impact_layouts.h). Unset: a new trace uses
  // kDefaultImpactBlockCoding, a resumed one keeps its own; set and different from the resumed
  // trace's: InvalidArgument.
  std::optional<ImpactBlockCoding> impact_blocks;
  // Bounds one transaction's memory: the photons in flight and what they store (about 100
  // bytes of results per photon, twice: one visit traces while the one before it is written),
  // whatever the size of the building. Changing it changes the visits, hence which Embree
  // builder makes each BVH, which may change a few paths (docs/architecture.md).
  uint64_t max_photons_per_visit = 1u << 20;
  bool restart = false;                  // discard an earlier trace and start over
  bool progress = false;                 // progress line on stderr
  AccelKind accel = AccelKind::kEmbree;  // grid: the stored grids (`cellar reindex`)
  // Loaded rooms kept between visits (accel/room_cache.h); 0 reloads every visit (the paper).
  // Pays on a building that fits in it, costs on one that does not (page faults on fresh memory
  // for every load), hence off by default; measured by bench/ab-trace with --cache-mb
  // (docs/results.md).
  uint64_t cache_bytes = 0;
  // Light-to-room visibility by rays after the photons (tracer/light_visibility.h): rays aimed at
  // each portal per (light, room reached); 0: a new trace keeps the photons' visibility only. A
  // resumed trace keeps the value it was started with.
  uint32_t light_samples_per_portal = 16;  // kDefaultLightSamplesPerPortal
};

struct TraceSummary {
  double seconds = 0;
  uint64_t room_visits = 0;
  uint64_t room_loads = 0;        // visits that read the room from disk (the rest hit the cache)
  uint64_t commits = 0;           // write transactions: one per visit, or per group of small visits
  uint64_t heap_trims = 0;        // times free heap memory was returned to the system
  uint64_t prefetched_loads = 0;  // loads decoded and built ahead, on a guess that was right
  uint64_t dropped_prefetches = 0;  // rooms decoded and built ahead on a wrong guess
  // Small visits traced together with others, a room per task (rooms that share no portal; their
  // reading, decoding and structure count as propagating).
  uint64_t batched_visits = 0;
  uint64_t batches = 0;
  uint64_t grid_loads = 0;  // visits that read the room's stored grid (all of them with --accel
                            // grid; with embree, the visits too small to pay for a BVH)
  uint64_t emitted_paths = 0;       // in this run
  uint64_t impacts = 0;             // stored in this run
  uint64_t caustic_impacts = 0;  // of which caustic photons (light, mirrors only, diffuse surface)
  uint64_t portal_crossings = 0;
  uint64_t peak_anon_bytes = 0;   // RssAnon high-water mark seen while tracing
  uint64_t peak_file_bytes = 0;   // RssFile high-water mark (mapped database pages)
  bool already_complete = false;  // nothing was left to trace
  // Where the scheduler's thread spent its time (wall clock, summed over visits). The next
  // rooms' decoding and BVH building run as tasks beside the propagation, and each visit's write
  // transaction on a writer thread; only the time spent waiting for them is counted.
  double load_seconds = 0;       // reading rooms (and decoding those not prefetched), planning
  double accel_seconds = 0;      // waiting for a room's decoding and acceleration structure
  double propagate_seconds = 0;  // tracing photons on every thread
  double commit_seconds = 0;     // merging results, waiting for the writer thread
  // The light rays of this run (tracer/light_visibility.h): segments cast, rooms loaded, (light,
  // room) pairs found and of those the ones photons had not found, time.
  uint64_t light_rays = 0;
  uint64_t light_ray_loads = 0;
  uint64_t light_ray_pairs = 0;
  uint64_t light_ray_pairs_added = 0;
  double light_ray_seconds = 0;
};

Status TraceBuilding(BuildingDb& db, const TraceOptions& options, TraceSummary* summary);

}  // namespace cellar
