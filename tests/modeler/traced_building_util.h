// A helper of the import tests: tracing an imported building and checking what every traced
// building must hold, whatever it is.
#pragma once

#include <cstdint>

#include "schema/building_db.h"
#include "schema/room_stats.h"

namespace cellar::testing {

// Traces `db` at `photons_per_light` and returns the building's ledger (TotalStats), having
// checked (gtest failures otherwise) that the trace succeeded, that the ledger closes (every
// emitted path absorbed, escaped, capped or exited) and that `cellar verify` finds nothing.
RoomStats TraceAndCheck(BuildingDb& db, uint32_t photons_per_light);

}  // namespace cellar::testing
