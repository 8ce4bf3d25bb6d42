// Helpers of the modeler tests: preset options, and rooms read back in world coordinates (the
// helpers every test shares are in tests/support/).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "modeler/generate.h"
#include "schema/building_db.h"
#include "schema/meta_records.h"
#include "schema/room.h"

namespace cellar::testing {

// The options of preset `name` with `seed` and `floors` (0: the preset's default).
GenerateOptions Preset(const std::string& name, uint64_t seed = 1, uint32_t floors = 0);

std::vector<Room> ReadRooms(BuildingDb& db);
// Reads the rooms one at a time, in id order, and hands each to `fn`: for buildings too large to
// hold in memory at once.
void ForEachRoom(BuildingDb& db, const std::function<void(const Room&)>& fn);
// XXH3-64 of a file's bytes (0 when it cannot be read).
uint64_t FileDigest(const std::string& path);
BuildingMeta ReadMeta(BuildingDb& db);
// The statistics of every room added up (a trace's ledger over the building).
RoomStats TotalStats(BuildingDb& db);

// Vertex i of triangle t of r in world coordinates.
Vec3d WorldVertex(const Room& r, uint32_t t, int i);

// A triangle in world coordinates with its vertices in a canonical order (the lexicographically
// smallest first, winding kept), for comparing triangles between rooms and buildings.
struct WorldTriangle {
  std::array<Vec3d, 3> v;
  Vec3f albedo;
  bool operator<(const WorldTriangle& o) const;
};
WorldTriangle CanonicalTriangle(const Room& r, uint32_t t, bool keep_winding);
// True when a and b have the same vertices within `tolerance` (metres) per coordinate.
bool SameTriangle(const WorldTriangle& a, const WorldTriangle& b, double tolerance);

// Directed edges of `triangles` (indices into r.triangles) without exactly one twin running the
// other way: zero for a closed, consistently wound surface whose triangles share their vertices
// (a T-junction or a duplicated vertex leaves edges without twins).
int UnmatchedEdges(const Room& r, const std::vector<uint32_t>& triangles);

// The box [lo, hi] spanned by a room's vertices, in world coordinates.
void RoomBounds(const Room& r, Vec3d* lo, Vec3d* hi);

}  // namespace cellar::testing
