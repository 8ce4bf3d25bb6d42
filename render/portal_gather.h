// Density estimates that see through portals: the photons of the rooms behind a room's portals
// that lie within the search radius and are visible through a portal join the room's own (the
// fix Fradin et al. 2005 propose in their section 8 for the seam at a doorway, where a room's
// photon search only sees its own photons and the disc of a point at the threshold is half
// empty).
//
// A PortalNeighbour is a room joined to the shaded room by one or more portals, with its maps
// read in place and the offset from the shaded room's frame to its own (frames differ by a
// translation only: room-local vertices about a double origin). PortalGather::Find returns the
// k nearest accepted photons (PhotonQuery's acceptance: bounce, radius, normal) of the room's map
// and of the neighbours' maps together, a neighbour's photon counted only when the segment from
// the query point to it, both lifted kPortalLift along the query normal, passes through one of
// the portal triangles joining the two rooms. The lift makes a photon on the floor beyond a
// door visible from the floor before it (the unlifted segment runs along the portal's lower
// edge), and a photon on the ceiling beyond the wall above a door invisible.
//
// Cost. Far from every portal (farther than the search radius from each neighbour's portal
// bounds): one box distance test per neighbour, then the room's own FindNearest, unchanged. Near
// a portal: one more FindNearest per neighbour whose portals lie within the radius found in the
// room itself (a disc that is already full of the room's own photons searches no farther), and
// one segment-triangle test per photon found there per portal triangle (two for a door), then a
// partial sort of at most (1 + neighbours) k photons. The neighbours' maps are PhotonMapViews
// of the same read transaction, read in place: reading one is an LMDB lookup, its kd-tree's
// pages are touched only by the queries that descend into them. The neighbours of a room are
// the rooms its portals lead to (one hop; a room seen through two portals within one search
// radius is not gathered), at most one entry per room however many portals lead to it.
//
// Exactness. The result is exactly the k nearest of the union whenever no neighbour query came
// back full of photons that then failed the visibility test. When one did, photons of that
// neighbour beyond its k-th are unknown: the gather stops at that distance, returns fewer than
// k photons and the disc of that radius (the Poisson case of render/irradiance.h: still an
// unbiased estimate of a uniform density).
//
// Thread safety: a PortalGather holds scratch: one per thread. PortalNeighbours are shared
// read-only.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <vector>

#include "render/irradiance.h"
#include "render/photon_map.h"
#include "schema/building_db.h"
#include "schema/vec.h"

namespace cellar {

// Metres along the query normal both ends of a visibility segment are lifted by.
inline constexpr float kPortalLift = 0.01f;

struct PortalNeighbour {
  uint32_t room = 0;
  Vec3f offset;                  // the neighbour's frame = the shaded room's frame + offset
  Bounds3f bounds;               // of the portal triangles, the shaded room's frame
  std::vector<Vec3f> triangles;  // 3 corners per portal triangle, the shaded room's frame
  PhotonMap map;                 // its global map, read in place (empty: none)
  PhotonMap caustics;            // its caustic map (empty: none)
};

// The rooms behind `room`'s portals, without maps (ViewNeighbourMaps sets them). A neighbour's
// origin is read from its room record once and kept in *origins (shared between calls: the
// renderer keeps one for the whole render). Errors: storage errors, a neighbour that does not
// exist.
Status ReadPortalNeighbours(const Transaction& txn, const BuildingTables& t, const Room& room,
                            std::map<uint32_t, Vec3d>* origins, ValidatedRooms* validated,
                            std::vector<PortalNeighbour>* neighbours);

// Views every neighbour's global and caustic maps in `txn` (NotFound: an empty map). What the
// views rest on (PhotonMapMemory: a chunked map's alias, a misaligned record's copy) goes into
// *fallbacks, which must outlive the use of the maps, as the views must not outlive `txn`.
Status ViewNeighbourMaps(const Transaction& txn, const BuildingTables& t,
                         std::vector<PortalNeighbour>* neighbours,
                         std::deque<PhotonMapMemory>* fallbacks);
// Clears every neighbour's map views (before their transaction closes).
void ForgetNeighbourMaps(std::vector<PortalNeighbour>* neighbours);

// Whether the segment from a to b crosses the triangle (v0, v1, v2) (Moller-Trumbore, both end
// points included).
bool SegmentCrossesTriangle(Vec3f a, Vec3f b, Vec3f v0, Vec3f v1, Vec3f v2);

struct GatheredPhoton {
  const PhotonNode* photon;
  float distance2;
};

class PortalGather {
 public:
  // Scratch for queries of up to `k` photons and `max_neighbours` neighbours near one point
  // (more neighbours within the radius are skipped: counted in skipped_neighbours()).
  explicit PortalGather(uint32_t k = 0, uint32_t max_neighbours = 8) { Reserve(k, max_neighbours); }
  void Reserve(uint32_t k, uint32_t max_neighbours = 8);

  // Which map of each neighbour to search.
  enum class Maps : uint8_t { kGlobal, kCaustic };

  // The k nearest photons (see the header comment) into found()[0..n); *radius2 as
  // PhotonMap::FindNearest's (the squared disc radius the estimate divides by). q.position and
  // q.normal in the room's frame. REQUIRES: q.k within the reserved k. No allocation.
  size_t Find(const PhotonMap& own, const std::vector<PortalNeighbour>& neighbours, Maps maps,
              const PhotonQuery& q, float* radius2);

  const GatheredPhoton* found() const { return merged_.data(); }
  uint64_t neighbour_queries() const { return neighbour_queries_; }
  uint64_t neighbour_photons() const { return neighbour_photons_; }  // visible ones gathered
  uint64_t skipped_neighbours() const { return skipped_neighbours_; }

 private:
  uint32_t max_neighbours_ = 0;
  std::vector<FoundPhoton> own_, other_;
  std::vector<GatheredPhoton> merged_;
  uint64_t neighbour_queries_ = 0, neighbour_photons_ = 0, skipped_neighbours_ = 0;
};

// IrradianceEstimator::Estimate's estimate (kernel, direct and indirect parts) over the photons
// PortalGather::Find returns. REQUIRES: gather reserved for options.k.
Irradiance EstimateThroughPortals(PortalGather* gather, const IrradianceOptions& options,
                                  const PhotonMap& own,
                                  const std::vector<PortalNeighbour>& neighbours,
                                  PortalGather::Maps maps, Vec3f position, Vec3f normal);

// --- Caustics: a sample-point estimate ----------------------------------------------------------
//
// A caustic map is dense in a caustic and sparse elsewhere, and the renderer's k-nearest estimate
// over a small disc turns each isolated caustic photon into a bright disc of hard edge. Instead,
// each caustic photon i spreads its power over a disc of its own, of radius h_i = the distance to
// its m-th nearest same-facing caustic photon, at most max_h (sharp where the caustic is dense,
// wide and dim where a photon is alone), with the Epanechnikov kernel 2 (1 - d^2/h^2) / (pi h^2),
// which falls to 0 at the edge: E(x) = sum of P_i K_{h_i}(x - x_i). Each photon's kernel
// integrates to 1 over its plane, so the caustic power adds up exactly on any flat surface that
// holds the photons' discs, whatever the bandwidths (a k-nearest estimate only on average). The
// room's own caustic photons only (a caustic is rarely at a doorway). Cost: one k = m + 1 search
// per caustic photon once per room visit, then one search of at most `cap` photons within max_h
// per estimate; in a dense caustic a photon beyond the cap nearest that still reaches x (a wide
// disc among narrow ones) is missed.

// The caustic photons an estimate weighs at most, for bandwidths of the m-th neighbour.
inline uint32_t CausticCap(uint32_t m) { return 4 * m; }

// h_i for photon i of `caustics` (see above). REQUIRES: scratch holds m + 1 entries.
float CausticBandwidth(const PhotonMap& caustics, size_t i, uint32_t m, float max_h,
                       FoundPhoton* scratch);

// E(x) at x with unit normal n (photons facing within 60 degrees), h[i] each photon's bandwidth,
// among the `cap` nearest within max_h. REQUIRES: scratch holds cap entries. No allocation.
Vec3f CausticIrradiance(const PhotonMap& caustics, const float* h, float max_h, uint32_t cap,
                        Vec3f x, Vec3f n, FoundPhoton* scratch);

}  // namespace cellar
