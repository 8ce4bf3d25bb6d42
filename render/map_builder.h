// The `cellar maps DB` job: turns every room's photon impacts into its photon map.
//
// For each room, the impact blocks (impacts table) are gathered from the memory map, organized as
// a left-balanced kd-tree of 16-byte nodes (render/photon_map.h) and stored as one record in the
// maps table. The maps of a finished trace consume the blocks: the transaction that writes a
// room's maps deletes its blocks, so each photon is stored once and a crash leaves either the
// blocks or the maps (docs/record-format.md, "A photon is stored once"). Rooms are committed
// whole, so an interrupted run leaves complete maps of some rooms and the blocks of the others;
// the next run skips the rooms whose maps match their impacts, and builds the others.
//
// Thread safety: BuildPhotonMaps uses the database's environment exclusively while it runs; the
// caller must hold no transaction on it and run no other writer in this process.
#pragma once

#include <cstdint>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct MapBuildOptions {
  int threads = 0;        // 0 = all cores
  bool progress = false;  // a progress line on stderr
  bool rebuild = false;   // rebuild rooms that already have a map
  // Put caustic photons (kImpactCausticFlag) into a caustic map of their own; false leaves every
  // photon in the global map (the renderer then estimates caustics with the global k and radius).
  bool caustic_map = true;
  // Build maps from an unfinished trace: a preview. Without it an unfinished trace is refused
  // (NotReady). A resumed trace deletes a room's maps when it stores more photons there, and
  // render and probe read maps of an unfinished trace only when asked for a preview.
  bool preview = false;
  // Rooms with at least this many impacts are built in place (below); smaller ones in allocated
  // memory, several at once. Both give the same bytes; tests lower it to compare them.
  uint64_t in_place_photons = uint64_t(1) << 19;
};

// A room of in_place_photons or more is built in place, inside the writer's transaction: its
// maps' records are reserved in the memory map (ReservePhotonMap, the chunk records of a map of
// more than kMapChunkNodes aliased end to end), the photons decoded from their blocks straight
// into the reserved nodes and the kd-tree built there by in-place selection
// (BuildLeftBalancedKdTreeInPlace). What the build touches is the records themselves: with a
// write-map environment (EnvOptions::write_map) the file's pages, page cache, so a room needs no
// memory in proportion to its photons but the bitmap of the build's last pass (1 bit per photon).
// Without it a chunked map is built in memory of its own and copied into its chunk records, whose
// pages LMDB allocates for the transaction: two copies of the map (32 bytes per photon) until the
// commit. `cellar maps` therefore opens the database with write_map when a room's map passes
// kWriteMapRecordBytes (LargestMapToBuild).
inline constexpr uint64_t kWriteMapRecordBytes = uint64_t(128) << 20;

struct MapBuildSummary {
  uint64_t rooms_built = 0;            // rooms given a map (those with impacts)
  uint64_t rooms_skipped = 0;          // had maps that hold exactly their impacts (and !rebuild)
  uint64_t rooms_replaced = 0;         // had maps that did not (built from another trace): rebuilt
  bool preview = false;                // built from an unfinished trace
  uint64_t photons = 0;                // in the maps built by this run (global and caustic)
  uint64_t rooms_without_impacts = 0;  // rooms read and found empty: no map written
  uint64_t caustic_maps = 0;           // rooms given a caustic map (they have caustic photons)
  uint64_t caustic_photons = 0;        // of `photons`, in caustic maps
  double seconds = 0;                  // wall time of the run
  uint64_t bytes_written = 0;          // framed map records stored by this run
  uint64_t commits = 0;  // write transactions (many rooms each: render/map_builder.cc)
};

// Builds the photon map of every room 0..room_count-1 (room_count from the building meta stored in
// the database). Refuses, with NotReady, a database whose trace is unfinished (unless
// options.preview) or that was never traced. A room without impacts gets no map (ReadPhotonMap says
// NotFound, which the renderer reads as an empty map; a later run looks at the room again, a cursor
// seek). The impacts flagged kImpactCausticFlag go into the room's caustic map (WriteCausticMap),
// written in the same transaction and only for rooms that have such photons; the global map holds
// the rest, so no photon is in both. Unless the trace is unfinished (a preview: the maps are
// copies), the same transaction deletes the room's impact blocks and the maps carry
// kMapConsumedImpacts; a rebuild of such a room reads its photons back from its maps. Rooms are
// read, built in parallel on options.threads threads and written in room order; at most a few
// rooms' photons are in memory at once. The next room is read while an earlier one is written.
//
// Errors: a damaged impact block gives a Corruption naming the table and key ("impacts key
// 00000003.00000000.00000001: ..."), as does an impact with a non-finite position; a room with more
// impacts than one record can hold gives InvalidArgument. Maps committed before the error stay
// (each one whole); no map is written for the failing room or after it. *summary (when not null)
// is filled in either case with what was done.
Status BuildPhotonMaps(BuildingDb& db, const MapBuildOptions& options, MapBuildSummary* summary);

// The impacts of the largest room BuildPhotonMaps would build in place with these options (0 when
// none): from the blocks' headers, one read transaction.
Status LargestMapToBuild(BuildingDb& db, const MapBuildOptions& options, uint64_t* photons);

}  // namespace cellar
