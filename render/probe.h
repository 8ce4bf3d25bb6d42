// Irradiance at surface points of one room, read from a traced building's photon map: the library
// side of `cellar probe` (the command parses the points, cli/probe_args.h, and prints).
//
// ProbeRoom takes points in world coordinates (doubles), turns each into the room's frame in
// double (point - room origin) and only then into float, so a building far from the origin
// (10^6 m) is probed with the precision of one at the origin. The photon map is read in place in
// one read transaction. The direct part comes from the bounce-0 photons (DirectMethod::kPhotons)
// or from shadow rays to the lights (kRays, render/direct_light.h); the indirect part always
// from the photons reflected at least once.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "accel/room_accel_loader.h"
#include "engine/status.h"
#include "render/irradiance.h"
#include "schema/building_db.h"
#include "schema/vec.h"

namespace cellar {

struct ProbePoint {
  Vec3d position;  // world coordinates, metres
  Vec3f normal;    // unit, pointing to the side the light arrives from
};

enum class DirectMethod : uint8_t {
  kPhotons,  // the bounce-0 photons of the estimate
  kRays,     // shadow rays to the lights (exact for point lights, n x n samples for rect lights)
};

const char* DirectMethodName(DirectMethod m);  // "photons", "rays"
// InvalidArgument "--direct takes photons or rays, not 'x'" otherwise.
Status ParseDirectMethod(const std::string& name, DirectMethod* m);

struct ProbeOptions {
  IrradianceOptions irradiance;
  DirectMethod direct = DirectMethod::kPhotons;
  AccelKind accel = AccelKind::kEmbree;  // the shadow rays' structure (kRays only)
  // Probe an unfinished trace, or a room without maps (a preview); see RenderOptions::preview.
  bool preview = false;
  uint32_t rect_light_samples = 16;  // n: n x n points per rectangular light (kRays only)
  // A point may lie this far (metres) outside the bounding box of the room's vertices: a point
  // on a wall, given to a millimetre, is still in its room.
  double bounds_slack = 1e-3;
};

struct ProbeResult {
  ProbePoint point;
  Vec3f local;               // the point in the room's frame
  Irradiance photons;        // the photon-map estimate (direct, indirect, counts, radius)
  Vec3f direct;              // W/m^2: photons.direct, or the shadow rays' value with kRays
  Vec3f indirect;            // W/m^2: photons.indirect
  Vec3f total;               // direct + indirect
  uint64_t shadow_rays = 0;  // kRays: ray segments cast for this point
};

// Probes `points` in room `room`; results[i] belongs to points[i].
// Errors (nothing is written):
//   InvalidArgument for unusable options (CheckIrradianceOptions) or a point outside the room's
//     bounds (its number, coordinates and the bounds in the message);
//   NotFound "room N does not exist (the building has M rooms)";
//   NotFound "room N has no photon map: run `cellar trace DB` and `cellar maps DB` first" when the
//     building has no map at all (a room without impacts has none and probes as zero);
//   storage errors, and for kRays the rooms' loading errors (a stale grid with kGrid).
Status ProbeRoom(BuildingDb& db, uint32_t room, const std::vector<ProbePoint>& points,
                 const ProbeOptions& options, std::vector<ProbeResult>* results);

}  // namespace cellar
