// A digest of a building's lighting results as stored, independent of how they were computed.
//
// It covers the photons, wherever they are stored: the impact blocks of each room, hashed in a
// canonical order (sorted by their bytes, kd-tree flags cleared), so the digest does not depend on
// the order rooms were visited, on the number of threads, or on how a run was interrupted and
// resumed; and the photon maps, hashed as stored (header: count, quantization frame, flags; then
// the nodes), their builder already putting photons in a canonical order. `cellar maps` of a
// finished trace consumes each room's blocks into its maps, so after it the impacts part covers
// empty rooms and the maps part every photon. Equal digests mean equal results at the same stage
// (after the same trace, after maps of it); a database whose maps run was interrupted and resumed
// has the digest of one whose run was not.
#pragma once

#include <cstdint>
#include <string>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct BuildingDigest {
  uint64_t impacts = 0;  // XXH3-64 over every room's canonical impacts
  uint64_t maps = 0;     // XXH3-64 over every room's photon map payload
  uint64_t impact_count = 0;
  uint64_t map_count = 0;    // rooms with a photon map
  uint64_t map_photons = 0;  // photons in them (global and caustic)
  // Both hashes as one 32-digit hex string.
  std::string ToString() const;
};

Status ComputeDigest(BuildingDb& db, BuildingDigest* digest);

}  // namespace cellar
