// Private to render/: what one room visit of a render traces. BatchTracer shades a batch of rays
// (camera samples, and rays queued by other rooms' visits) in one loaded room: mirror bounces,
// portal crossings into other rooms' queues, shadow rays to sampled lights, photon-map estimates
// (through portals, render/portal_gather.h) or final gathering; each thread's results go to its
// ThreadScratch and to the fixed-point PixelSums, so the image does not depend on the order of
// threads and visits. RenderRun (renderer.cc) schedules the visits and stores the queues.
#pragma once

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "accel/portal_entry.h"
#include "accel/room_accel.h"
#include "accel/room_cache.h"
#include "base/math.h"
#include "base/mix.h"
#include "render/camera.h"
#include "render/light_sampler.h"
#include "render/photon_map.h"
#include "render/portal_gather.h"
#include "render/renderer.h"
#include "render/room_lights.h"

namespace cellar::render_detail {


// Rays per stored block: 4096 * 64 bytes = 256 KiB, beyond LMDB's inline size, so full blocks
// sit on 8-byte aligned overflow pages and are read in place.
constexpr size_t kRayBlockRays = 4096;

// Pixel sums are 64-bit fixed point with 28 fraction bits: resolution 4e-9 W/m^2/sr, range
// 3e10. Integer addition is associative, so the sums do not depend on the order in which
// threads and room visits add to them. One contribution is clamped to kMaxContribution.
constexpr double kFixedScale = double(1 << 28);
constexpr float kMaxContribution = 1e7f;

// --- Counter-based random numbers ----------------------------------------------------------------

inline uint64_t HashKey(uint64_t a, uint64_t b, uint64_t c, uint64_t d) {
  return SplitMix64Next(a ^ SplitMix64Next(b ^ SplitMix64Next(c ^ SplitMix64Next(d))));
}
inline float UnitFloat(uint64_t bits) { return float(bits >> 40) * 0x1p-24f; }  // [0, 1)

enum Stream : uint64_t { kJitterStream = 0x6a, kGatherStream = 0x3b };  // lights: light_sampler.h

// The random stream of a camera-ray segment: a hash of its pixel and its direction's bits. The
// direction is a pure function of (seed, pixel, sample, mirror bounces) and a portal crossing
// copies it unchanged, so the numbers drawn at a hit are the same whether or not the ray crossed
// a portal on the way (QueuedRay has no sample field to key on; two segments of one path never
// share a direction, and two samples of one pixel share one with probability ~2^-48).
inline uint64_t SegmentKey(uint64_t seed, uint32_t pixel, Vec3f d) {
  const uint64_t xy = (uint64_t(std::bit_cast<uint32_t>(d.x)) << 32) | std::bit_cast<uint32_t>(d.y);
  return HashKey(seed, pixel, xy, std::bit_cast<uint32_t>(d.z));
}

// --- Per-render state
// ------------------------------------------------------------------------------

// The rays one thread queued for one neighbour during a batch.
struct NeighbourQueue {
  uint32_t room = 0;
  std::vector<QueuedRay> rays;
};

// Reused from batch to batch: no allocation per ray.
struct ThreadScratch {
  PortalGather gather;
  std::vector<FoundPhoton> caustic_found;  // CausticBandwidth and CausticIrradiance
  std::vector<NeighbourQueue> queues;
  uint64_t camera_rays = 0;
  uint64_t shadow_rays = 0;
  uint64_t queued = 0;
  uint64_t indirect_gathers = 0;
  uint64_t caustic_gathers = 0;
  uint64_t gather_rays = 0;
  uint64_t reported_neighbour_queries = 0;  // of gather.neighbour_queries(), in the summary

  std::vector<QueuedRay>& QueueFor(uint32_t room) {
    for (NeighbourQueue& q : queues) {
      if (q.room == room) return q.rays;
    }
    queues.push_back(NeighbourQueue{room, {}});
    return queues.back().rays;
  }
};

class PixelSums {
 public:
  explicit PixelSums(size_t pixels) : sums_(3 * pixels, 0) {}

  // Thread-safe. Non-finite and non-positive components are dropped (radiance is never negative).
  void Add(uint32_t pixel, Vec3f value) {
    for (int k = 0; k < 3; ++k) {
      const float v = value[k];
      if (!(v > 0)) continue;  // also drops NaN
      const int64_t fixed = std::llround(double(std::min(v, kMaxContribution)) * kFixedScale);
      std::atomic_ref<int64_t>(sums_[3 * size_t(pixel) + k])
          .fetch_add(fixed, std::memory_order_relaxed);
    }
  }
  double Get(size_t i) const { return double(sums_[i]) / kFixedScale; }

 private:
  std::vector<int64_t> sums_;
};

// Everything of one room that a batch traces against. The room, its BVH and its lights live for
// the whole visit; the photon map view only for one batch's read transaction.
struct LoadedRoom {
  std::shared_ptr<const LoadedRoomGeometry> geometry;  // room and accel, maybe from the cache
  LightSampler lights;  // the room's lights and how a hit picks among them
  PhotonMap photons;
  PhotonMap caustics;  // empty when the room has no caustic map
  // The rooms behind its portals (through_portals), their maps viewed for one batch.
  std::vector<PortalNeighbour> neighbours;
  bool any_caustics = false;  // the room or a neighbour has a caustic map (this batch)
  bool any_photons = false;   // the room or a neighbour has a global map (this batch)
  // precomputed_irradiance: the irradiance (W/m^2, every bounce, caustics included) at each
  // photon of `photons`, by node index, computed the first time a gather ray lands nearest to
  // the photon (a pure function of the photon, so whichever thread computes it stores the same
  // value); state 0 not computed, 1 being stored, 2 stored. Allocated at the visit's first batch.
  // Lazily: a room holds several photons per surface spot a camera sees, and precomputing every
  // one took most of a final-gather render (docs/accuracy.md).
  std::unique_ptr<Vec3f[]> photon_irradiance;
  std::unique_ptr<std::atomic<uint8_t>[]> irradiance_state;
  // Each caustic photon's bandwidth (render/portal_gather.h, CausticBandwidth), by node index;
  // computed at the visit's first batch.
  std::vector<float> caustic_bandwidth;
  // Per-render flags by building-wide light id, covering every id of `lights`: set (relaxed,
  // always to 1) when a hit casts a shadow ray to the light, for RenderSummary::lights_sampled.
  uint8_t* light_sampled = nullptr;
  // The global map holds a photon reflected at least once: without one the indirect estimate is
  // zero everywhere in the room and is not made. Set at the visit's first batch.
  bool indirect_photons = false;
};

// DecodeRgbe as a table lookup: mantissa times rgbe_scale[exponent]. The estimate decodes k
// photons per camera hit, and std::ldexp per photon showed in profiles.
class RgbeScale {
 public:
  static const RgbeScale& Get() {
    static const RgbeScale table;
    return table;
  }
  float operator[](uint8_t exponent) const { return scale_[exponent]; }

 private:
  RgbeScale() {
    for (int e = 0; e < 256; ++e) {
      const uint8_t probe[4] = {1, 0, 0, uint8_t(e)};
      scale_[e] = DecodeRgbe(probe).x;  // the schema's decoder defines the values
    }
  }
  float scale_[256];
};

// Caustic photons an estimate weighs at most (CausticIrradiance's cap).
inline uint32_t CausticCap(const RenderOptions& o) { return cellar::CausticCap(o.caustic_k_nearest); }

// Traces the rays of one batch in one room. Const after construction; one instance is shared by
// every thread of the batch, each with its own ThreadScratch.
class BatchTracer {
 public:
  BatchTracer(const LoadedRoom& room, const RenderOptions& options, const CameraFrame& camera,
              PixelSums* sums)
      : r_(room), opt_(options), cam_(camera), sums_(sums) {}

  // Camera sample `index` of the image (pixel = index / spp), from the eye.
  void TraceCameraSample(uint64_t index, ThreadScratch* s) const {
    const uint32_t pixel = uint32_t(index / uint64_t(opt_.spp));
    const uint32_t sample = uint32_t(index % uint64_t(opt_.spp));
    const uint32_t px = pixel % uint32_t(opt_.width), py = pixel / uint32_t(opt_.width);
    const uint64_t jitter = HashKey(opt_.seed, pixel, sample, kJitterStream);
    const float jx = UnitFloat(jitter), jy = UnitFloat(SplitMix64Next(jitter));
    const float sx = (2.0f * (float(px) + jx) / float(opt_.width) - 1.0f) * cam_.aspect;
    const float sy = 1.0f - 2.0f * (float(py) + jy) / float(opt_.height);
    Vec3f o, d;
    CameraRay(cam_, sx, sy, &o, &d);
    TraceCamera(o, d, 0.0f, Vec3f{1, 1, 1}, pixel, 0, s);
  }

  // The irradiance at photon i of the room's global map, from every photon
  // (precomputed_irradiance).
  Vec3f PhotonIrradiance(size_t i, ThreadScratch* s) const {
    const PhotonNode& p = r_.photons.nodes()[i];
    const Vec3f x = r_.photons.Position(i);
    const Vec3f n = NodeHasNormal(p) ? DecodeNodeNormal(p) : -DecodeDirection(p.theta, p.phi);
    Vec3f e = Irradiance(r_.photons, PortalGather::Maps::kGlobal, x, n, opt_.k_nearest,
                         opt_.max_radius, s);
    if (r_.any_caustics) e += CausticEstimate(x, n, s);
    return e;
  }

  // A ray that entered this room through a portal.
  void TraceQueued(const QueuedRay& q, ThreadScratch* s) const {
    const Room& room = r_.geometry->room;
    const Vec3d local = Vec3d{q.origin[0], q.origin[1], q.origin[2]} - room.origin;
    const Vec3f d{q.direction[0], q.direction[1], q.direction[2]};
    const Vec3f w{q.weight[0], q.weight[1], q.weight[2]};
    // The ray starts inside this room, the portal behind it, and skips nothing (t_near 0): from
    // the crossing point itself, rounded (it may lie below the floor under a door or beyond the
    // portal's edge) and with kSurfaceEpsilon skipped, a camera ray crossing just above a
    // threshold missed the floor and came back black, and a shadow ray passed under the floor.
    if (q.kind == uint16_t(RayKind::kGather)) {
      const Vec3f o = PortalEntryOnRay(room, q.from_room, local, d, kSurfaceEpsilon);
      TraceGather(o, d, 0.0f, w, q.pixel, q.depth, s);
    } else if (q.kind == uint16_t(RayKind::kShadow)) {
      // Its light lies t_max along d from the crossing point: the segment loses what the start
      // moved along d.
      const Vec3f o = PortalEntryPoint(room, q.from_room, local, d, kSurfaceEpsilon);
      TraceShadow(o, d, q.t_max - Dot(o - local.ToFloat(), d), w, q.pixel, q.depth, s);
    } else {
      // On its own line where it can be, so that the room seen through a portal is the room
      // seen through an opening (PortalEntryOnRay).
      const Vec3f o = PortalEntryOnRay(room, q.from_room, local, d, kSurfaceEpsilon);
      TraceCamera(o, d, 0.0f, w, q.pixel, q.depth, s);
    }
  }

 private:
  void Queue(uint32_t neighbour, Vec3f local_point, Vec3f d, Vec3f w, uint32_t pixel, float t_max,
             RayKind kind, uint32_t depth, ThreadScratch* s) const {
    const Vec3d world = r_.geometry->room.origin + Vec3d(local_point);
    QueuedRay q;
    q.origin[0] = world.x;
    q.origin[1] = world.y;
    q.origin[2] = world.z;
    q.direction[0] = d.x;
    q.direction[1] = d.y;
    q.direction[2] = d.z;
    q.weight[0] = w.x;
    q.weight[1] = w.y;
    q.weight[2] = w.z;
    q.pixel = pixel;
    q.t_max = t_max;
    q.kind = uint16_t(kind);
    q.depth = uint16_t(depth);
    q.from_room = r_.geometry->room.id;
    s->QueueFor(neighbour).push_back(q);
    ++s->queued;
  }

  // Follows a ray of `kind` inside this room: mirrors reflect it in place, a portal queues it for
  // the room behind, and at a diffuse surface at(x, n, d, m, w, depth) ends it. `*count` counts
  // its segments.
  template <typename AtDiffuse>
  void FollowRay(RayKind kind, uint64_t* count, Vec3f o, Vec3f d, float t_near, Vec3f w,
                 uint32_t pixel, uint32_t depth, ThreadScratch* s, const AtDiffuse& at) const {
    for (;;) {
      ++*count;
      const std::optional<RayHit> hit = r_.geometry->accel->Intersect(o, d, t_near, INFINITY);
      if (!hit) return;  // left the geometry: black
      const Vec3f x = o + d * hit->t;
      const uint16_t material = r_.geometry->room.triangle_material[hit->triangle];
      if (material == kPortalMaterial) {
        const int portal = r_.geometry->room.PortalOfTriangle(hit->triangle);
        if (portal < 0 || depth >= opt_.max_depth) return;
        Queue(r_.geometry->room.portals[portal].neighbour, x, d, w, pixel, INFINITY, kind,
              depth + 1, s);
        return;
      }
      const Material& m = r_.geometry->room.materials[material];
      // Embree's normal faces either way; shade the side the ray arrives on.
      const Vec3f n = Dot(hit->normal, d) > 0 ? -hit->normal : hit->normal;
      if (m.kind == MaterialKind::kMirror) {
        if (depth >= opt_.max_depth) return;
        w *= m.albedo;
        if (!(MaxComponent(w) > 0)) return;
        d = Normalize(d - n * (2.0f * Dot(d, n)));
        o = x;
        t_near = kSurfaceEpsilon;
        ++depth;
        continue;
      }
      at(x, n, d, m, w, depth);
      return;
    }
  }

  // A camera path: shaded where it meets a diffuse surface.
  void TraceCamera(Vec3f o, Vec3f d, float t_near, Vec3f w, uint32_t pixel, uint32_t depth,
                   ThreadScratch* s) const {
    FollowRay(RayKind::kCamera, &s->camera_rays, o, d, t_near, w, pixel, depth, s,
              [&](Vec3f x, Vec3f n, Vec3f dir, const Material& m, Vec3f weight, uint32_t at_depth) {
                ShadeDiffuse(x, n, dir, m, weight, pixel, at_depth, s);
              });
  }

  // A final-gather ray: at a diffuse surface, the photon maps' reflected radiance (every bounce,
  // caustics included) times its weight.
  void TraceGather(Vec3f o, Vec3f d, float t_near, Vec3f w, uint32_t pixel, uint32_t depth,
                   ThreadScratch* s) const {
    FollowRay(RayKind::kGather, &s->gather_rays, o, d, t_near, w, pixel, depth, s,
              [&](Vec3f x, Vec3f n, Vec3f, const Material& m, Vec3f weight, uint32_t) {
                GatherAt(x, n, m, weight, pixel, s);
              });
  }

  // Where a gather ray meets a diffuse surface: its radiance from the photon maps.
  void GatherAt(Vec3f x, Vec3f n, const Material& m, Vec3f w, uint32_t pixel,
                ThreadScratch* s) const {
    if (!(MaxComponent(m.albedo) > 0)) return;
    const Vec3f brdf_w = w * m.albedo / kPiF;
    if (r_.photon_irradiance) {
      PhotonQuery q;
      q.position = x;
      q.normal = n;
      q.max_radius = opt_.max_radius;
      q.k = 1;
      q.min_normal_cos = 0.5f;
      FoundPhoton nearest;
      float radius2 = 0;
      if (r_.photons.FindNearest(q, &nearest, &radius2) == 1) {
        sums_->Add(pixel, brdf_w * NearestIrradiance(nearest.index, s));
        return;
      }
    }
    if (r_.any_photons) {
      Estimate(r_.photons, PortalGather::Maps::kGlobal, x, n, opt_.k_nearest, opt_.max_radius, 0,
               brdf_w, pixel, s);
    }
    if (r_.any_caustics) sums_->Add(pixel, brdf_w * CausticEstimate(x, n, s));
  }

  void ShadeDiffuse(Vec3f x, Vec3f n, Vec3f d, const Material& m, Vec3f w, uint32_t pixel,
                    uint32_t depth, ThreadScratch* s) const {
    if (opt_.direct) sums_->Add(pixel, w * m.emission);
    if (!(MaxComponent(m.albedo) > 0)) return;  // a light panel: nothing is reflected
    const Vec3f brdf_w = w * m.albedo / kPiF;   // throughput times f_r
    if (opt_.direct) {
      r_.lights.Sample(x, n, SegmentKey(opt_.seed, pixel, d), [&](Vec3f wi, float dist, Vec3f l,
                                                                  const ShadingLight& light) {
        const Vec3f contribution = brdf_w * l;
        if (!(MaxComponent(contribution) > 0)) return;
        // Read first: the flag's cache line is written once per light and render, not per ray.
        std::atomic_ref<uint8_t> sampled(r_.light_sampled[light.id]);
        if (!sampled.load(std::memory_order_relaxed)) sampled.store(1, std::memory_order_relaxed);
        // Stop short of the light so that a rect light's own panel does not occlude it.
        const float t_max = dist * (1.0f - 1e-4f) - 1e-4f;
        if (t_max <= kSurfaceEpsilon) {
          sums_->Add(pixel, contribution);
          return;
        }
        TraceShadowFrom(x, wi, kSurfaceEpsilon, t_max, contribution, pixel, 0, s);
      });
    }
    if (opt_.indirect && opt_.final_gather_rays > 0) {
      // Cosine-distributed about n: E = pi / N sum L, so each ray carries brdf_w pi / N.
      const uint32_t rays = opt_.final_gather_rays;
      const Vec3f gw = brdf_w * (kPiF / float(rays));
      const uint64_t key = HashKey(SegmentKey(opt_.seed, pixel, d), kGatherStream, 0, 0);
      const uint32_t m_side = uint32_t(std::sqrt(double(rays)));
      Vec3f t, b;
      OrthonormalBasis(n, &t, &b);
      for (uint32_t j = 0; j < rays; ++j) {
        const uint64_t h = SplitMix64Next(key ^ (uint64_t(j) * kSplitMix64Gamma));
        float u1 = UnitFloat(h), u2 = UnitFloat(SplitMix64Next(h));
        if (j < m_side * m_side) {  // stratified over an m x m grid, then the rest at random
          u1 = (float(j % m_side) + u1) / float(m_side);
          u2 = (float(j / m_side) + u2) / float(m_side);
        }
        const float rr = std::sqrt(u1), phi = 2.0f * kPiF * u2;
        const Vec3f dir = Normalize(t * (rr * std::cos(phi)) + b * (rr * std::sin(phi)) +
                                    n * std::sqrt(std::max(0.0f, 1.0f - u1)));
        TraceGather(x, dir, kSurfaceEpsilon, gw, pixel, depth, s);
      }
    } else if (opt_.indirect && r_.indirect_photons) {
      ++s->indirect_gathers;
      // bounce-0 photons are direct light, counted by the shadow rays
      Estimate(r_.photons, PortalGather::Maps::kGlobal, x, n, opt_.k_nearest, opt_.max_radius, 1,
               brdf_w, pixel, s);
    }
    if (opt_.indirect && r_.any_caustics) {
      ++s->caustic_gathers;
      sums_->Add(pixel, brdf_w * CausticEstimate(x, n, s));
    }
  }

  // Jensen's constant-kernel estimate: the flux of the k nearest accepted photons over the disc
  // that holds them, times the BRDF (in brdf_w); near a portal with the neighbour's photons the
  // portal lets x see (render/portal_gather.h).
  void Estimate(const PhotonMap& map, PortalGather::Maps maps, Vec3f x, Vec3f n, uint32_t k,
                float max_radius, uint8_t min_bounce, Vec3f brdf_w, uint32_t pixel,
                ThreadScratch* s) const {
    PhotonQuery q;
    q.position = x;
    q.normal = n;
    q.max_radius = max_radius;
    q.k = k;
    q.min_bounce = min_bounce;
    q.min_normal_cos = 0.5f;
    float radius2 = 0;
    const size_t found = s->gather.Find(map, r_.neighbours, maps, q, &radius2);
    if (found > 0 && radius2 > 0) {
      Vec3f flux{0, 0, 0};
      const GatheredPhoton* photons = s->gather.found();
      for (size_t i = 0; i < found; ++i) {
        const uint8_t* rgbe = photons[i].photon->power;
        flux += Vec3f{float(rgbe[0]), float(rgbe[1]), float(rgbe[2])} * rgbe_scale_[rgbe[3]];
      }
      sums_->Add(pixel, brdf_w * flux / (kPiF * radius2));
    }
  }

  // The precomputed irradiance of photon i, computed and stored on first use.
  Vec3f NearestIrradiance(uint32_t i, ThreadScratch* s) const {
    std::atomic<uint8_t>& state = r_.irradiance_state[i];
    if (state.load(std::memory_order_acquire) == 2) return r_.photon_irradiance[i];
    const Vec3f e = PhotonIrradiance(i, s);
    uint8_t expected = 0;
    if (state.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) {
      r_.photon_irradiance[i] = e;
      state.store(2, std::memory_order_release);
    }
    return e;
  }

  // The caustic map's irradiance at x: the sample-point estimate of render/portal_gather.h.
  Vec3f CausticEstimate(Vec3f x, Vec3f n, ThreadScratch* s) const {
    return CausticIrradiance(r_.caustics, r_.caustic_bandwidth.data(), opt_.caustic_max_radius,
                             CausticCap(opt_), x, n, s->caustic_found.data());
  }

  // The constant-kernel irradiance estimate of every photon (bounce >= 0) at x.
  Vec3f Irradiance(const PhotonMap& map, PortalGather::Maps maps, Vec3f x, Vec3f n, uint32_t k,
                   float max_radius, ThreadScratch* s) const {
    PhotonQuery q;
    q.position = x;
    q.normal = n;
    q.max_radius = max_radius;
    q.k = k;
    q.min_bounce = 0;
    q.min_normal_cos = 0.5f;
    float radius2 = 0;
    const size_t found = s->gather.Find(map, r_.neighbours, maps, q, &radius2);
    if (found == 0 || !(radius2 > 0)) return {0, 0, 0};
    Vec3f flux{0, 0, 0};
    const GatheredPhoton* photons = s->gather.found();
    for (size_t i = 0; i < found; ++i) {
      const uint8_t* rgbe = photons[i].photon->power;
      flux += Vec3f{float(rgbe[0]), float(rgbe[1]), float(rgbe[2])} * rgbe_scale_[rgbe[3]];
    }
    return flux / (kPiF * radius2);
  }

  // A shadow ray towards a light `t_max` away (short of it), from a surface point (t_near =
  // kSurfaceEpsilon, past the surface it leaves) or from a portal's entry point (t_near = 0).
  void TraceShadowFrom(Vec3f o, Vec3f d, float t_near, float t_max, Vec3f w, uint32_t pixel,
                       uint32_t crossings, ThreadScratch* s) const {
    ++s->shadow_rays;
    // Most shadow rays are unoccluded: try the cheaper any-hit query first.
    if (!r_.geometry->accel->Occluded(o, d, t_near, t_max)) {
      sums_->Add(pixel, w);
      return;
    }
    const std::optional<RayHit> hit = r_.geometry->accel->Intersect(o, d, t_near, t_max);
    if (!hit) {  // Occluded and Intersect disagree only at a grazing edge
      sums_->Add(pixel, w);
      return;
    }
    if (r_.geometry->room.triangle_material[hit->triangle] != kPortalMaterial) return;  // in shadow
    const int portal = r_.geometry->room.PortalOfTriangle(hit->triangle);
    if (portal < 0) return;
    const float remaining = t_max - hit->t;
    if (remaining <= kSurfaceEpsilon) {  // the light sits on the portal
      sums_->Add(pixel, w);
      return;
    }
    if (crossings >= kMaxShadowCrossings) return;
    Queue(r_.geometry->room.portals[portal].neighbour, o + d * hit->t, d, w, pixel, remaining,
          RayKind::kShadow, crossings + 1, s);
  }

  // A shadow ray that entered through a portal, from its entry point: the rest of its segment.
  void TraceShadow(Vec3f o, Vec3f d, float t_max, Vec3f w, uint32_t pixel, uint32_t crossings,
                   ThreadScratch* s) const {
    if (!(t_max > kSurfaceEpsilon)) {  // the light sits on the portal
      sums_->Add(pixel, w);
      return;
    }
    TraceShadowFrom(o, d, 0.0f, t_max, w, pixel, crossings, s);
  }

  const LoadedRoom& r_;
  const RenderOptions& opt_;
  const CameraFrame& cam_;
  PixelSums* sums_;
  const RgbeScale& rgbe_scale_ = RgbeScale::Get();
};

}  // namespace cellar::render_detail
