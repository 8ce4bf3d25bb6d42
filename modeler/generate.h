// Building generators: the paper's L-Shape building and small scenes with known answers.
//
// Presets:
//   lshape            the L-Shape of Fradin et al. 2005 (Tables 1-2): two wings around corridors,
//                     27 rooms on 2 floors, 24 ceiling lights, ~336,500 furnished triangles, one
//                     library hall of ~68,400; floors beyond 2 repeat the upper floor.
//   box               one closed 4 x 4 x 3 m room, every surface albedo 0.5, one 100 W point light
//                     at its centre (the analytic test scene).
//   two-rooms         two 4 x 4 x 3 m rooms side by side, a door portal between them, a 100 W
//                     point light in room 0 and a table in room 1.
//   two-rooms-merged  the same triangles as one room with the door left open (no portal), to
//                     compare the portal machinery against plain tracing.
//
// Conventions every reader relies on: metres, z up; room ids 0..N-1 written in id order; each
// room's origin is its min corner and its vertices are relative to it; rooms are closed cells
// facing inward; a door is a hole covered in both rooms by the same portal triangles.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct GenerateOptions {
  std::string preset;  // "lshape", "box", "two-rooms", "two-rooms-merged"
  uint64_t seed = 1;
  uint32_t floors = 0;  // 0: the preset's default (lshape: 2); presets without floors ignore it
};

// Called after each room is written: (rooms written, rooms in all).
using GenerateProgress = std::function<void(uint32_t done, uint32_t total)>;

// Names of the presets, for --help and error messages.
const std::vector<std::string>& PresetNames();

// Generates the building into `db` (created empty by BuildingDb::Create). Unknown preset:
// InvalidArgument "unknown preset 'x' (known: lshape, box, two-rooms, two-rooms-merged)"; lshape
// with more than 100 floors: InvalidArgument. Writes room by room, one env().Update() transaction
// per room, never holding the whole building in memory; then writes BuildingMeta (every count,
// the generator name, generator_params as a JSON object, seed, bounds, room bytes before and
// after LZ4) and a View named "default". The same options give the same bytes. On failure the
// rooms already written stay, without meta: BuildingDb::Open refuses such a database, and the
// caller should remove it.
Status Generate(const GenerateOptions& options, BuildingDb* db,
                const GenerateProgress& progress = {});

}  // namespace cellar
