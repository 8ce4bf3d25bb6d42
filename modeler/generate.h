// Building generators: the paper's buildings and small scenes with known answers.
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
//   zbuilding         the Z-Building (Tables 1-2): three wings drawn as a Z, 22 rooms, 15 lights,
//                     ~1,074,000 triangles per floor, a library hall of ~217,400; --floors N
//                     stacks N copies joined by stairwells (Z-Building_021, _101 of Table 3).
//   octagon           the Octagon (Tables 1-2): eight wings around a central hall on 3 floors,
//                     232 rooms, 155 lights, ~5,250,000 triangles, the ground-floor hall alone
//                     ~452,000 (the method's worst case); floors beyond 3 repeat the upper floor.
//   tower             the Tower: 178 rooms, 610 lights and ~10.74 million triangles per floor,
//                     every triangle its own (no instancing); --floors defaults to 100
//                     (Tower_100: 17.8K rooms, 61K lights, ~1.074 billion triangles), and
//                     --floors 24 or 40 are the first floors of it (Tower_024, Tower_040).
//
// Conventions every reader relies on: metres, z up; room ids 0..N-1 written in id order; each
// room's origin is its min corner and its vertices are relative to it; rooms are closed cells
// facing inward; a door is a hole covered in both rooms by the same portal triangles.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct GenerateOptions {
  std::string preset;  // one of PresetNames()
  uint64_t seed = 1;
  uint32_t floors = 0;  // 0: the preset's default (lshape 2, zbuilding 1, octagon 3, tower 100);
                        // box and the two-rooms presets ignore it
  // The sphere preset only (refused for the others): its wall's albedo (unset: 0.5) and its
  // light's distance from the centre along +x, in metres (unset: 0).
  std::optional<float> albedo;
  std::optional<double> light_offset;
  // Threads building rooms for zbuilding, octagon and tower (the others build on the calling
  // thread): 0 uses every core, at most 8. The database holds the same bytes whatever the count.
  int threads = 0;
  // Bytes per triangle the caller adds to the database after Generate (for example the uniform
  // grids `cellar generate` builds next): counted in the disk check, so that the refusal covers
  // the whole job.
  double extra_bytes_per_triangle = 0;
  // The bytes free for the database on the filesystem that holds `dir`. Unset: statvfs(2). Tests
  // set it to see the refusal without filling a disk.
  std::function<Status(const std::string& dir, uint64_t* free_bytes)> free_space;
};

// Called after each room is written: (rooms written, rooms in all).
using GenerateProgress = std::function<void(uint32_t done, uint32_t total)>;

// Names of the presets, for --help and error messages.
const std::vector<std::string>& PresetNames();

// The database size a generation will reach, about: planned triangles times the bytes a triangle
// takes in the preset (measured) plus options.extra_bytes_per_triangle. InvalidArgument for an
// unknown preset or floor count.
Status EstimateDatabaseBytes(const GenerateOptions& options, uint64_t* bytes);

// Generates the building into `db` (created empty by BuildingDb::Create). Unknown preset:
// InvalidArgument "unknown preset 'x' (known: lshape, box, ...)"; more floors than a preset
// allows (lshape 100, octagon 100, zbuilding 1,000, tower 10,000): InvalidArgument. Before
// writing anything, compares EstimateDatabaseBytes with the free space of the filesystem holding
// the database and refuses a building that cannot fit: NoSpace "tower --floors 100 needs about
// 12.1 GB, only 5.2 GB free on /path", nothing written. Writes room by room, never holding the
// whole building (nor a floor of it) in memory: lshape, box and two-rooms one env().Update()
// transaction per room, zbuilding, octagon and tower a few consecutive rooms per transaction
// (see BuildingWriter::WriteRooms). Then writes BuildingMeta (every count, the generator name,
// generator_params as a JSON object, seed, bounds, room bytes before and after LZ4) and a View
// named "default". The same options give the same bytes, whatever `threads`. On failure the rooms
// already written stay, without meta: BuildingDb::Open refuses such a database, and the caller
// should remove it.
Status Generate(const GenerateOptions& options, BuildingDb* db,
                const GenerateProgress& progress = {});

// The rooms of a stacked preset (zbuilding, octagon, tower) one at a time, each built as
// Generate builds it for the same options (preset, floors, seed), without the rest of the
// building: for tests and tools that need a few rooms of a large building.
class PresetRooms {
 public:
  struct Entry {
    uint32_t id = 0, floor = 0;
    std::string name;  // Room::name
  };
  // InvalidArgument for a preset that is not stacked, an unknown one, or floors out of range.
  static Status Plan(const GenerateOptions& options, std::unique_ptr<PresetRooms>* out);
  ~PresetRooms();

  const std::vector<Entry>& rooms() const { return rooms_; }
  // NotFound for no room called `name` on `floor`.
  Status Find(uint32_t floor, const std::string& name, uint32_t* id) const;
  // Builds room `id` (InvalidArgument when id >= rooms().size()). Thread-safe.
  Status Build(uint32_t id, Room* out) const;

 private:
  struct Impl;
  explicit PresetRooms(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  std::vector<Entry> rooms_;
};

}  // namespace cellar
