#include "render/photon_map.h"

#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <bit>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#if defined(__SSE4_1__)
#include <smmintrin.h>
#endif

namespace cellar {
namespace {

// The build works on 16-byte keys instead of 24-byte photons: the position as order-preserving
// unsigned integers (so any float, NaN included, has a place in one total order) and the photon's
// index in the source array, which breaks ties by its bytes.
struct KdKey {
  uint32_t coord[3];
  uint32_t index;
};
static_assert(sizeof(KdKey) == 16);

// Maps float bits to an unsigned integer with the same order as the float (-0 before +0).
inline uint32_t OrderedBits(float f) {
  const uint32_t u = std::bit_cast<uint32_t>(f);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}
inline float FromOrderedBits(uint32_t o) {
  return std::bit_cast<float>((o & 0x80000000u) ? (o & 0x7fffffffu) : ~o);
}

struct KeyBounds {
  uint32_t lo[3], hi[3];
};

KeyBounds BoundsOf(const KdKey* keys, size_t n) {
  KeyBounds b;
#if defined(__SSE4_1__)
  __m128i lo = _mm_set1_epi32(-1), hi = _mm_setzero_si128();
  for (size_t i = 0; i < n; ++i) {
    const __m128i k = _mm_loadu_si128(reinterpret_cast<const __m128i*>(keys + i));
    lo = _mm_min_epu32(lo, k);
    hi = _mm_max_epu32(hi, k);
  }
  alignas(16) uint32_t l[4], h[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(l), lo);
  _mm_store_si128(reinterpret_cast<__m128i*>(h), hi);
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = l[a];
    b.hi[a] = h[a];
  }
#else
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = UINT32_MAX;
    b.hi[a] = 0;
  }
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = std::min(b.lo[a], keys[i].coord[a]);
      b.hi[a] = std::max(b.hi[a], keys[i].coord[a]);
    }
  }
#endif
  return b;
}

// The axis of largest extent; ties go to the lower axis.
int LargestAxis(const KeyBounds& b) {
  int axis = 0;
  double best = -1;
  for (int a = 0; a < 3; ++a) {
    const double extent = double(FromOrderedBits(b.hi[a])) - double(FromOrderedBits(b.lo[a]));
    if (extent > best) {
      best = extent;
      axis = a;
    }
  }
  return axis;
}

// Size of the left subtree of a left-balanced (complete) binary tree of n >= 2 nodes: the levels
// above the last are full, and the last level fills from the left.
size_t LeftSubtreeSize(size_t n) {
  const int full_levels = std::bit_width(n + 1) - 1;   // 2^d - 1 <= n < 2^(d+1) - 1
  const size_t half = size_t(1) << (full_levels - 1);  // last-level slots under the left child
  const size_t last_level = n - ((size_t(1) << full_levels) - 1);
  return (half - 1) + std::min(last_level, half);
}

// The total order of the build along axis A: coordinate A, then the other two, then the bytes of
// the photon (whose kd_axis has been zeroed). Equivalent keys are byte-identical photons.
template <int A>
struct KeyLess {
  const PhotonImpact* source;
  bool operator()(const KdKey& x, const KdKey& y) const {
    constexpr int kB = (A + 1) % 3, kC = (A + 2) % 3;
    if (x.coord[A] != y.coord[A]) return x.coord[A] < y.coord[A];
    if (x.coord[kB] != y.coord[kB]) return x.coord[kB] < y.coord[kB];
    if (x.coord[kC] != y.coord[kC]) return x.coord[kC] < y.coord[kC];
    return std::memcmp(source + x.index, source + y.index, sizeof(PhotonImpact)) < 0;
  }
};

// Subtrees at least this large are built as separate tasks in KdTreeBuild::kParallel mode.
constexpr size_t kParallelGrain = size_t(1) << 15;

struct BuildContext {
  const PhotonImpact* source;
  PhotonImpact* out;
  bool parallel;
};

void PlaceNode(const BuildContext& c, const KdKey& key, size_t node, uint8_t axis) {
  c.out[node] = c.source[key.index];
  c.out[node].kd_axis = axis;
}

// Builds the subtree rooted at heap index `node` from keys[0..n), whose bounds are b. Reorders the
// keys.
void BuildSubtree(const BuildContext& c, KdKey* keys, size_t n, size_t node, const KeyBounds& b) {
  if (n == 1) {
    PlaceNode(c, keys[0], node, kKdLeaf);
    return;
  }
  const int axis = LargestAxis(b);
  const size_t left = LeftSubtreeSize(n);
  switch (axis) {
    case 0:
      std::nth_element(keys, keys + left, keys + n, KeyLess<0>{c.source});
      break;
    case 1:
      std::nth_element(keys, keys + left, keys + n, KeyLess<1>{c.source});
      break;
    default:
      std::nth_element(keys, keys + left, keys + n, KeyLess<2>{c.source});
      break;
  }
  PlaceNode(c, keys[left], node, uint8_t(axis));
  KdKey* right_keys = keys + left + 1;
  const size_t right = n - left - 1;
  auto build_left = [&] { BuildSubtree(c, keys, left, 2 * node + 1, BoundsOf(keys, left)); };
  auto build_right = [&] {
    if (right > 0) BuildSubtree(c, right_keys, right, 2 * node + 2, BoundsOf(right_keys, right));
  };
  if (c.parallel && right >= kParallelGrain) {
    tbb::parallel_invoke(build_left, build_right);
  } else {
    build_left();
    build_right();
  }
}

// Max-heap order of found photons: (distance2, index), so equal distances still order uniquely.
inline bool FoundBefore(const FoundPhoton& a, float d2, uint32_t index) {
  return a.distance2 < d2 || (a.distance2 == d2 && a.index < index);
}

// Restores the max-heap property of heap[0..n) after heap[0] was replaced.
void SiftDown(FoundPhoton* heap, size_t n) {
  const FoundPhoton item = heap[0];
  size_t i = 0;
  for (;;) {
    size_t child = 2 * i + 1;
    if (child >= n) break;
    if (child + 1 < n &&
        FoundBefore(heap[child], heap[child + 1].distance2, heap[child + 1].index)) {
      ++child;
    }
    if (!FoundBefore(item, heap[child].distance2, heap[child].index)) break;
    heap[i] = heap[child];
    i = child;
  }
  heap[i] = item;
}

void MakeHeap(FoundPhoton* heap, size_t n) {
  for (size_t i = n / 2; i-- > 0;) {
    const FoundPhoton item = heap[i];
    size_t j = i;
    for (;;) {
      size_t child = 2 * j + 1;
      if (child >= n) break;
      if (child + 1 < n &&
          FoundBefore(heap[child], heap[child + 1].distance2, heap[child + 1].index)) {
        ++child;
      }
      if (!FoundBefore(item, heap[child].distance2, heap[child].index)) break;
      heap[j] = heap[child];
      j = child;
    }
    heap[j] = item;
  }
}

}  // namespace

void BuildLeftBalancedKdTree(std::vector<PhotonImpact>* photons, PhotonMapHeader* header,
                             KdTreeBuild mode) {
  const size_t n = photons->size();
  *header = PhotonMapHeader();
  header->count = n;
  if (n == 0) return;
  if (n > UINT32_MAX) {
    std::fprintf(stderr, "BuildLeftBalancedKdTree: %zu photons, at most %u supported\n", n,
                 UINT32_MAX);
    std::abort();
  }
  PhotonImpact* source = photons->data();
  std::vector<KdKey> keys(n);
  for (size_t i = 0; i < n; ++i) {
    source[i].kd_axis = 0;  // not part of a photon's identity
    keys[i] = {{OrderedBits(source[i].position[0]), OrderedBits(source[i].position[1]),
                OrderedBits(source[i].position[2])},
               uint32_t(i)};
  }
  const KeyBounds bounds = BoundsOf(keys.data(), n);
  for (int a = 0; a < 3; ++a) {
    header->bounds_lo[a] = FromOrderedBits(bounds.lo[a]);
    header->bounds_hi[a] = FromOrderedBits(bounds.hi[a]);
  }
  std::vector<PhotonImpact> tree(n);
  const BuildContext context{source, tree.data(), mode == KdTreeBuild::kParallel};
  BuildSubtree(context, keys.data(), n, 0, bounds);
  photons->swap(tree);
}

size_t PhotonMap::FindNearest(const PhotonQuery& q, FoundPhoton* found, float* radius2) const {
  const float max_r2 = q.max_radius * q.max_radius;
  *radius2 = max_r2;
  const size_t k = q.k;
  if (count_ == 0 || k == 0) return 0;
  const float qp[3] = {q.position.x, q.position.y, q.position.z};
  const bool check_normal = q.min_normal_cos > -1.0f;
  const size_t count = count_;

  size_t n = 0;
  float r2 = max_r2;  // current search radius: max_r2 until the heap is full, then its top
  auto consider = [&](uint32_t i, const PhotonImpact& p) {
    if (p.bounce < q.min_bounce) return;
    const float dx = p.position[0] - qp[0];
    const float dy = p.position[1] - qp[1];
    const float dz = p.position[2] - qp[2];
    const float d2 = dx * dx + dy * dy + dz * dz;
    if (!(d2 <= r2)) return;
    if (n == k && !FoundBefore(FoundPhoton{i, d2}, found[0].distance2, found[0].index)) return;
    if (check_normal && Dot(DecodeOctahedral(p.normal), q.normal) < q.min_normal_cos) return;
    if (n < k) {
      found[n++] = {i, d2};
      if (n == k) {
        MakeHeap(found, n);
        r2 = found[0].distance2;
      }
    } else {
      found[0] = {i, d2};
      SiftDown(found, n);
      r2 = found[0].distance2;
    }
  };

  // Depth-first, near side first. The stack holds far children still to visit with the squared
  // distance to their splitting plane; its entries have strictly increasing depths, so the tree's
  // depth (at most 32 for 2^32 nodes) bounds it.
  struct Pending {
    uint32_t node;
    float plane_d2;
  };
  Pending stack[64];
  int top = 0;
  size_t node = 0;  // size_t: 2 * node + 2 must not wrap
  for (;;) {
    while (node < count) {
      const PhotonImpact& p = nodes_[node];
      const uint8_t axis = p.kd_axis;
      if (axis >= kKdLeaf) {
        consider(uint32_t(node), p);
        break;
      }
      const float d = qp[axis] - p.position[axis];
      const float plane_d2 = d * d;
      const size_t left = 2 * node + 1;
      const size_t near_child = d < 0 ? left : left + 1;
      const size_t far_child = d < 0 ? left + 1 : left;
      if (far_child < count && plane_d2 <= r2) stack[top++] = {uint32_t(far_child), plane_d2};
      consider(uint32_t(node), p);
      node = near_child;
    }
    for (;;) {
      if (top == 0) {
        if (n == k) *radius2 = found[0].distance2;
        return n;
      }
      const Pending next = stack[--top];
      if (next.plane_d2 <= r2) {
        node = next.node;
        break;
      }
    }
  }
}

}  // namespace cellar
