#include "render/portal_gather.h"

#include <algorithm>
#include <cmath>

#include "base/math.h"

namespace cellar {
namespace {

float BoxDistance2(const Bounds3f& b, Vec3f p) {
  float d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const float d = std::max(std::max(b.lo[a] - p[a], 0.0f), p[a] - b.hi[a]);
    d2 += d * d;
  }
  return d2;
}

}  // namespace

Status ReadPortalNeighbours(const Transaction& txn, const BuildingTables& t, const Room& room,
                            std::map<uint32_t, Vec3d>* origins, ValidatedRooms* validated,
                            std::vector<PortalNeighbour>* neighbours) {
  neighbours->clear();
  (*origins)[room.id] = room.origin;
  for (const Portal& portal : room.portals) {
    if (portal.neighbour == room.id) continue;
    auto it = origins->find(portal.neighbour);
    if (it == origins->end()) {
      Room other;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, t, portal.neighbour, &other, validated));
      it = origins->emplace(portal.neighbour, other.origin).first;
    }
    PortalNeighbour* n = nullptr;
    for (PortalNeighbour& e : *neighbours) {
      if (e.room == portal.neighbour) n = &e;
    }
    if (!n) {
      neighbours->emplace_back();
      n = &neighbours->back();
      n->room = portal.neighbour;
      n->offset = (room.origin - it->second).ToFloat();
    }
    for (uint32_t i = 0; i < portal.triangle_count; ++i) {
      const Triangle& tri = room.triangles[portal.first_triangle + i];
      for (uint32_t v : tri.v) {
        n->triangles.push_back(room.vertices[v]);
        n->bounds.Extend(room.vertices[v]);
      }
    }
  }
  return Status::OK();
}

Status ViewNeighbourMaps(const Transaction& txn, const BuildingTables& t,
                         std::vector<PortalNeighbour>* neighbours,
                         std::deque<PhotonMapMemory>* fallbacks) {
  for (PortalNeighbour& n : *neighbours) {
    PhotonMapView view;
    fallbacks->emplace_back();
    Status s = ReadPhotonMap(txn, t, n.room, &fallbacks->back(), &view);
    if (s.IsNotFound()) {
      n.map = PhotonMap();
    } else {
      CELLAR_RETURN_IF_ERROR(s);
      n.map = PhotonMap(view);
    }
    fallbacks->emplace_back();
    s = ReadCausticMap(txn, t, n.room, &fallbacks->back(), &view);
    if (s.IsNotFound()) {
      n.caustics = PhotonMap();
    } else {
      CELLAR_RETURN_IF_ERROR(s);
      n.caustics = PhotonMap(view);
    }
  }
  return Status::OK();
}

void ForgetNeighbourMaps(std::vector<PortalNeighbour>* neighbours) {
  for (PortalNeighbour& n : *neighbours) {
    n.map = PhotonMap();
    n.caustics = PhotonMap();
  }
}

bool SegmentCrossesTriangle(Vec3f a, Vec3f b, Vec3f v0, Vec3f v1, Vec3f v2) {
  const Vec3f d = b - a;
  const Vec3f e1 = v1 - v0, e2 = v2 - v0;
  const Vec3f p = Cross(d, e2);
  const float det = Dot(e1, p);
  if (std::fabs(det) < 1e-12f) return false;  // parallel to the triangle's plane
  const float inv = 1.0f / det;
  const Vec3f s = a - v0;
  const float u = Dot(s, p) * inv;
  if (u < 0 || u > 1) return false;
  const Vec3f q = Cross(s, e1);
  const float v = Dot(d, q) * inv;
  if (v < 0 || u + v > 1) return false;
  const float t = Dot(e2, q) * inv;
  return t >= 0 && t <= 1;
}

void PortalGather::Reserve(uint32_t k, uint32_t max_neighbours) {
  max_neighbours_ = max_neighbours;
  if (own_.size() < k) own_.resize(k);
  if (other_.size() < k) other_.resize(k);
  merged_.reserve(size_t(k) * (1 + size_t(max_neighbours)));
}

size_t PortalGather::Find(const PhotonMap& own, const std::vector<PortalNeighbour>& neighbours,
                          Maps maps, const PhotonQuery& q, float* radius2) {
  merged_.clear();
  float bound2 = q.max_radius * q.max_radius;
  size_t n0 = 0;
  if (own.size() > 0) n0 = own.FindNearest(q, own_.data(), &bound2);
  const PhotonNode* own_nodes = own.nodes();
  for (size_t i = 0; i < n0; ++i) {
    merged_.push_back({&own_nodes[own_[i].index], own_[i].distance2});
  }
  const float own_bound2 = bound2;
  bool gathered = false;
  uint32_t used = 0;
  const Vec3f lift = q.normal * kPortalLift;
  const Vec3f a = q.position + lift;
  for (const PortalNeighbour& nb : neighbours) {
    const PhotonMap& m = maps == Maps::kGlobal ? nb.map : nb.caustics;
    if (m.size() == 0 || BoxDistance2(nb.bounds, q.position) > bound2) continue;
    if (used >= max_neighbours_) {
      ++skipped_neighbours_;
      continue;
    }
    ++used;
    ++neighbour_queries_;
    PhotonQuery nq = q;
    nq.position = q.position + nb.offset;
    nq.max_radius = std::sqrt(bound2);
    float nr2 = 0;
    const size_t n = m.FindNearest(nq, other_.data(), &nr2);
    const PhotonNode* nodes = m.nodes();
    bool rejected = false;
    for (size_t i = 0; i < n; ++i) {
      const PhotonNode& p = nodes[other_[i].index];
      const Vec3f b = m.Position(other_[i].index) - nb.offset + lift;
      bool visible = false;
      for (size_t t = 0; t + 2 < nb.triangles.size() && !visible; t += 3) {
        visible =
            SegmentCrossesTriangle(a, b, nb.triangles[t], nb.triangles[t + 1], nb.triangles[t + 2]);
      }
      if (visible && other_[i].distance2 <= bound2) {
        merged_.push_back({&p, other_[i].distance2});
        gathered = true;
        ++neighbour_photons_;
      } else {
        rejected = true;
      }
    }
    // Photons of this neighbour beyond its k-th are unknown: what lies farther is not exact.
    if (n == q.k && rejected) bound2 = std::min(bound2, nr2);
  }
  if (!gathered) {  // the room's own estimate, as PhotonMap::FindNearest gives it
    *radius2 = own_bound2;
    if (bound2 < own_bound2) {  // a full neighbour of invisible photons bounded the disc
      merged_.erase(std::remove_if(merged_.begin(), merged_.end(),
                                   [&](const GatheredPhoton& g) { return g.distance2 > bound2; }),
                    merged_.end());
      *radius2 = bound2;
    }
    return merged_.size();
  }
  merged_.erase(std::remove_if(merged_.begin(), merged_.end(),
                               [&](const GatheredPhoton& g) { return g.distance2 > bound2; }),
                merged_.end());
  if (merged_.size() >= q.k) {
    auto before = [](const GatheredPhoton& x, const GatheredPhoton& y) {
      return x.distance2 < y.distance2 || (x.distance2 == y.distance2 && x.photon < y.photon);
    };
    std::nth_element(merged_.begin(), merged_.begin() + (q.k - 1), merged_.end(), before);
    merged_.resize(q.k);
    float r2 = 0;
    for (const GatheredPhoton& g : merged_) r2 = std::max(r2, g.distance2);
    *radius2 = r2;
  } else {
    *radius2 = bound2;
  }
  return merged_.size();
}

Irradiance EstimateThroughPortals(PortalGather* gather, const IrradianceOptions& options,
                                  const PhotonMap& own,
                                  const std::vector<PortalNeighbour>& neighbours,
                                  PortalGather::Maps maps, Vec3f position, Vec3f normal) {
  Irradiance e;
  PhotonQuery q;
  q.position = position;
  q.normal = normal;
  q.max_radius = options.max_radius;
  q.k = options.k;
  q.min_bounce = 0;
  q.min_normal_cos = options.min_normal_cos;
  float radius2 = 0;
  const size_t n = gather->Find(own, neighbours, maps, q, &radius2);
  e.photons = uint32_t(n);
  e.radius = std::sqrt(radius2);
  if (n == 0 || !(radius2 > 0)) return e;
  const GatheredPhoton* found = gather->found();
  for (size_t i = 0; i < n; ++i) {
    AddPhotonPower(*found[i].photon, IrradianceKernel(options.filter, found[i].distance2, radius2),
                   &e);
  }
  e.total = e.direct + e.indirect;
  return e;
}

float CausticBandwidth(const PhotonMap& caustics, size_t i, uint32_t m, float max_h,
                       FoundPhoton* scratch) {
  const PhotonNode& p = caustics.nodes()[i];
  PhotonQuery q;
  q.position = caustics.Position(i);
  q.normal = NodeHasNormal(p) ? DecodeNodeNormal(p) : -DecodeDirection(p.theta, p.phi);
  q.max_radius = max_h;
  q.k = m + 1;  // itself, at distance 0, and m others
  q.min_normal_cos = 0.5f;
  float radius2 = 0;
  caustics.FindNearest(q, scratch, &radius2);
  return std::min(max_h, std::sqrt(radius2));
}

Vec3f CausticIrradiance(const PhotonMap& caustics, const float* h, float max_h, uint32_t cap,
                        Vec3f x, Vec3f n, FoundPhoton* scratch) {
  PhotonQuery q;
  q.position = x;
  q.normal = n;
  q.max_radius = max_h;
  q.k = cap;
  q.min_normal_cos = 0.5f;
  float radius2 = 0;
  const size_t found = caustics.FindNearest(q, scratch, &radius2);
  Vec3f e{0, 0, 0};
  const PhotonNode* nodes = caustics.nodes();
  for (size_t j = 0; j < found; ++j) {
    const float hi = h[scratch[j].index];
    const float h2 = hi * hi;
    if (!(scratch[j].distance2 < h2)) continue;
    const float w = 2.0f * (1.0f - scratch[j].distance2 / h2) / (kPiF * h2);
    e += DecodeRgbe(nodes[scratch[j].index].power) * w;
  }
  return e;
}

}  // namespace cellar
