// Photon maps: Jensen's left-balanced kd-tree over one room's photon impacts.
//
// The tree is stored implicitly in heap order (node i has children 2i+1 and 2i+2) in an array of
// PhotonNode (16 bytes, positions quantized in the map's PhotonFrame, schema/photon_packing.h),
// each node's split axis in its kd bits, so a map record is read in place from the memory map
// (PhotonMapView) and queried without any copy or pointer fix-up. A left-balanced tree is a
// complete binary tree: nodes 0..count-1 all exist, a node is a leaf (kd_axis() == kKdLeaf)
// exactly when 2i+1 >= count, and for an inner node on axis a every photon of its left subtree
// has q(a) <= its own and every photon of its right subtree >= its own; the decoded coordinate
// (NodeCoord) is non-decreasing in q, so the same holds of the decoded positions.
//
// Thread safety: a PhotonMap is immutable; queries may run on any number of threads at once.
// BuildLeftBalancedKdTree is reentrant.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "schema/building_db.h"
#include "schema/photon_map_record.h"
#include "schema/photon_packing.h"
#include "schema/vec.h"

namespace cellar {

enum class KdTreeBuild : uint8_t {
  kSerial,    // on the calling thread only
  kParallel,  // large subtrees are built as TBB tasks in the caller's task arena
};

// Memory kept from one map's build to the next by a caller that builds many: the build's working
// memory (BuildLeftBalancedKdTree's scratch), a room's photons and its tree. Fresh memory costs a
// page fault per 4 KiB on first touch, which on a virtual machine can take longer than the build
// itself; this memory is mapped with a transparent-huge-page hint and reused. Move-only.
class HugePageBuffer {
 public:
  HugePageBuffer() = default;
  ~HugePageBuffer();
  HugePageBuffer(HugePageBuffer&& other) noexcept;
  HugePageBuffer& operator=(HugePageBuffer&& other) noexcept;
  HugePageBuffer(const HugePageBuffer&) = delete;
  HugePageBuffer& operator=(const HugePageBuffer&) = delete;

  void* data() const { return data_; }
  size_t bytes() const { return bytes_; }
  // Returns at least `bytes` of memory, 64-byte aligned, valid until the next call or the
  // destructor; its content is unspecified. Aborts when the system has no memory left.
  void* Reserve(size_t bytes);

 private:
  void* data_ = nullptr;
  size_t bytes_ = 0;
};

// Builds the left-balanced kd-tree (heap order) of photons[0..n) into tree[0..n): each photon is
// quantized (EncodeNode) in the frame over the photons' exact bounds, which goes into *header
// with the count (flags 0). Each node splits along the axis of largest extent (in metres) of its
// subset's quantized bounds (ties: the lower axis) at the photon whose rank makes the left subtree
// exactly as large as a left-balanced tree's. The result depends only on the multiset of photons,
// not on their input order, the scratch or `mode`: ranks are taken in one total order per axis a
// (q(a), q((a+1)%3), q((a+2)%3), then memcmp of the node's 16 bytes with the kd bits cleared), so
// no canonical pre-sort is needed and equal photons give equal bytes.
// REQUIRES: n < 2^32; finite positions (the map builder refuses others). *scratch (when given,
// see HugePageBuffer; otherwise memory of the call's own) takes kKdBuildBytesPerPhoton per photon.
inline constexpr size_t kKdBuildBytesPerPhoton = 37;
void BuildLeftBalancedKdTree(const PhotonImpact* photons, size_t n, PhotonNode* tree,
                             PhotonMapHeader* header, KdTreeBuild mode, HugePageBuffer* scratch);

// The same tree, with the photons' memory reused for their encoded nodes: photons[0..n) is
// garbage afterwards, and *scratch takes kKdBuildBytesPerPhotonOverInput per photon. For a caller
// whose photons are a copy of its own (the map builder's room buffer).
inline constexpr size_t kKdBuildBytesPerPhotonOverInput = 21;
void BuildLeftBalancedKdTreeOverInput(PhotonImpact* photons, size_t n, PhotonNode* tree,
                                      PhotonMapHeader* header, KdTreeBuild mode,
                                      HugePageBuffer* scratch);

// The same, into *tree (resized to photons.size()).
void BuildLeftBalancedKdTree(const std::vector<PhotonImpact>& photons,
                             std::vector<PhotonNode>* tree, PhotonMapHeader* header,
                             KdTreeBuild mode = KdTreeBuild::kSerial,
                             HugePageBuffer* scratch = nullptr);

// The exact bounds of photons seen one at a time, and the frame BuildLeftBalancedKdTree gives
// them: FrameOverBounds over the smallest and largest coordinate per axis in the order of the
// floats' bits (-0 before +0), so the frame depends on the multiset of photons alone. For a
// caller that streams photons from their blocks (the in-place map build).
class PhotonBounds {
 public:
  void Add(const PhotonImpact& p) {
    for (int a = 0; a < 3; ++a) {
      const uint32_t o = OrderedBits(p.position[a]);
      lo_[a] = o < lo_[a] ? o : lo_[a];
      hi_[a] = o > hi_[a] ? o : hi_[a];
    }
  }
  void Merge(const PhotonBounds& other) {
    for (int a = 0; a < 3; ++a) {
      lo_[a] = other.lo_[a] < lo_[a] ? other.lo_[a] : lo_[a];
      hi_[a] = other.hi_[a] > hi_[a] ? other.hi_[a] : hi_[a];
    }
  }
  // REQUIRES: at least one photon was added.
  PhotonFrame Frame() const;

  // Maps float bits to an unsigned integer with the same order as the float (-0 before +0).
  static uint32_t OrderedBits(float f) {
    uint32_t u;
    __builtin_memcpy(&u, &f, sizeof u);
    return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
  }

 private:
  uint32_t lo_[3] = {UINT32_MAX, UINT32_MAX, UINT32_MAX};
  uint32_t hi_[3] = {0, 0, 0};
};

// The tree of BuildLeftBalancedKdTree built in place, without memory of its own but a bitmap of
// n bits: nodes[0..n) are the photons, encoded by NodeEncoder in `frame` (the frame PhotonBounds
// gives over them) with their kd bits 0, in any order; afterwards they are the tree, byte for
// byte the one BuildLeftBalancedKdTree makes of the same photons. The selections run on the
// 16-byte nodes themselves and leave each subtree contiguous, its split node between its left
// and right subtrees (in-order); one pass of cycles then moves every node to its heap place,
// computed from its in-order place in constant time. For the map builder, which encodes a room's
// photons straight into the space reserved for its map record: what the build touches is that
// record (page cache with MDB_WRITEMAP), not allocated memory.
// REQUIRES: 4-byte aligned nodes.
void BuildLeftBalancedKdTreeInPlace(PhotonNode* nodes, size_t n, const PhotonFrame& frame,
                                    KdTreeBuild mode);

// What a density estimate asks for.
struct PhotonQuery {
  Vec3f position;            // room-local
  Vec3f normal{0, 0, 1};     // unit surface normal at `position`
  float max_radius = 0.25f;  // metres
  uint32_t k = 64;           // at most this many photons
  uint8_t min_bounce = 0;    // only photons with bounce >= this (1: indirect light only)
  // Photons whose surface normal makes a cosine below this with `normal` are rejected: they lie
  // on a surface facing another way (the other side of a thin wall, a table's underside).
  // A value <= -1 disables the test.
  float min_normal_cos = 0.5f;
};

struct FoundPhoton {
  uint32_t index;   // node index in the map
  float distance2;  // squared distance to the query position
};

class PhotonMap {
 public:
  PhotonMap() = default;
  // `nodes` must stay valid while the PhotonMap is used (for example a PhotonMapView's nodes,
  // valid while their read transaction lives).
  PhotonMap(const PhotonNode* nodes, size_t count, const PhotonFrame& frame)
      : nodes_(nodes), count_(count), frame_(frame) {}
  explicit PhotonMap(const PhotonMapView& view)
      : PhotonMap(view.nodes.data(), view.nodes.size(), view.header.frame) {}

  // Finds the (at most q.k) nearest accepted photons within q.max_radius. Writes them to
  // found[0..n) in no particular order and returns n; *radius2 receives the squared distance of
  // the farthest one (q.max_radius^2 when fewer than k were found).
  //
  // A photon p is accepted when all of these hold:
  //   p.bounce() >= q.min_bounce;
  //   d2 <= q.max_radius^2, with d2 = dx*dx + dy*dy + dz*dz in float,
  //     d = NodePosition(frame(), p) - q.position;
  //   q.min_normal_cos <= -1, or Dot(DecodeNodeNormal(p), q.normal) >= q.min_normal_cos,
  //   or, for a photon stored without a normal (!NodeHasNormal(p), the jensen20 layout), the
  //   direction test: Dot(DecodeDirection(p.theta, p.phi), q.normal) < 0 (it arrived on the
  //   query's side).
  // The result is exactly the k accepted photons that come first in the order (d2, index), so it
  // is unique even among photons at equal distances, and equals what a brute-force scan returns.
  // REQUIRES: found has room for q.k entries. No allocation.
  size_t FindNearest(const PhotonQuery& q, FoundPhoton* found, float* radius2) const;

  const PhotonNode* nodes() const { return nodes_; }
  size_t size() const { return count_; }
  const PhotonFrame& frame() const { return frame_; }
  // Node i's decoded position.
  Vec3f Position(size_t i) const { return NodePosition(frame_, nodes_[i]); }

 private:
  const PhotonNode* nodes_ = nullptr;
  size_t count_ = 0;
  PhotonFrame frame_;
};

}  // namespace cellar
