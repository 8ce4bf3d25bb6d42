// Luminaire schedules: the lights of a building given as luminaires (position, aim, luminous
// flux or an IES LM-63 file, colour temperature), placed into the rooms that contain them.
//
// The schedule is a JSON file (docs/luminaires.md):
//   {"luminaires": [
//     {"name": "office panel", "position": [2.0, 2.0, 2.95], "lumens": 3600, "cct": 4000},
//     {"name": "downlight", "position": [6, 2, 2.95], "aim": [0, 0, -1], "c0": [1, 0, 0],
//      "ies": "downlight.ies", "cct": 3000}]}
// position: world metres; aim: the direction of the luminaire's vertical angle 0 (default
// straight down); c0: its C0 axis (default: world +x, or +y when the aim is along x, made
// perpendicular to the aim); lumens: the luminous flux emitted; ies: a photometric file (a path
// relative to the schedule's directory), its distribution and, unless "lumens" is also given
// (which rescales it), its flux; with "lumens" alone the luminaire is an ideal cosine (Lambertian)
// emitter about its aim; cct: kelvin, 1,667 to 25,000 (default 4,000). Each needs lumens or ies.
//
// Photometric to radiometric: a luminaire of F lumens and colour temperature T emits RGB power
// (F / 683) * BlackBodyRgb(T) watts (schema/intensity_table.h: luminance-weighted watts at 683
// lm/W, the probe's lux convention), so its illuminance in lux is what its candela table gives.
//
// Placement: each luminaire goes into the lowest-numbered room whose closed surface (portals
// included) contains its position (a ray-parity test along three fixed directions, two of three
// agreeing); a luminaire inside no room is an error naming it.
//
// Thread safety: functions of their arguments; PlaceLuminaires writes the database.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/building_db.h"
#include "schema/intensity_table.h"
#include "schema/room.h"

namespace cellar {

struct Luminaire {
  std::string name;
  Vec3d position;  // world
  Vec3f aim{0, 0, -1}, c0{1, 0, 0};  // unit, perpendicular
  double lumens = 0;   // luminous flux emitted
  double cct = 4000;   // kelvin
  std::string ies;     // the photometric file as resolved, or "" (a cosine emitter)
  std::shared_ptr<const IntensityTable> table;  // its distribution (any scale)
};

struct LuminaireSchedule {
  std::string path;  // what errors name
  std::vector<Luminaire> luminaires;
};

// Parses a schedule's text (`name` for errors, `base_dir` for relative IES paths); reads the IES
// files it names. InvalidArgument "name: luminaire 'x': ..." naming the first problem (an IES
// file's own errors name that file and its line).
Status ParseLuminaireSchedule(const std::string& text, const std::string& name,
                              const std::string& base_dir, LuminaireSchedule* out);
// Reads the file at `path` and parses it. IOError when it cannot be read.
Status ReadLuminaireSchedule(const std::string& path, LuminaireSchedule* out);

// The light of luminaire `l` in a room whose origin is `room_origin`, numbered `id`.
Light LuminaireLight(const Luminaire& l, Vec3d room_origin, uint32_t id);

// Whether world point `p` lies inside `room`'s closed surface (see Placement above).
bool RoomContainsPoint(const Room& room, Vec3d p);

// For a writer that builds rooms one at a time (cellar import): the luminaires of `schedule`
// not yet marked in *placed (sized to the schedule) that `room` contains, in schedule order;
// each is marked. After the last room, UnplacedLuminaireError names the first left, if any.
std::vector<size_t> LuminairesInRoom(const LuminaireSchedule& schedule, const Room& room,
                                     std::vector<bool>* placed);
Status UnplacedLuminaireError(const LuminaireSchedule& schedule, const std::vector<bool>& placed);

struct LuminairePlacement {
  uint32_t luminaires = 0;     // placed (all of the schedule)
  uint32_t rooms_rewritten = 0;
  uint32_t lights = 0;         // the building's lights after placement
  double lumens = 0;           // the schedule's total flux
};

// Places the schedule's luminaires into the building of `db` (a generated building not yet
// traced): each room that contains some, or (unless keep_existing) had lights, is rewritten with
// its lights (the ones it had when keep_existing, then its luminaires in schedule order), every
// light of the building renumbered 0..n-1 in room order, and the meta's light count and room
// bytes updated, with "luminaires" (the schedule's path and count) added to its generator
// parameters. Finds every luminaire's room before writing anything: a luminaire in no room
// (InvalidArgument naming it and the schedule) leaves the database as it was. Rewrites a few
// rooms per transaction; a storage error part way leaves it partly rewritten (`cellar generate`
// writes to a staging directory it removes on failure).
Status PlaceLuminaires(BuildingDb* db, const LuminaireSchedule& schedule, bool keep_existing,
                       LuminairePlacement* out);

}  // namespace cellar
