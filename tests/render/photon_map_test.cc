// Tests of the left-balanced kd-tree: structure, order independence, and k-nearest queries
// against a brute-force scan that applies the contract of PhotonMap::FindNearest literally.
#include "render/photon_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace cellar {
namespace {

// A few normals so that the normal filter both accepts and rejects.
const Vec3f kNormals[] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0.6f, 0, 0.8f}};

PhotonImpact MakePhoton(Vec3f p, std::mt19937_64& rng) {
  PhotonImpact ph{};
  ph.position[0] = p.x;
  ph.position[1] = p.y;
  ph.position[2] = p.z;
  for (uint8_t& c : ph.power) c = uint8_t(rng());
  ph.theta = uint8_t(rng());
  ph.phi = uint8_t(rng());
  ph.kd_axis = uint8_t(rng() % 4);  // garbage: the builder must ignore and overwrite it
  ph.bounce = uint8_t(rng() % 4);
  EncodeOctahedral(kNormals[rng() % std::size(kNormals)], ph.normal);
  return ph;
}

// kAllEqual: one position, other bytes random; kIdentical: byte-identical photons.
enum class Shape { kCube, kAllEqual, kPlaneZ, kPlaneX, kLine, kDuplicates, kIdentical };

const char* ShapeName(Shape s) {
  switch (s) {
    case Shape::kCube:
      return "cube";
    case Shape::kAllEqual:
      return "all-equal";
    case Shape::kPlaneZ:
      return "plane-z";
    case Shape::kPlaneX:
      return "plane-x";
    case Shape::kLine:
      return "line";
    case Shape::kDuplicates:
      return "duplicates";
    case Shape::kIdentical:
      return "identical";
  }
  return "?";
}

std::vector<PhotonImpact> MakePhotons(size_t n, Shape shape, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<Vec3f> few;
  for (int i = 0; i < 5; ++i) few.push_back({u(rng), u(rng), u(rng)});
  std::vector<PhotonImpact> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    Vec3f p;
    switch (shape) {
      case Shape::kCube:
        p = {u(rng), u(rng), u(rng)};
        break;
      case Shape::kAllEqual:
        p = {0.5f, -0.25f, 1.0f};
        break;
      case Shape::kPlaneZ:
        p = {u(rng), u(rng), 1.5f};
        break;
      case Shape::kPlaneX:
        p = {-0.75f, u(rng), u(rng)};
        break;
      case Shape::kLine: {
        const float t = u(rng);
        p = {0.1f + t, 0.2f - 0.5f * t, 0.3f + 2.0f * t};
        break;
      }
      case Shape::kDuplicates:
        p = few[rng() % few.size()];
        break;
      case Shape::kIdentical:
        p = few[0];
        break;
    }
    if (shape == Shape::kIdentical && !out.empty()) {
      out.push_back(out.front());
      continue;
    }
    out.push_back(MakePhoton(p, rng));
  }
  return out;
}

// A built map: its nodes and header.
struct Tree {
  std::vector<PhotonNode> nodes;
  PhotonMapHeader header;
  PhotonMap map() const { return PhotonMap(nodes.data(), nodes.size(), header.frame); }
  Vec3f Position(size_t i) const { return NodePosition(header.frame, nodes[i]); }
  size_t size() const { return nodes.size(); }
};

Tree Built(const std::vector<PhotonImpact>& photons, KdTreeBuild mode = KdTreeBuild::kSerial,
           HugePageBuffer* scratch = nullptr) {
  Tree t;
  BuildLeftBalancedKdTree(photons, &t.nodes, &t.header, mode, scratch);
  return t;
}

// Node bytes with the kd bits cleared, sorted: what the build must preserve.
std::vector<std::string> Multiset(const PhotonNode* p, size_t n) {
  std::vector<std::string> out;
  for (size_t i = 0; i < n; ++i) {
    PhotonNode c = p[i];
    c.set_kd_axis(0);
    out.emplace_back(reinterpret_cast<const char*>(&c), sizeof(c));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The photons encoded in the frame over their own bounds, computed here independently of the
// builder: the multiset a map of them must hold.
std::vector<std::string> EncodedMultiset(const std::vector<PhotonImpact>& photons,
                                         PhotonFrame* frame_out = nullptr) {
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (const PhotonImpact& p : photons) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p.position[a]);
      hi[a] = std::max(hi[a], p.position[a]);
    }
  }
  const PhotonFrame frame = FrameOverBounds(lo, hi);
  if (frame_out != nullptr) *frame_out = frame;
  std::vector<PhotonNode> nodes;
  for (const PhotonImpact& p : photons) nodes.push_back(EncodeNode(frame, p));
  return Multiset(nodes.data(), nodes.size());
}

// Checks heap-order kd-tree invariants of nodes[0..n), on the decoded positions; returns "" when
// valid.
std::string CheckKdTree(const Tree& t) {
  const size_t n = t.size();
  for (size_t i = 0; i < n; ++i) {
    const bool has_children = 2 * i + 1 < n;
    const uint8_t axis = t.nodes[i].kd_axis();
    if (!has_children) {
      if (axis != kKdLeaf) return "node " + std::to_string(i) + " has no children but is no leaf";
      continue;
    }
    if (axis > 2) return "inner node " + std::to_string(i) + " has axis " + std::to_string(axis);
    const float split = t.Position(i)[axis];
    // Walk both subtrees.
    for (int side = 1; side <= 2; ++side) {
      std::vector<size_t> todo = {2 * i + side};
      while (!todo.empty()) {
        const size_t j = todo.back();
        todo.pop_back();
        if (j >= n) continue;
        const float c = t.Position(j)[axis];
        if (side == 1 ? !(c <= split) : !(c >= split)) {
          return "node " + std::to_string(j) + " is on the wrong side of node " + std::to_string(i);
        }
        todo.push_back(2 * j + 1);
        todo.push_back(2 * j + 2);
      }
    }
  }
  return "";
}

// The contract of FindNearest, literally: filter everything, sort by (d2, index), keep k.
std::vector<FoundPhoton> BruteForce(const Tree& t, const PhotonQuery& q, float* radius2) {
  const float max_r2 = q.max_radius * q.max_radius;
  std::vector<FoundPhoton> all;
  for (size_t i = 0; i < t.size(); ++i) {
    const PhotonNode& p = t.nodes[i];
    if (p.bounce() < q.min_bounce) continue;
    const Vec3f x = t.Position(i);
    const float dx = x.x - q.position.x;
    const float dy = x.y - q.position.y;
    const float dz = x.z - q.position.z;
    const float d2 = dx * dx + dy * dy + dz * dz;
    if (!(d2 <= max_r2)) continue;
    if (q.min_normal_cos > -1.0f && Dot(DecodeNodeNormal(p), q.normal) < q.min_normal_cos) {
      continue;
    }
    all.push_back({uint32_t(i), d2});
  }
  std::sort(all.begin(), all.end(), [](const FoundPhoton& a, const FoundPhoton& b) {
    return a.distance2 < b.distance2 || (a.distance2 == b.distance2 && a.index < b.index);
  });
  if (all.size() > q.k) all.resize(q.k);
  *radius2 = (q.k > 0 && all.size() == q.k) ? all.back().distance2 : max_r2;
  return all;
}

// Runs q on the tree and by brute force; returns "" when they agree.
std::string CompareQuery(const Tree& tree, const PhotonQuery& q) {
  const PhotonMap map = tree.map();
  std::vector<FoundPhoton> found(q.k + 1);
  found[q.k] = {0xdeadbeef, -1.0f};  // guard: must stay untouched
  float r2 = -1;
  const size_t n = map.FindNearest(q, found.data(), &r2);
  if (found[q.k].index != 0xdeadbeef) return "wrote past found[k)";
  found.resize(n);
  std::sort(found.begin(), found.end(), [](const FoundPhoton& a, const FoundPhoton& b) {
    return a.distance2 < b.distance2 || (a.distance2 == b.distance2 && a.index < b.index);
  });
  float expect_r2;
  const std::vector<FoundPhoton> expect = BruteForce(tree, q, &expect_r2);
  if (found.size() != expect.size()) {
    return "found " + std::to_string(found.size()) + " photons, brute force " +
           std::to_string(expect.size());
  }
  for (size_t i = 0; i < found.size(); ++i) {
    if (found[i].index != expect[i].index || found[i].distance2 != expect[i].distance2) {
      return "result " + std::to_string(i) + ": node " + std::to_string(found[i].index) + " d2 " +
             std::to_string(found[i].distance2) + ", brute force node " +
             std::to_string(expect[i].index) + " d2 " + std::to_string(expect[i].distance2);
    }
  }
  if (r2 != expect_r2) {
    return "radius2 " + std::to_string(r2) + ", brute force " + std::to_string(expect_r2);
  }
  return "";
}

// Many queries of every kind against one photon set: positions at photons and at random places,
// radii from 0 up to the whole set, k from 1 to more than the set, all filter combinations.
void CheckQueries(const Tree& tree, uint64_t seed, int queries_per_setting) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-2.5f, 2.5f);
  const float radii[] = {0.0f, 1e-6f, 0.05f, 0.3f, 1.0f, 100.0f};
  const uint32_t ks[] = {1, 2, 7, 64, 200, uint32_t(tree.size() + 3)};
  const uint8_t bounces[] = {0, 1, 3};
  const float cosines[] = {-1.0f, 0.5f, 0.95f};
  for (float radius : radii) {
    for (uint32_t k : ks) {
      for (uint8_t min_bounce : bounces) {
        for (float min_cos : cosines) {
          for (int i = 0; i < queries_per_setting; ++i) {
            PhotonQuery q;
            if (i % 2 == 0 && tree.size() > 0) {
              q.position = tree.Position(rng() % tree.size());
            } else {
              q.position = {u(rng), u(rng), u(rng)};
            }
            q.normal = kNormals[rng() % std::size(kNormals)];
            q.max_radius = radius;
            q.k = k;
            q.min_bounce = min_bounce;
            q.min_normal_cos = min_cos;
            const std::string error = CompareQuery(tree, q);
            ASSERT_EQ(error, "") << "n=" << tree.size() << " radius=" << radius << " k=" << k
                                 << " min_bounce=" << int(min_bounce) << " min_cos=" << min_cos
                                 << " query " << i;
          }
        }
      }
    }
  }
}

TEST(PhotonMap, EmptySet) {
  std::vector<PhotonImpact> photons;
  Tree t = Built(photons);
  EXPECT_EQ(t.header.count, 0u);
  const PhotonMap map = t.map();
  FoundPhoton found[4];
  float r2 = -1;
  PhotonQuery q;
  q.k = 4;
  q.max_radius = 2;
  EXPECT_EQ(map.FindNearest(q, found, &r2), 0u);
  EXPECT_EQ(r2, 4.0f);
}

TEST(PhotonMap, LeftBalancedAndValidForEverySize) {
  for (size_t n = 1; n <= 300; ++n) {
    const std::vector<PhotonImpact> photons = MakePhotons(n, Shape::kCube, n);
    const Tree tree = Built(photons);
    ASSERT_EQ(tree.header.count, n);
    ASSERT_EQ(tree.size(), n);
    ASSERT_EQ(CheckKdTree(tree), "") << "n=" << n;
    ASSERT_EQ(Multiset(tree.nodes.data(), n), EncodedMultiset(photons)) << "n=" << n;
  }
}

TEST(PhotonMap, ValidOnDegenerateSets) {
  for (Shape shape : {Shape::kCube, Shape::kAllEqual, Shape::kPlaneZ, Shape::kPlaneX, Shape::kLine,
                      Shape::kDuplicates}) {
    for (size_t n : {size_t(1), size_t(2), size_t(3), size_t(7), size_t(1000), size_t(100000)}) {
      const std::vector<PhotonImpact> photons = MakePhotons(n, shape, 7 * n + 1);
      const Tree tree = Built(photons);
      ASSERT_EQ(tree.size(), n);
      ASSERT_EQ(CheckKdTree(tree), "") << ShapeName(shape) << " n=" << n;
      ASSERT_EQ(Multiset(tree.nodes.data(), n), EncodedMultiset(photons))
          << ShapeName(shape) << " n=" << n;
    }
  }
}

// The header holds the count and the frame over the photons' exact bounds; every decoded
// position is within half a step (plus the float rounding of lo + q * step, a few ulp of the
// coordinate) of the photon's, and the normal within the 8-bit octahedral error.
TEST(PhotonMap, HeaderHoldsCountAndFrameAndNodesTheirPhotons) {
  const std::vector<PhotonImpact> photons = MakePhotons(1000, Shape::kCube, 3);
  const Tree tree = Built(photons);
  EXPECT_EQ(tree.header.count, 1000u);
  EXPECT_EQ(tree.header.flags, 0u);
  PhotonFrame frame;
  EncodedMultiset(photons, &frame);
  EXPECT_EQ(std::memcmp(&tree.header.frame, &frame, sizeof frame), 0);
  for (int a = 0; a < 3; ++a) {
    float lo = INFINITY;
    for (const PhotonImpact& p : photons) lo = std::min(lo, p.position[a]);
    EXPECT_EQ(tree.header.frame.lo[a], lo) << "axis " << a;
    EXPECT_GT(tree.header.frame.step[a], 0.0f);
  }
  for (const PhotonImpact& p : photons) {
    const PhotonNode n = EncodeNode(frame, p);
    const Vec3f x = NodePosition(frame, n);
    for (int a = 0; a < 3; ++a) {
      const float bound = 0.5f * frame.step[a] + 4 * std::numeric_limits<float>::epsilon() * 2.0f;
      ASSERT_LE(std::fabs(x[a] - p.position[a]), bound) << "axis " << a;
    }
    const Vec3f n16 = DecodeOctahedral(p.normal), n8 = DecodeNodeNormal(n);
    ASSERT_GE(Dot(n16, n8), std::cos(0.0168f));
    ASSERT_EQ(n.bounce(), std::min(p.bounce, kNodeMaxBounce));
    ASSERT_EQ(std::memcmp(n.power, p.power, 4), 0);
  }
}

TEST(PhotonMap, SplitsAlongTheLargestExtent) {
  // The root of a set stretched along y splits on y; a set on the plane x = const never splits
  // on x while another axis has extent.
  std::mt19937_64 rng(5);
  std::vector<PhotonImpact> photons;
  for (int i = 0; i < 100; ++i) {
    photons.push_back(MakePhoton({float(i % 3) * 0.01f, float(i), float(i % 5) * 0.1f}, rng));
  }
  EXPECT_EQ(Built(photons).nodes[0].kd_axis(), 1);
  const Tree plane = Built(MakePhotons(1000, Shape::kPlaneX, 9));
  for (size_t i = 0; 2 * i + 1 < plane.size(); ++i) {
    // A subset may shrink to points equal in y and z too; only then may x be chosen.
    if (plane.nodes[i].kd_axis() == 0) {
      ASSERT_EQ(plane.nodes[2 * i + 1].q(1), plane.nodes[i].q(1)) << "node " << i;
    }
  }
}

TEST(PhotonMap, IndependentOfInputOrder) {
  for (Shape shape :
       {Shape::kCube, Shape::kAllEqual, Shape::kPlaneZ, Shape::kDuplicates, Shape::kIdentical}) {
    for (size_t n : {size_t(2), size_t(7), size_t(1000), size_t(100000)}) {
      std::vector<PhotonImpact> photons = MakePhotons(n, shape, n + 11);
      const Tree a = Built(photons);
      std::mt19937_64 rng(n);
      std::shuffle(photons.begin(), photons.end(), rng);
      for (PhotonImpact& p : photons) p.kd_axis = uint8_t(rng() % 4);
      const Tree b = Built(photons);
      ASSERT_EQ(std::memcmp(&a.header, &b.header, sizeof(a.header)), 0)
          << ShapeName(shape) << " n=" << n;
      ASSERT_EQ(std::memcmp(a.nodes.data(), b.nodes.data(), n * sizeof(PhotonNode)), 0)
          << ShapeName(shape) << " n=" << n;
      // Building again from the decoded nodes (what a rebuild of maps that consumed their
      // impacts does) gives the same tree.
      std::vector<PhotonImpact> decoded;
      for (const PhotonNode& node : a.nodes) decoded.push_back(DecodeNode(a.header.frame, node));
      const Tree c = Built(decoded);
      ASSERT_EQ(std::memcmp(&a.header, &c.header, sizeof(a.header)), 0);
      ASSERT_EQ(std::memcmp(a.nodes.data(), c.nodes.data(), n * sizeof(PhotonNode)), 0);
    }
  }
}

TEST(PhotonMap, ParallelBuildGivesTheSameBytes) {
  for (Shape shape : {Shape::kCube, Shape::kDuplicates}) {
    const std::vector<PhotonImpact> photons = MakePhotons(300000, shape, 77);
    const Tree serial = Built(photons, KdTreeBuild::kSerial);
    const Tree parallel = Built(photons, KdTreeBuild::kParallel);
    ASSERT_EQ(
        std::memcmp(serial.nodes.data(), parallel.nodes.data(), serial.size() * sizeof(PhotonNode)),
        0);
  }
}

TEST(PhotonMap, ReusedScratchGivesTheSameBytes) {
  HugePageBuffer scratch;
  for (size_t n : {size_t(100000), size_t(5), size_t(20000), size_t(1)}) {
    const std::vector<PhotonImpact> photons = MakePhotons(n, Shape::kCube, n + 3);
    const Tree with = Built(photons, KdTreeBuild::kSerial, &scratch);
    const Tree without = Built(photons);
    ASSERT_EQ(std::memcmp(with.nodes.data(), without.nodes.data(), n * sizeof(PhotonNode)), 0) << n;
  }
  EXPECT_GE(scratch.bytes(), 100000 * kKdBuildBytesPerPhoton);
}

// The pointer overload builds the bytes of the vector one, for any kd bytes on input, and leaves
// its input as it was; the overload that encodes over its input builds them too.
TEST(PhotonMap, BuildIntoCallersTreeGivesTheSameBytes) {
  HugePageBuffer scratch;
  for (Shape shape : {Shape::kCube, Shape::kDuplicates, Shape::kIdentical}) {
    for (size_t n : {size_t(1), size_t(3), size_t(1000), size_t(100000)}) {
      std::vector<PhotonImpact> photons = MakePhotons(n, shape, n + 5);
      std::mt19937_64 rng(n);
      for (PhotonImpact& p : photons) p.kd_axis = uint8_t(rng() % 256);
      const Tree expect = Built(photons);
      const std::vector<PhotonImpact> input = photons;
      std::vector<PhotonNode> tree(n);
      PhotonMapHeader header;
      BuildLeftBalancedKdTree(input.data(), n, tree.data(), &header, KdTreeBuild::kParallel,
                              &scratch);
      ASSERT_EQ(header.count, n);
      ASSERT_EQ(std::memcmp(tree.data(), expect.nodes.data(), n * sizeof(PhotonNode)), 0)
          << ShapeName(shape) << " n=" << n;
      ASSERT_EQ(std::memcmp(input.data(), photons.data(), n * sizeof(PhotonImpact)), 0);
      // Over the input: the same tree, with the photons' memory used for the encoded nodes.
      std::vector<PhotonImpact> consumed = photons;
      std::vector<PhotonNode> over(n);
      PhotonMapHeader over_header;
      BuildLeftBalancedKdTreeOverInput(consumed.data(), n, over.data(), &over_header,
                                       KdTreeBuild::kParallel, &scratch);
      ASSERT_EQ(std::memcmp(&over_header, &expect.header, sizeof over_header), 0);
      ASSERT_EQ(std::memcmp(over.data(), expect.nodes.data(), n * sizeof(PhotonNode)), 0)
          << ShapeName(shape) << " n=" << n;
    }
  }
}

// The in-place build (nodes encoded in the frame PhotonBounds gives, any order) leaves exactly
// the bytes of the separate build, for every shape, for sizes that cover every shape of the last
// level (perfect trees, one leaf past one, a level half full) and a parallel one.
TEST(PhotonMap, InPlaceBuildGivesTheSameBytes) {
  for (Shape shape :
       {Shape::kCube, Shape::kDuplicates, Shape::kIdentical, Shape::kPlaneZ, Shape::kLine}) {
    for (size_t n : {size_t(1), size_t(2), size_t(3), size_t(4), size_t(5), size_t(6), size_t(7),
                     size_t(8), size_t(15), size_t(16), size_t(100), size_t(1023), size_t(1536),
                     size_t(5000), size_t(200000)}) {
      std::vector<PhotonImpact> photons = MakePhotons(n, shape, n + 11);
      const Tree expect = Built(photons);
      PhotonBounds bounds;
      for (const PhotonImpact& p : photons) bounds.Add(p);
      const PhotonFrame frame = bounds.Frame();
      ASSERT_EQ(std::memcmp(&frame, &expect.header.frame, sizeof frame), 0);
      const NodeEncoder encoder(frame);
      std::vector<PhotonNode> nodes;
      for (const PhotonImpact& p : photons) {
        PhotonNode node = encoder.Encode(p);
        node.set_kd_axis(0);
        nodes.push_back(node);
      }
      std::shuffle(nodes.begin(), nodes.end(), std::mt19937_64(n));
      BuildLeftBalancedKdTreeInPlace(nodes.data(), n, frame,
                                     n > 100000 ? KdTreeBuild::kParallel : KdTreeBuild::kSerial);
      ASSERT_EQ(std::memcmp(nodes.data(), expect.nodes.data(), n * sizeof(PhotonNode)), 0)
          << ShapeName(shape) << " n=" << n;
    }
  }
}

TEST(PhotonMap, NearestEqualsBruteForceOnSmallSets) {
  for (size_t n : {size_t(1), size_t(2), size_t(3), size_t(7)}) {
    CheckQueries(Built(MakePhotons(n, Shape::kCube, n)), n, 6);
  }
}

TEST(PhotonMap, NearestEqualsBruteForceOnRandomSets) {
  CheckQueries(Built(MakePhotons(1000, Shape::kCube, 1000)), 1, 4);
  CheckQueries(Built(MakePhotons(100000, Shape::kCube, 100000)), 2, 1);
}

TEST(PhotonMap, NearestEqualsBruteForceOnDegenerateSets) {
  for (Shape shape :
       {Shape::kAllEqual, Shape::kPlaneZ, Shape::kPlaneX, Shape::kLine, Shape::kDuplicates}) {
    for (size_t n : {size_t(1), size_t(3), size_t(7), size_t(1000)}) {
      SCOPED_TRACE(ShapeName(shape));
      CheckQueries(Built(MakePhotons(n, shape, n + 5)), n, 2);
    }
  }
}

// A room with a million photons on one plane (a large floor lit from above): the tree stays a
// valid left-balanced kd-tree and its queries still equal brute force.
TEST(PhotonMap, MillionPhotonsOnOnePlane) {
  const Tree tree = Built(MakePhotons(1000000, Shape::kPlaneZ, 99));
  ASSERT_EQ(CheckKdTree(tree), "");
  CheckQueries(tree, 17, 1);
}

TEST(PhotonMap, FindsExactMatchesAtRadiusZero) {
  const Tree tree = Built(MakePhotons(1000, Shape::kDuplicates, 4));
  const PhotonMap map = tree.map();
  PhotonQuery q;
  q.position = tree.Position(17);
  q.max_radius = 0;
  q.k = 2000;
  q.min_normal_cos = -1;
  std::vector<FoundPhoton> found(q.k);
  float r2;
  const size_t n = map.FindNearest(q, found.data(), &r2);
  size_t expect = 0;
  for (size_t i = 0; i < tree.size(); ++i) {
    expect += tree.nodes[i].q(0) == tree.nodes[17].q(0) &&
              tree.nodes[i].q(1) == tree.nodes[17].q(1) &&
              tree.nodes[i].q(2) == tree.nodes[17].q(2);
  }
  EXPECT_EQ(n, expect);
  EXPECT_GT(n, 100u);
  EXPECT_EQ(r2, 0.0f);
}

TEST(PhotonMap, NormalFilterRejectsTheOtherSideOfAWall) {
  // A thin wall: photons on both faces, 1 cm apart, normals facing away from each other.
  std::mt19937_64 rng(8);
  std::vector<PhotonImpact> photons;
  for (int i = 0; i < 200; ++i) {
    const float y = float(i % 20) * 0.01f, z = float(i / 20) * 0.01f;
    PhotonImpact a = MakePhoton({0.0f, y, z}, rng);
    EncodeOctahedral({-1, 0, 0}, a.normal);
    PhotonImpact b = MakePhoton({0.01f, y, z}, rng);
    EncodeOctahedral({1, 0, 0}, b.normal);
    photons.push_back(a);
    photons.push_back(b);
  }
  const Tree tree = Built(photons);
  const PhotonMap map = tree.map();
  PhotonQuery q;
  q.position = {0.01f, 0.1f, 0.05f};
  q.normal = {1, 0, 0};
  q.max_radius = 1.0f;
  q.k = 50;
  FoundPhoton found[50];
  float r2;
  ASSERT_EQ(map.FindNearest(q, found, &r2), 50u);
  // The face at x = 0.01 is the frame's top in x.
  for (const FoundPhoton& f : found) EXPECT_EQ(tree.nodes[f.index].q(0), kNodeCoordMax);
}

}  // namespace
}  // namespace cellar
