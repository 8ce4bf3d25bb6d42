// The out-of-core renderer (Fradin et al. 2005, Section 6): camera rays traced room by room.
//
// RenderImage keeps at most one room in memory. It picks the room with the most rays waiting
// (the camera's room starts with every camera sample, generated on the fly rather than stored),
// loads it (geometry, Embree BVH, its photon map viewed in place, its light list) and traces its
// waiting rays on several threads. A camera ray that reaches a portal stops there and is queued,
// as a QueuedRay in the `rays` table, for the room behind the portal; so is a shadow ray that
// reaches a portal before its light. A room visit is a sequence of batches, each one read
// transaction (trace) followed by one write transaction (delete the consumed ray blocks, append
// the rays queued for neighbours), so a room with very many waiting rays is processed in bounded
// memory.
//
// Shading at a diffuse hit: emitted radiance; direct light by shadow rays to the lights that can
// reach the room (its own lights and those of ReadLightVisibility; one area sample per ray to a
// rect light): one per light, or shadow_rays_per_hit drawn by estimated contribution
// (render/light_sampler.h);
// indirect light from the room's photon map with Jensen's constant-kernel estimate over photons
// reflected at least once (bounce-0 photons are direct light, already counted by the shadow
// rays), made only when the map holds such photons; caustics from the room's caustic map, when it
// has one, with their own k and radius (its photons are not in the global map, so nothing is
// counted twice). Mirrors reflect the ray in place; portals hand it to the neighbour, where it
// continues (a camera ray, or a shadow ray the rest of its way to the light) from the entry point
// of accel/portal_entry.h, inside the room and 0.1 mm past the portal, so that nothing beyond the
// portal is skipped. Mirrors and portals count towards RenderOptions::max_depth.
//
// Determinism: every random number is a counter-based hash. The pixel jitter hashes (seed, pixel,
// sample); a rect light's sample point hashes (seed, pixel, the bits of the arriving ray's
// direction, light id). The direction is a pure function of (seed, pixel, sample, mirror
// bounces), and a portal crossing copies it unchanged, so a path draws the same numbers whether
// or not it crossed a portal (QueuedRay carries no sample number to hash instead). Pixel sums are
// accumulated in 64-bit fixed point, whose addition is associative. The image is therefore
// bit-for-bit the same for any thread count, batch size or room order.
//
// Thread safety: one RenderImage per database at a time (it owns the `rays` table while it runs).
// It must not run beside a tracer on the same database.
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

struct CameraSpec {
  uint32_t room = 0;  // the room the eye is in
  Vec3d eye, target;  // world coordinates
  Vec3f up{0, 0, 1};
  float vertical_fov_degrees = 60;  // perspective only
  // > 0: an orthographic camera whose image is this many metres high (render/camera.h); every
  // ray starts on the image plane through the eye and must start inside the camera's room.
  float ortho_height = 0;
};

inline constexpr uint32_t kMaxFinalGatherRays = 4096;

struct RenderOptions {
  CameraSpec camera;
  int width = 640, height = 480;
  int spp = 4;               // jittered samples per pixel
  int threads = 0;           // 0: every core
  uint32_t k_nearest = 100;  // photons per radiance estimate
  float max_radius = 0.3f;   // metres
  // The caustic map's estimate (rooms that have one), a sample-point estimate
  // (render/portal_gather.h): each caustic photon spreads its power over a disc reaching its
  // caustic_k_nearest-th nearest caustic neighbour, at most caustic_max_radius wide, so a dense
  // caustic stays sharp and an isolated photon is a faint, soft spot whose power still adds up.
  uint32_t caustic_k_nearest = kDefaultCausticNeighbours;
  float caustic_max_radius = kDefaultCausticMaxRadius;  // metres
  bool direct = true;               // emission seen by the camera and shadow rays to the lights
  bool indirect = true;             // photon-map estimate
  // Shadow rays per diffuse hit, to lights drawn in proportion to their estimated contribution
  // (render/light_sampler.h); 0, or a room with no more lights: one ray to every light.
  uint32_t shadow_rays_per_hit = 4;
  // Estimates near a portal also gather the photons of the room behind it that the portal lets
  // the point see (render/portal_gather.h): no seam at a doorway. False: the room's own only.
  bool through_portals = true;
  // Final gathering (Jensen's two-pass method): 0 shades a diffuse hit's indirect light by the
  // photon-map estimate there (fast, blotchy); N > 0 casts N cosine-distributed gather rays from
  // the hit instead (stratified), each shaded where it lands by the photon maps' reflected
  // radiance (albedo / pi times the estimate of every photon there, caustic map included).
  // Gather rays follow mirrors and cross portals through the ray queue like camera rays.
  // Caustics seen directly stay the caustic map's estimate at the hit; direct light stays the
  // shadow rays.
  uint32_t final_gather_rays = 0;
  // Where a gather ray lands, the irradiance of the nearest photon (same-facing, within
  // max_radius), computed once per room visit at every photon of the room's global map with the
  // full estimate (Christensen's precomputed irradiance), instead of a k-photon estimate per
  // gather ray; a hit with no photon near falls back to the estimate. docs/accuracy.md measures
  // both.
  bool precomputed_irradiance = true;
  uint32_t max_depth = 8;  // mirror bounces + portal crossings per camera path
  uint64_t seed = 1;
  bool progress = false;  // one line per room visit on stderr
  // Render from an unfinished trace, or a room without maps (a preview). Without it, an
  // unfinished trace and a room whose impacts have no photon map are refused (NotReady); maps
  // that do not hold exactly their room's impacts are refused either way.
  bool preview = false;
  // Rays traced per batch (one read + one write transaction). Each camera ray can queue one ray
  // per shadow ray of its hit plus itself, so a batch takes max(rays_per_batch / (shadow rays per
  // hit + 1), one block) rays and memory stays near rays_per_batch * 64 bytes whatever the room.
  uint32_t rays_per_batch = 1u << 18;
  AccelKind accel = AccelKind::kEmbree;  // grid: the stored grids (`cellar reindex`)
  // Loaded rooms kept between visits (accel/room_cache.h); 0 reloads every visit (the paper).
  uint64_t cache_bytes = 0;
};

// Linear radiance (W / m^2 / sr), RGB, row-major, top row first.
struct Image {
  int width = 0, height = 0;
  std::vector<float> rgb;  // 3 * width * height
};

struct RenderSummary {
  uint64_t room_visits = 0;           // room visits (a visit may take several batches)
  uint64_t room_loads = 0;            // visits that read the room from disk (not the cache)
  uint64_t rooms_touched = 0;         // distinct rooms loaded
  // Distinct rooms a camera ray segment was cast in (the camera's, and those seen through
  // portals and mirrors): what the image shows, where rooms_touched adds the rooms only shadow
  // and gather rays reached.
  uint64_t rooms_seen = 0;
  // Distinct lights (building-wide ids) that at least one hit cast a shadow ray to.
  uint64_t lights_sampled = 0;
  uint64_t camera_rays = 0;           // camera ray segments cast (primary, mirror, after portal)
  uint64_t shadow_rays = 0;           // shadow ray segments cast (one per room crossed)
  uint64_t rays_through_portals = 0;  // rays queued for a neighbour (camera and shadow)
  uint64_t batches = 0;               // write transactions
  // Density estimates made: in global maps (skipped in rooms whose map holds no reflected photon,
  // e.g. every room of a building whose albedos are all zero) and in caustic maps.
  uint64_t indirect_gathers = 0;
  uint64_t caustic_gathers = 0;
  uint64_t gather_rays = 0;  // final-gather ray segments cast
  // Queries of a neighbour room's map made by estimates near a portal (through_portals).
  uint64_t neighbour_queries = 0;
  double seconds = 0;
};

// Copies the view named `view_name` from the database's meta (schema ReadView).
// NotFound: "no view named 'NAME'".
Status CameraFromView(BuildingDb& db, const std::string& view_name, CameraSpec* camera);

// Renders options.camera into *image (resized to width x height). Clears the `rays` table first
// (left over by a render killed half-way) and leaves it empty on success.
// Errors: NotFound "room N does not exist" for a bad camera room; InvalidArgument when the eye is
// outside that room's bounds or the options are unusable; storage errors from the database.
// REQUIRES: the database is writable and this process holds no transaction on it.
Status RenderImage(BuildingDb& db, const RenderOptions& options, Image* image,
                   RenderSummary* summary);

// The memory RenderImage allocates and fills for `options` in a building whose largest room has
// `largest_room_triangles`, in bytes: an estimate for the caller to compare with what the process
// can still have before it starts (ReadMemoryHeadroom, engine/process_memory.h). It counts the
// per-pixel sums and the image, which are held together at the end, a batch's rays, the threads'
// photon scratch, and a loaded room with its acceleration structure plus the cache's budget; not
// the address space Embree reserves and leaves untouched, nor the thread stacks.
uint64_t RenderMemoryBytes(const RenderOptions& options, uint64_t largest_room_triangles);

}  // namespace cellar
