// A digest of a building's lighting results, independent of how they were computed.
//
// The impacts of each room are hashed in a canonical order (sorted by their bytes, kd-tree flags
// cleared), so the digest does not depend on the order rooms were visited, on the number of
// threads, or on how a run was interrupted and resumed; the photon maps are hashed as stored
// (their builder already puts photons in a canonical order). Equal digests mean equal results.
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
  uint64_t map_count = 0;  // rooms with a photon map
  // Both hashes as one 32-digit hex string.
  std::string ToString() const;
};

Status ComputeDigest(BuildingDb& db, BuildingDigest* digest);

}  // namespace cellar
