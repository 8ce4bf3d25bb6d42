// Photon maps: Jensen's left-balanced kd-tree over one room's photon impacts.
//
// The tree is stored implicitly in heap order (node i has children 2i+1 and 2i+2) in an array of
// PhotonImpact, each node's split axis in PhotonImpact::kd_axis, so a map record is read in place
// from the memory map (PhotonMapView) and queried without any copy or pointer fix-up.
//
// Thread safety: a PhotonMap is immutable; queries may run on any number of threads at once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "schema/records.h"
#include "schema/vec.h"

namespace cellar {

// Reorders *photons into a left-balanced kd-tree (heap order) and sets every kd_axis; fills
// *header (count, bounds). The result depends only on the multiset of photons, not on their
// input order: photons are first put in a canonical order.
void BuildLeftBalancedKdTree(std::vector<PhotonImpact>* photons, PhotonMapHeader* header);

// What a density estimate asks for.
struct PhotonQuery {
  Vec3f position;           // room-local
  Vec3f normal{0, 0, 1};    // unit surface normal at `position`
  float max_radius = 0.25f;  // metres
  uint32_t k = 64;           // at most this many photons
  uint8_t min_bounce = 0;    // only photons with bounce >= this (1: indirect light only)
  // Photons whose surface normal makes a cosine below this with `normal` are rejected: they lie
  // on a surface facing another way (the other side of a thin wall, a table's underside).
  float min_normal_cos = 0.5f;
};

struct FoundPhoton {
  uint32_t index;    // node index in the map
  float distance2;   // squared distance to the query position
};

class PhotonMap {
 public:
  PhotonMap() = default;
  // `nodes` must stay valid while the PhotonMap is used (for example a PhotonMapView's nodes,
  // valid while their read transaction lives).
  PhotonMap(const PhotonImpact* nodes, size_t count) : nodes_(nodes), count_(count) {}

  // Finds the (at most q.k) nearest accepted photons within q.max_radius. Writes them to
  // found[0..n) in no particular order and returns n; *radius2 receives the squared distance of
  // the farthest one (q.max_radius^2 when fewer than k were found).
  // REQUIRES: found has room for q.k entries. No allocation.
  size_t FindNearest(const PhotonQuery& q, FoundPhoton* found, float* radius2) const;

  const PhotonImpact* nodes() const { return nodes_; }
  size_t size() const { return count_; }

 private:
  const PhotonImpact* nodes_ = nullptr;
  size_t count_ = 0;
};

}  // namespace cellar
