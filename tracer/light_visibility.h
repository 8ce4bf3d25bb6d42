// Light-to-room visibility by rays: the paper's stochastic portal sampling (section 6), run by
// `cellar trace` after its photons, in addition to what unreflected photons record.
//
// For every light of non-zero power, rays go from the light (a point light's position, a random
// point of a rect light) to random points of each portal of its room, and straight on through
// every portal they meet, against the full geometry of each room they cross, until they hit a
// surface. Each room a ray enters lists the light. Whenever a light is found in a new room, rays
// are also aimed at random points of each of that room's portals (but the portals back into the
// light's own room), traced from the light again: a room seen through two doors in a row is
// reached by rays aimed at its own door, not only by those that happened to pass through it. The
// rays that are cast depend only on the set of (light, room) pairs found, so the result is the
// closure of that rule, whatever the order rays are traced in.
//
// Out of core like the photons: rays wait in one queue per room (in memory: a batch of source
// rooms' lights at a time), and rooms are loaded in waves of a few, those with the most rays
// waiting, each with the structure a tracer visit of as many impacts would take
// (ChooseVisitAccel: mostly the stored grid, as a room's rays are few against its triangles). A
// wave's rooms are decoded in parallel, then each room's rays are cast (in parallel, TBB) and
// those that cross a portal join the neighbour's queue. Random numbers are a
// pure function of (seed, light, room aimed at, portal, sample) and the order of visits a function
// of the batch, so the pairs found do not depend on threads or interruptions (the structures
// may disagree on a hit in the last bits, so a different batch size may change a rare pair).
//
// Resumable: each batch of source rooms is one write transaction that merges its rooms' new
// lights into `lightvis` and advances LightRayProgress (schema/trace_records.h) in `run`; a killed
// pass redoes the batch it was in. A trace is finished only when the pass is (TraceState).
//
// Cost: rays ~ sum over lights of (rooms reached x portals of those rooms x samples), each
// crossing a few rooms; a room is loaded about once per batch and per wave of rays that reach it
// when it has left the pass's room cache (cache_bytes) in between.
// A light seen only through an opening narrower than what `samples_per_portal` rays resolve can
// still be missed (the paper says as much); the tests bound what is missed against brute force.
//
// Thread safety: one pass per database at a time (the caller holds the job lock).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "accel/room_accel_loader.h"
#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

// Rays aimed at each portal per (light, room reached). 16 finds every light that gives a room
// more than 1% of its direct irradiance in tests/tracer/light_visibility_test.cc, at a cost small
// against the photons' (docs/results.md, Light visibility).
inline constexpr uint32_t kDefaultLightSamplesPerPortal = 16;
inline constexpr uint32_t kMaxLightSamplesPerPortal = 4096;

struct LightRayOptions {
  uint32_t samples_per_portal = kDefaultLightSamplesPerPortal;  // >= 1
  uint64_t seed = 1;
  AccelKind accel = AccelKind::kEmbree;
  // Emitting lights per batch (whole source rooms, at least one): bounds the rays in memory.
  uint32_t batch_lights = 2048;
  // Rooms kept loaded between their waves of rays (accel/room_cache.h), least recently used out
  // first. Rays reach a room in waves from several portals, and a pass without a cache decoded
  // each room about four times per batch (tower --floors 10: 7,695 loads of 2,000 rooms reached
  // batch by batch). What is kept changes no ray: a room is reused only with the structure a
  // fresh load would take.
  uint64_t cache_bytes = uint64_t(128) << 20;
  // Called after each batch's commit with the source rooms done and the building's room count
  // (RunLightRayPass; may be empty).
  std::function<void(uint32_t done, uint32_t rooms)> progress;
};

struct LightRaySummary {
  uint64_t rays = 0;         // ray segments cast (one per room crossed)
  uint64_t room_loads = 0;   // rooms decoded with their structure
  uint64_t grid_loads = 0;   // of which read the room's stored grid (ChooseVisitAccel)
  uint64_t pairs_found = 0;  // (light, room) pairs the rays found, own rooms excluded
  uint64_t pairs_added = 0;  // of which `lightvis` did not already hold
  uint32_t batches = 0;
  double seconds = 0;
};

// The rays of the lights of rooms [first_room, end_room) through the snapshot `txn`: *found maps
// each room reached to the lights found there (ordered by light id, the light's own room left
// out). Errors: reading or loading a room. `validated` (optional): the rooms and grids already
// checked (schema/building_db.h), such as the trace's, so that a room loaded again is not
// validated again (without it, validation was a third of the pass's time on the tower).
Status TraceLightRays(const Transaction& txn, const BuildingTables& tables, uint32_t first_room,
                      uint32_t end_room, const LightRayOptions& options,
                      std::map<uint32_t, std::vector<VisibleLight>>* found,
                      LightRaySummary* summary, ValidatedRooms* validated = nullptr);

// The pass of `cellar trace`: continues from the stored LightRayProgress (does nothing without
// one, or when it is done), batch by batch, each merged into `lightvis` in its own write
// transaction. The progress record's samples per portal are used (options.samples_per_portal is
// ignored). `validated` as for TraceLightRays. REQUIRES: the caller holds no transaction on the
// database.
Status RunLightRayPass(BuildingDb& db, LightRayOptions options, LightRaySummary* summary,
                       ValidatedRooms* validated = nullptr);

}  // namespace cellar
