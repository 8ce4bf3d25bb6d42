// Irradiance at points of one room, on its surfaces or anywhere inside it (work planes, free
// space), from a traced building's photon maps: the library side of `cellar probe` (the command
// parses the points, cli/probe_args.h, and prints). A point on a surface takes the density
// estimate (through portals: render/portal_gather.h); any other point gathers the hemisphere
// (IndirectMethod below) with the direct part by shadow rays.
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

// Where the indirect part comes from.
enum class IndirectMethod : uint8_t {
  // The density estimate where the point lies on a surface (one within kOnSurface behind it,
  // along -normal); hemisphere gathering elsewhere (work planes, free space).
  kAuto,
  kPhotons,  // the density estimate (a point off every surface finds no photon: 0)
  // Hemisphere gathering: `gather_rays` cosine-distributed rays from the point; at each ray's
  // first diffuse hit the photon maps' reflected radiance (albedo / pi times the irradiance
  // estimate there, all bounces, caustic map included, through portals), mirrors followed; rays
  // that reach a portal continue in the room behind it, room by room (one room loaded at a
  // time, the rays waiting for the others queued in memory). E = pi / N * sum of radiances.
  // The direct part is then always by shadow rays.
  kGather,
};
const char* IndirectMethodName(IndirectMethod m);  // "auto", "photons", "gather"
// InvalidArgument "--indirect takes auto, photons or gather, not 'x'" otherwise.
Status ParseIndirectMethod(const std::string& name, IndirectMethod* m);

// A point is on a surface when a surface lies within this distance behind it (metres).
inline constexpr float kOnSurface = 2e-3f;
inline constexpr uint32_t kMaxGatherRays = 1u << 20;

struct ProbeOptions {
  IrradianceOptions irradiance;
  DirectMethod direct = DirectMethod::kPhotons;
  IndirectMethod indirect = IndirectMethod::kAuto;
  uint32_t gather_rays = 256;            // per point (kGather), in [1, kMaxGatherRays]
  uint32_t max_depth = 8;                // portal crossings + mirror bounces of a gather ray
  uint64_t seed = 1;                     // the gather rays' directions
  AccelKind accel = AccelKind::kEmbree;  // the shadow rays' structure (kRays only)
  // Probe an unfinished trace, or a room without maps (a preview); see RenderOptions::preview.
  bool preview = false;
  // Density estimates near a portal also gather the photons of the room behind it that the
  // portal lets the point see (render/portal_gather.h); false: the room's own photons only.
  bool through_portals = true;
  uint32_t rect_light_samples = 16;  // n: n x n points per rectangular light (kRays only)
  // The caustic map's estimate, the renderer's (RenderOptions::caustic_k_nearest and
  // caustic_max_radius, render/portal_gather.h's CausticIrradiance over the room's own caustic
  // map), for the density estimate and at the gather rays' hits alike, so that the probe and the
  // renderer agree on caustics. caustic_k_nearest in [1, kMaxIrradianceK].
  uint32_t caustic_k_nearest = kDefaultCausticNeighbours;
  float caustic_max_radius = kDefaultCausticMaxRadius;  // metres, positive
  // A point outside the room's bounds, or inside a solid (furniture: a point off every surface
  // from which rays cross the room's surfaces an even number of times), is marked in its
  // result (ProbeResult::problem, zeros) instead of failing the probe: for grids of points.
  bool mark_bad_points = false;
  // A point may lie this far (metres) outside the bounding box of the room's vertices: a point
  // on a wall, given to a millimetre, is still in its room.
  double bounds_slack = 1e-3;
};

enum class PointProblem : uint8_t { kNone, kOutsideRoom, kInsideSolid };
const char* PointProblemName(PointProblem p);  // "", "outside the room", "inside a solid"

struct ProbeResult {
  ProbePoint point;
  Vec3f local;               // the point in the room's frame
  Irradiance photons;        // the photon-map estimate (direct, indirect, counts, radius)
  Vec3f direct;              // W/m^2: photons.direct, or the shadow rays' value with kRays
  Vec3f indirect;            // W/m^2: photons.indirect
  // W/m^2: the caustic map's part of `indirect` (photons.indirect includes it), for a point
  // with the density estimate; zero for a gathered point (its rays' radiance includes it).
  Vec3f caustic;
  Vec3f total;               // direct + indirect
  uint64_t shadow_rays = 0;  // kRays: ray segments cast for this point
  PointProblem problem = PointProblem::kNone;  // with mark_bad_points (else an error)
  bool gathered = false;         // indirect from hemisphere gathering (direct then by rays)
  uint64_t gather_segments = 0;  // gather ray segments cast for this point (one per room)
  // The gathered indirect part's standard error, from the spread of its rays' values (each
  // ray: pi times the radiance it met), in W/m^2 of the luminance weighting
  // (Dot(kLuminousWeights, indirect): the channel itself for grey light). Stratification makes
  // it an upper bound of the true error. 683 times it is lux.
  float gather_std_error = 0;
};

// Probes `points` in room `room`; results[i] belongs to points[i].
// Errors (nothing is written):
//   InvalidArgument for unusable options (CheckIrradianceOptions, gather_rays out of range), and
//     without mark_bad_points for a point outside the room's bounds (its number, coordinates and
//     the bounds in the message) or inside a solid (its number and coordinates);
//   NotFound "room N does not exist (the building has M rooms)";
//   NotFound "room N has no photon map: run `cellar trace DB` and `cellar maps DB` first" when the
//     building has no map at all (a room without impacts has none and probes as zero);
//   storage errors, and for kRays the rooms' loading errors (a stale grid with kGrid).
Status ProbeRoom(BuildingDb& db, uint32_t room, const std::vector<ProbePoint>& points,
                 const ProbeOptions& options, std::vector<ProbeResult>* results);

}  // namespace cellar
