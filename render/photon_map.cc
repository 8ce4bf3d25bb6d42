#include "render/photon_map.h"

#include <sys/mman.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <utility>
#include <vector>

#if defined(__SSE4_1__)
#include <smmintrin.h>
#endif

#include "base/check.h"

namespace cellar {
namespace {

// A photon during the build: its quantized position (PhotonNode::q) and its index in the array of
// encoded nodes. The selections move these 16-byte keys; the nodes move once, at the end.
struct KdKey {
  uint32_t coord[3];
  uint32_t index;
};
static_assert(sizeof(KdKey) == 16);

// The inverse of PhotonBounds::OrderedBits.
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

// The axis of largest extent in metres (quantized extent times the frame's step); ties go to the
// lower axis.
int LargestAxis(const KeyBounds& b, const PhotonFrame& f) {
  int axis = 0;
  double best = -1;
  for (int a = 0; a < 3; ++a) {
    const double extent = double(b.hi[a] - b.lo[a]) * double(f.step[a]);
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
// the node (whose kd bits have been zeroed). Equivalent keys stand for byte-identical photons, so
// whichever of them lands where, the tree's bytes are the same. The first two coordinates form
// one 64-bit key: photons on a floor or a wall share a coordinate exactly, and a tie there must
// not cost a mispredicted branch.
template <int A>
struct AxisOrder {
  static constexpr int kB = (A + 1) % 3, kC = (A + 2) % 3;
  const PhotonNode* source;

  static uint64_t Primary(const KdKey& k) { return (uint64_t(k.coord[A]) << 32) | k.coord[kB]; }
  // The order among keys of equal Primary(): -1, 0 or 1.
  int TieBreak(const KdKey& x, const KdKey& y) const {
    if (x.coord[kC] != y.coord[kC]) return x.coord[kC] < y.coord[kC] ? -1 : 1;
    const int c = std::memcmp(source + x.index, source + y.index, sizeof(PhotonNode));
    return (c > 0) - (c < 0);
  }
  int Compare(const KdKey& x, const KdKey& y) const {
    const uint64_t px = Primary(x), py = Primary(y);
    if (px != py) return px < py ? -1 : 1;
    return TieBreak(x, y);
  }
  bool operator()(const KdKey& x, const KdKey& y) const { return Compare(x, y) < 0; }
};

// Moves the keys of a[0..n) that order before `pivot` to the front and returns their number.
// Branch-free on the comparison's outcome (Lomuto's scheme with unconditional stores), which is
// what makes selection fast: a branch on it would be mispredicted half of the time. *equivalent
// counts the keys equivalent to the pivot.
template <typename T, typename Order>
size_t PartitionBefore(T* a, size_t n, const T& pivot, const Order& order, size_t* equivalent) {
  const uint64_t pp = order.Primary(pivot);
  size_t j = 0, same = 0;
  for (size_t i = 0; i < n; ++i) {
    const T t = a[i];
    const uint64_t pt = order.Primary(t);
    size_t before = pt < pp;
    if (pt == pp) [[unlikely]] {
      const int c = order.TieBreak(t, pivot);
      before = c < 0;
      same += c == 0;
    }
    a[i] = a[j];
    a[j] = t;
    j += before;
  }
  *equivalent = same;
  return j;
}

// Moves the keys of a[0..n) equivalent to `pivot` to the front and returns their number.
template <typename T, typename Order>
size_t PartitionEquivalent(T* a, size_t n, const T& pivot, const Order& order) {
  size_t j = 0;
  for (size_t i = 0; i < n; ++i) {
    if (order.Compare(a[i], pivot) == 0) {
      std::swap(a[i], a[j]);
      ++j;
    }
  }
  return j;
}

template <typename T, typename Order>
void InsertionSort(T* a, size_t n, const Order& order) {
  for (size_t i = 1; i < n; ++i) {
    const T t = a[i];
    size_t j = i;
    for (; j > 0 && order(t, a[j - 1]); --j) a[j] = a[j - 1];
    a[j] = t;
  }
}

// Index in a[0..n) of a pivot for selecting rank m. Small ranges (most of a tree's nodes) take
// the median of three spread keys, which costs next to nothing. Larger ones draw an evenly spread
// sample (Floyd and Rivest's idea): up to 2047 keys, the sample element of rank m's relative
// place; beyond, a larger sample and a pivot one standard deviation of the estimate past that
// place, away from the nearer end, so that rank m most likely falls into the smaller part (about
// 1.7 n keys touched per selection instead of 2.1 n on uniform data). The choice affects only
// speed, never the result.
template <typename T, typename Order>
size_t ChoosePivot(const T* a, size_t n, size_t m, const Order& order) {
  constexpr size_t kSampleFrom = 1024;
  constexpr size_t kBiasFrom = 2048;
  if (n < kSampleFrom) {
    size_t x = n / 4, y = n / 2, z = n - 1 - n / 4;
    if (order(a[y], a[x])) std::swap(x, y);
    if (order(a[z], a[y])) std::swap(y, z);
    if (order(a[y], a[x])) std::swap(x, y);
    return y;
  }
  constexpr size_t kMaxSample = 255;
  uint32_t sample[kMaxSample];
  const size_t root = size_t(std::sqrt(double(n)));
  const size_t s = std::min(kMaxSample, (n < kBiasFrom ? root / 2 : root) | 1);
  const size_t step = n / s;
  for (size_t i = 0; i < s; ++i) sample[i] = uint32_t(i * step + step / 2);
  size_t rank;
  if (n < kBiasFrom) {
    rank = std::min(s - 1, m * s / n);
  } else {
    const double q = (double(m) + 0.5) / double(n);
    const double margin = std::sqrt(double(s) * q * (1 - q)) + 1;
    rank = size_t(std::clamp(q * double(s) + (q < 0.5 ? margin : -margin), 0.0, double(s - 1)));
  }
  std::nth_element(sample, sample + rank, sample + s,
                   [&](uint32_t x, uint32_t y) { return order(a[x], a[y]); });
  return sample[rank];
}

// Rearranges a[0..n) so that a[m] is the key of rank m in `order`, with every key ordering before
// it in a[0..m) and every other in a[m+1..n).
template <typename T, typename Order>
void Select(T* a, size_t n, size_t m, const Order& order) {
  constexpr size_t kSortBelow = 4;
  // Cheap pivots can be fooled by an unlucky arrangement; past this many rounds the rest goes to
  // std::nth_element (introselect, O(n log n) at worst) under the same order.
  int rounds_left = 2 * std::bit_width(n) + 8;
  while (n > kSortBelow) {
    if (--rounds_left < 0) {
      std::nth_element(a, a + m, a + n, order);
      return;
    }
    const size_t p = ChoosePivot(a, n, m, order);
    std::swap(a[p], a[n - 1]);
    const T pivot = a[n - 1];
    size_t equivalent;
    const size_t j = PartitionBefore(a, n - 1, pivot, order, &equivalent);
    std::swap(a[j], a[n - 1]);  // the pivot to its place: a[0..j) before it, a[j+1..n) not
    if (m == j) return;
    if (m < j) {
      n = j;
      continue;
    }
    size_t skip = j + 1;
    if (equivalent > 0) {
      // Copies of the pivot go next to it, so many identical photons cost no quadratic time.
      const size_t same = PartitionEquivalent(a + skip, n - skip, pivot, order);
      if (m < skip + same) return;
      skip += same;
    }
    a += skip;
    n -= skip;
    m -= skip;
  }
  InsertionSort(a, n, order);
}

// Subtrees at least this large are built as separate tasks in KdTreeBuild::kParallel mode.
constexpr size_t kParallelGrain = size_t(1) << 15;

// The build decides, for each heap node, which source photon goes there and its split axis.
struct BuildContext {
  const PhotonNode* source;
  PhotonFrame frame;
  uint32_t* source_of_node;
  uint8_t* axis_of_node;
  bool parallel;
};

void PlaceNode(const BuildContext& c, const KdKey& key, size_t node, uint8_t axis) {
  c.source_of_node[node] = key.index;
  c.axis_of_node[node] = axis;
}

// Sorts two or three keys along `axis` (the small cases at the bottom of every tree, where the
// general selection's overhead would dominate).
void SortFew(KdKey* keys, size_t n, int axis, const PhotonNode* source) {
  switch (axis) {
    case 0:
      InsertionSort(keys, n, AxisOrder<0>{source});
      break;
    case 1:
      InsertionSort(keys, n, AxisOrder<1>{source});
      break;
    default:
      InsertionSort(keys, n, AxisOrder<2>{source});
      break;
  }
}

// Builds the subtree rooted at heap index `node` from keys[0..n), whose bounds are b (only
// computed for n >= 4). Reorders the keys.
void BuildSubtree(const BuildContext& c, KdKey* keys, size_t n, size_t node, const KeyBounds& b) {
  if (n <= 3) {
    // 1: a leaf; 2: a node and its left leaf; 3: a node and two leaves.
    if (n == 1) {
      PlaceNode(c, keys[0], node, kKdLeaf);
      return;
    }
    const int axis = LargestAxis(BoundsOf(keys, n), c.frame);
    SortFew(keys, n, axis, c.source);
    PlaceNode(c, keys[1], node, uint8_t(axis));
    PlaceNode(c, keys[0], 2 * node + 1, kKdLeaf);
    if (n == 3) PlaceNode(c, keys[2], 2 * node + 2, kKdLeaf);
    return;
  }
  const int axis = LargestAxis(b, c.frame);
  const size_t left = LeftSubtreeSize(n);
  switch (axis) {
    case 0:
      Select(keys, n, left, AxisOrder<0>{c.source});
      break;
    case 1:
      Select(keys, n, left, AxisOrder<1>{c.source});
      break;
    default:
      Select(keys, n, left, AxisOrder<2>{c.source});
      break;
  }
  PlaceNode(c, keys[left], node, uint8_t(axis));
  KdKey* right_keys = keys + left + 1;
  const size_t right = n - left - 1;
  auto bounds = [](const KdKey* k, size_t count) {
    return count >= 4 ? BoundsOf(k, count) : KeyBounds{};
  };
  auto build_left = [&] { BuildSubtree(c, keys, left, 2 * node + 1, bounds(keys, left)); };
  auto build_right = [&] {
    if (right > 0) BuildSubtree(c, right_keys, right, 2 * node + 2, bounds(right_keys, right));
  };
  if (c.parallel && right >= kParallelGrain) {
    tbb::parallel_invoke(build_left, build_right);
  } else {
    build_left();
    build_right();
  }
}

// --- The in-place build -------------------------------------------------------------------------
//
// The same selections as above, on the nodes themselves: a node's quantized coordinates are
// unpacked from its 64-bit word, and ties are broken on its own bytes (kd bits 0 while it is in a
// range still to be split, as the separate build's source nodes).

inline uint64_t NodeWord(const PhotonNode& n) {
  uint64_t w;
  std::memcpy(&w, n.bits, sizeof w);
  return w;
}
inline uint32_t WordCoord(uint64_t w, int a) {
  return uint32_t(w >> (kNodeCoordBits * a)) & kNodeCoordMax;
}

// AxisOrder's order, on nodes: (q(A), q(B)) as one key (20 bits each, so the same order as
// KdKey's 64-bit pair), then q(C), then the node's bytes.
template <int A>
struct NodeOrder {
  static constexpr int kB = (A + 1) % 3, kC = (A + 2) % 3;

  static uint64_t Primary(const PhotonNode& n) {
    const uint64_t w = NodeWord(n);
    return (uint64_t(WordCoord(w, A)) << kNodeCoordBits) | WordCoord(w, kB);
  }
  int TieBreak(const PhotonNode& x, const PhotonNode& y) const {
    const uint32_t cx = WordCoord(NodeWord(x), kC), cy = WordCoord(NodeWord(y), kC);
    if (cx != cy) return cx < cy ? -1 : 1;
    const int c = std::memcmp(&x, &y, sizeof(PhotonNode));
    return (c > 0) - (c < 0);
  }
  int Compare(const PhotonNode& x, const PhotonNode& y) const {
    const uint64_t px = Primary(x), py = Primary(y);
    if (px != py) return px < py ? -1 : 1;
    return TieBreak(x, y);
  }
  bool operator()(const PhotonNode& x, const PhotonNode& y) const { return Compare(x, y) < 0; }
};

KeyBounds NodeBoundsOf(const PhotonNode* nodes, size_t n) {
  KeyBounds b;
#if defined(__SSE4_1__)
  // Two nodes per step: their words side by side, each coordinate in the low 32 bits of a lane
  // (20 bits, so the unsigned 32-bit min and max see it whole; the high halves stay 0).
  const __m128i mask = _mm_set1_epi64x(int64_t(kNodeCoordMax));
  __m128i lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = _mm_set1_epi32(-1);
    hi[a] = _mm_setzero_si128();
  }
  size_t i = 0;
  for (; i + 2 <= n; i += 2) {
    const __m128i x = _mm_loadu_si128(reinterpret_cast<const __m128i*>(nodes + i));
    const __m128i y = _mm_loadu_si128(reinterpret_cast<const __m128i*>(nodes + i + 1));
    const __m128i w = _mm_unpacklo_epi64(x, y);
    const __m128i q0 = _mm_and_si128(w, mask);
    const __m128i q1 = _mm_and_si128(_mm_srli_epi64(w, kNodeCoordBits), mask);
    const __m128i q2 = _mm_and_si128(_mm_srli_epi64(w, 2 * kNodeCoordBits), mask);
    lo[0] = _mm_min_epu32(lo[0], q0);
    hi[0] = _mm_max_epu32(hi[0], q0);
    lo[1] = _mm_min_epu32(lo[1], q1);
    hi[1] = _mm_max_epu32(hi[1], q1);
    lo[2] = _mm_min_epu32(lo[2], q2);
    hi[2] = _mm_max_epu32(hi[2], q2);
  }
  for (int a = 0; a < 3; ++a) {
    alignas(16) uint32_t l[4], h[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(l), lo[a]);
    _mm_store_si128(reinterpret_cast<__m128i*>(h), hi[a]);
    b.lo[a] = std::min(l[0], l[2]);
    b.hi[a] = std::max(h[0], h[2]);
  }
#else
  size_t i = 0;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = UINT32_MAX;
    b.hi[a] = 0;
  }
#endif
  for (; i < n; ++i) {
    const uint64_t w = NodeWord(nodes[i]);
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = std::min(b.lo[a], WordCoord(w, a));
      b.hi[a] = std::max(b.hi[a], WordCoord(w, a));
    }
  }
  return b;
}

void SortFewNodes(PhotonNode* a, size_t n, int axis) {
  switch (axis) {
    case 0:
      InsertionSort(a, n, NodeOrder<0>{});
      break;
    case 1:
      InsertionSort(a, n, NodeOrder<1>{});
      break;
    default:
      InsertionSort(a, n, NodeOrder<2>{});
      break;
  }
}

// BuildSubtree in place: the subtree of a[0..n) (bounds b, computed for n >= 4 only) is left in
// in-order, each split node with its axis in its kd bits and each leaf with kKdLeaf.
void BuildSubtreeInPlace(const PhotonFrame& frame, bool parallel, PhotonNode* a, size_t n,
                         const KeyBounds& b) {
  if (n <= 3) {
    if (n == 1) {
      a[0].set_kd_axis(kKdLeaf);
      return;
    }
    const int axis = LargestAxis(NodeBoundsOf(a, n), frame);
    SortFewNodes(a, n, axis);
    a[0].set_kd_axis(kKdLeaf);
    a[1].set_kd_axis(uint8_t(axis));
    if (n == 3) a[2].set_kd_axis(kKdLeaf);
    return;
  }
  const int axis = LargestAxis(b, frame);
  const size_t left = LeftSubtreeSize(n);
  switch (axis) {
    case 0:
      Select(a, n, left, NodeOrder<0>{});
      break;
    case 1:
      Select(a, n, left, NodeOrder<1>{});
      break;
    default:
      Select(a, n, left, NodeOrder<2>{});
      break;
  }
  a[left].set_kd_axis(uint8_t(axis));
  PhotonNode* right_nodes = a + left + 1;
  const size_t right = n - left - 1;
  auto bounds = [](const PhotonNode* k, size_t count) {
    return count >= 4 ? NodeBoundsOf(k, count) : KeyBounds{};
  };
  auto build_left = [&] { BuildSubtreeInPlace(frame, parallel, a, left, bounds(a, left)); };
  auto build_right = [&] {
    if (right > 0) {
      BuildSubtreeInPlace(frame, parallel, right_nodes, right, bounds(right_nodes, right));
    }
  };
  if (parallel && right >= kParallelGrain) {
    tbb::parallel_invoke(build_left, build_right);
  } else {
    build_left();
    build_right();
  }
}

// The heap index of the node at in-order place p of the complete binary tree of n nodes. In the
// perfect tree of the same depth d (2^d - 1 places, 1-based in-order place p), a node of height h
// (h = trailing zeros of p) has heap index 2^(d-1-h) + (p >> (h+1)) (1-based). The complete tree
// lacks the last level's places after its L-th leaf; those are the odd perfect places past 2L,
// so its in-order place p' maps to perfect place p' up to 2L and to 2p' - 2L beyond.
class InOrderToHeap {
 public:
  explicit InOrderToHeap(size_t n) : depth_(std::bit_width(n)) {
    const size_t last_level = n - ((size_t(1) << (depth_ - 1)) - 1);
    twice_last_ = 2 * last_level;
  }
  size_t operator()(size_t place) const {
    size_t p = place + 1;
    if (p > twice_last_) p = 2 * p - twice_last_;
    const int h = std::countr_zero(p);
    return (size_t(1) << (depth_ - 1 - h)) + (p >> (h + 1)) - 1;
  }

 private:
  int depth_;
  size_t twice_last_;
};

// Moves a[0..n) from in-order to heap order, one cycle of the permutation at a time; a bitmap
// marks the places filled. The places of a cycle are known without reading the nodes, so the
// nodes a few steps ahead are prefetched (the moves are random over the whole array).
void InOrderToHeapOrder(PhotonNode* a, size_t n) {
  const InOrderToHeap heap_of(n);
  std::vector<uint64_t> done((n + 63) / 64, 0);
  auto is_done = [&](size_t i) { return (done[i >> 6] >> (i & 63)) & 1; };
  constexpr int kAhead = 16;
  for (size_t start = 0; start < n; ++start) {
    if (is_done(start)) continue;
    size_t to = heap_of(start);
    if (to == start) continue;
    size_t ahead = to;
    for (int i = 0; i < kAhead && ahead != start; ++i) {
      __builtin_prefetch(a + ahead, 1);
      ahead = heap_of(ahead);
    }
    PhotonNode carried = a[start];
    size_t at = start;
    do {
      to = heap_of(at);
      std::swap(carried, a[to]);
      done[to >> 6] |= uint64_t(1) << (to & 63);
      at = to;
      if (ahead != start) {
        __builtin_prefetch(a + ahead, 1);
        ahead = heap_of(ahead);
      }
    } while (at != start);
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

HugePageBuffer::~HugePageBuffer() {
  if (data_ != nullptr) ::munmap(data_, bytes_);
}

HugePageBuffer::HugePageBuffer(HugePageBuffer&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)), bytes_(std::exchange(other.bytes_, 0)) {}

HugePageBuffer& HugePageBuffer::operator=(HugePageBuffer&& other) noexcept {
  if (this != &other) {
    if (data_ != nullptr) ::munmap(data_, bytes_);
    data_ = std::exchange(other.data_, nullptr);
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

void* HugePageBuffer::Reserve(size_t bytes) {
  if (bytes <= bytes_) return data_;
  if (data_ != nullptr) ::munmap(data_, bytes_);
  data_ = nullptr;
  bytes_ = 0;
  // Huge pages need 2 MiB alignment: map one page more than needed and trim both ends.
  constexpr size_t kHugePage = size_t(2) << 20;
  const size_t size = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p =
      ::mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  CELLAR_CHECK_NE(p, MAP_FAILED, "HugePageBuffer: mmap of %zu bytes: %s", size + kHugePage,
                  std::strerror(errno));
  const uintptr_t start = reinterpret_cast<uintptr_t>(p);
  const uintptr_t aligned = (start + kHugePage - 1) / kHugePage * kHugePage;
  if (aligned > start) ::munmap(p, aligned - start);
  if (aligned - start < kHugePage) {
    ::munmap(reinterpret_cast<void*>(aligned + size), kHugePage - (aligned - start));
  }
  data_ = reinterpret_cast<void*>(aligned);
  bytes_ = size;
  ::madvise(data_, size, MADV_HUGEPAGE);  // a hint; without it the build is only slower
  return data_;
}

namespace {

// Bytes of build memory per photon: its encoded node, its key, the source index and the axis of
// its node; all but the node when the nodes are encoded over the photons.
constexpr size_t kIndexBytesPerPhoton = sizeof(KdKey) + sizeof(uint32_t) + 1;
constexpr size_t kBuildBytesPerPhoton = sizeof(PhotonNode) + kIndexBytesPerPhoton;
static_assert(kBuildBytesPerPhoton == kKdBuildBytesPerPhoton);
static_assert(kIndexBytesPerPhoton == kKdBuildBytesPerPhotonOverInput);

// The build: from photons[0..n) into tree[0..n). The nodes are encoded into nodes_memory, which
// is either separate memory or the photons' own (node i's 16 bytes are written after photon i's
// 24 are read, and lie before photon i + 1's, so no photon is overwritten before it is read).
// index_memory: n * kIndexBytesPerPhoton bytes, 16-byte aligned.
void BuildInto(PhotonImpact* photons, size_t n, PhotonNode* tree, PhotonMapHeader* header,
               KdTreeBuild mode, uint8_t* nodes_memory, uint8_t* index_memory) {
  *header = PhotonMapHeader();
  header->count = n;
  if (n == 0) return;
  KdKey* keys = reinterpret_cast<KdKey*>(index_memory);
  uint32_t* source_of_node = reinterpret_cast<uint32_t*>(keys + n);
  uint8_t* axis_of_node = reinterpret_cast<uint8_t*>(source_of_node + n);

  // The frame over the photons' exact bounds (PhotonBounds: it depends on the multiset alone).
  PhotonBounds bounds_of_photons;
  for (size_t i = 0; i < n; ++i) bounds_of_photons.Add(photons[i]);
  header->frame = bounds_of_photons.Frame();
  const PhotonFrame& frame = header->frame;

  const NodeEncoder encoder(frame);
  const uint8_t* in = reinterpret_cast<const uint8_t*>(photons);
  for (size_t i = 0; i < n; ++i) {
    PhotonImpact p;
    std::memcpy(&p, in + i * sizeof(PhotonImpact), sizeof p);
    PhotonNode node = encoder.Encode(p);
    node.set_kd_axis(0);  // not part of a photon's identity
    std::memcpy(nodes_memory + i * sizeof(PhotonNode), &node, sizeof node);
    keys[i] = {{node.q(0), node.q(1), node.q(2)}, uint32_t(i)};
  }
  const PhotonNode* nodes = reinterpret_cast<const PhotonNode*>(nodes_memory);
  const KeyBounds bounds = BoundsOf(keys, n);
  const BuildContext context{nodes, frame, source_of_node, axis_of_node,
                             mode == KdTreeBuild::kParallel};
  BuildSubtree(context, keys, n, 0, bounds);

  // One gather in heap order; the reads are random, so they are prefetched well ahead.
  constexpr size_t kPrefetchDistance = 16;
  for (size_t i = 0; i < n; ++i) {
    if (i + kPrefetchDistance < n) {
      __builtin_prefetch(nodes + source_of_node[i + kPrefetchDistance]);
    }
    tree[i] = nodes[source_of_node[i]];
    tree[i].set_kd_axis(axis_of_node[i]);
  }
}

// Node indices are 32-bit: checked before any memory is reserved for the build.
void CheckBuildSize(size_t n) {
  CELLAR_CHECK_LE(n, UINT32_MAX, "BuildLeftBalancedKdTree: photons (32-bit node indices)");
}

}  // namespace

PhotonFrame PhotonBounds::Frame() const {
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = FromOrderedBits(lo_[a]);
    hi[a] = FromOrderedBits(hi_[a]);
  }
  return FrameOverBounds(lo, hi);
}

void BuildLeftBalancedKdTreeInPlace(PhotonNode* nodes, size_t n, const PhotonFrame& frame,
                                    KdTreeBuild mode) {
  if (n == 0) return;
  BuildSubtreeInPlace(frame, mode == KdTreeBuild::kParallel, nodes, n,
                      n >= 4 ? NodeBoundsOf(nodes, n) : KeyBounds{});
  InOrderToHeapOrder(nodes, n);
}

void BuildLeftBalancedKdTree(const PhotonImpact* photons, size_t n, PhotonNode* tree,
                             PhotonMapHeader* header, KdTreeBuild mode, HugePageBuffer* scratch) {
  CheckBuildSize(n);
  HugePageBuffer own_scratch;
  if (scratch == nullptr) scratch = &own_scratch;
  uint8_t* memory = static_cast<uint8_t*>(scratch->Reserve(n * kBuildBytesPerPhoton));
  // The nodes first, then the keys (both 16-byte aligned); the photons are only read.
  BuildInto(const_cast<PhotonImpact*>(photons), n, tree, header, mode, memory,
            memory + n * sizeof(PhotonNode));
}

void BuildLeftBalancedKdTreeOverInput(PhotonImpact* photons, size_t n, PhotonNode* tree,
                                      PhotonMapHeader* header, KdTreeBuild mode,
                                      HugePageBuffer* scratch) {
  CheckBuildSize(n);
  HugePageBuffer own_scratch;
  if (scratch == nullptr) scratch = &own_scratch;
  uint8_t* index = static_cast<uint8_t*>(scratch->Reserve(n * kIndexBytesPerPhoton));
  BuildInto(photons, n, tree, header, mode, reinterpret_cast<uint8_t*>(photons), index);
}

void BuildLeftBalancedKdTree(const std::vector<PhotonImpact>& photons,
                             std::vector<PhotonNode>* tree, PhotonMapHeader* header,
                             KdTreeBuild mode, HugePageBuffer* scratch) {
  tree->resize(photons.size());
  BuildLeftBalancedKdTree(photons.data(), photons.size(), tree->data(), header, mode, scratch);
}

size_t PhotonMap::FindNearest(const PhotonQuery& q, FoundPhoton* found, float* radius2) const {
  const float max_r2 = q.max_radius * q.max_radius;
  *radius2 = max_r2;
  const size_t k = q.k;
  if (count_ == 0 || k == 0) return 0;
  const float qp[3] = {q.position.x, q.position.y, q.position.z};
  const bool check_normal = q.min_normal_cos > -1.0f;
  const size_t count = count_;

  const PhotonFrame& f = frame_;
  size_t n = 0;
  float r2 = max_r2;  // current search radius: max_r2 until the heap is full, then its top
  auto consider = [&](uint32_t i, const PhotonNode& p) {
    if (p.bounce() < q.min_bounce) return;
    const float dx = NodeCoord(f, 0, p.q(0)) - qp[0];
    const float dy = NodeCoord(f, 1, p.q(1)) - qp[1];
    const float dz = NodeCoord(f, 2, p.q(2)) - qp[2];
    const float d2 = dx * dx + dy * dy + dz * dz;
    if (!(d2 <= r2)) return;
    if (n == k && !FoundBefore(FoundPhoton{i, d2}, found[0].distance2, found[0].index)) return;
    if (check_normal) {
      if (NodeHasNormal(p)) {
        if (Dot(DecodeNodeNormal(p), q.normal) < q.min_normal_cos) return;
      } else if (!(Dot(DecodeDirection(p.theta, p.phi), q.normal) < 0.0f)) {
        return;  // stored without a normal (jensen20): Jensen's direction test
      }
    }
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
      const PhotonNode& p = nodes_[node];
      const uint8_t axis = p.kd_axis();
      if (axis >= kKdLeaf) {
        consider(uint32_t(node), p);
        break;
      }
      const float d = qp[axis] - NodeCoord(f, axis, p.q(axis));
      const float plane_d2 = d * d;
      const size_t left = 2 * node + 1;
      // The four grandchildren are contiguous (64 bytes): fetch them while this level is decided.
      if (2 * left + 4 < count) {
        __builtin_prefetch(nodes_ + 2 * left + 1);
        __builtin_prefetch(nodes_ + 2 * left + 4);
      }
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
