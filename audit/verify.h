// VerifyBuilding: `cellar verify`, a check of every record of a building database. It lies in
// audit/, above tracer/ and render/, whose rules (the path ledger, the kd-tree order) it checks,
// and below cli/.
//
// Every value of every table is decoded (framing and checksum, then its payload) and checked
// against the invariants the writers keep:
//   * rooms pass Room::Validate(); every room 0..room_count-1 exists; portal neighbours are other
//     rooms of the building and portals are symmetric (A leads to B iff B leads to A);
//   * no NaN or infinity in vertices, light powers, impact positions and powers (as DecodeRgbe
//     reads them), pending photons, queued rays, photon maps and statistics;
//   * impacts lie inside their room's bounds (with a small tolerance);
//   * photon maps are left-balanced kd-trees (photon_map.h) holding as many photons as the room's
//     impact blocks;
//   * the statistics agree with the records: a room's impacts with its impact blocks, its
//     emitted paths with its emission progress, and the path ledger holds building-wide
//     (emitted = absorbed + escaped + capped + exited + photons waiting in pending blocks) and per portal
//     (photons out of A to B = photons into B from A + photons from A waiting in B's blocks).
// A damaged record is reported once (its first problem) and the check goes on with the next one.
//
// Read-only: everything is read in one read transaction, a consistent snapshot, so it works while
// a trace commits beside it.
//
// Thread safety: VerifyBuilding uses its own read transaction; it may run beside any other user
// of the database.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct VerifyProblem {
  std::string table;  // "impacts"
  std::string where;  // "impacts key 00000003.00000000.00000001" (or just the table's name)
  std::string what;   // "checksum mismatch in impact block record (1572888 bytes)"
  // "impacts key 00000003.00000000.00000001: checksum mismatch ...".
  std::string ToString() const { return where + ": " + what; }
};

struct VerifyReport {
  std::vector<VerifyProblem> problems;
  uint64_t records = 0;  // values read, every table
  uint64_t rooms = 0;    // room records that decoded
  uint64_t impacts = 0;  // photons stored: in impact blocks, and in maps that consumed theirs
  uint64_t pending_photons = 0;  // photons waiting in pending blocks
  uint64_t map_photons = 0;      // photons in photon maps
  uint64_t maps = 0;
  bool traced = false;  // a trace configuration exists
  bool ok() const { return problems.empty(); }
};

// Fills *report with every problem found. Returns a non-OK status only when the database cannot
// be read at all (the read transaction or a cursor fails); damaged records are problems in the
// report, not errors. REQUIRES: db was opened (its meta read).
Status VerifyBuilding(BuildingDb& db, VerifyReport* report);

}  // namespace cellar
