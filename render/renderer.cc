#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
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
#include "render/photon_map.h"
#include "render/room_lights.h"

namespace cellar {
namespace {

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

enum Stream : uint64_t { kJitterStream = 0x6a, kLightStream = 0x1c };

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

// A light placed in the frame of the room being shaded.
struct ShadingLight {
  uint32_t id = 0;  // building-wide: the random stream of its samples
  bool rect = false;
  Vec3f position;  // point: the point; rect: the corner
  Vec3f edge_u, edge_v;
  Vec3f normal;  // rect: unit Cross(edge_u, edge_v), the side it emits to
  // Radiance at distance d from the light = scale * cos_surface * cos_light / d^2 (cos_light = 1
  // for a point): power / (4 pi) for a point (its intensity), power / pi for a rect (radiance
  // times area, with the area-sampling pdf 1 / area folded in).
  Vec3f scale;
};

struct CameraFrame {
  Vec3f eye;  // room-local in the camera's room
  Vec3f forward, right, up;
  float tan_half_fov = 0, aspect = 1;
};

// The rays one thread queued for one neighbour during a batch.
struct NeighbourQueue {
  uint32_t room = 0;
  std::vector<QueuedRay> rays;
};

// Reused from batch to batch: no allocation per ray.
struct ThreadScratch {
  std::vector<FoundPhoton> found;
  std::vector<NeighbourQueue> queues;
  uint64_t camera_rays = 0;
  uint64_t shadow_rays = 0;
  uint64_t queued = 0;
  uint64_t indirect_gathers = 0;
  uint64_t caustic_gathers = 0;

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
  std::vector<ShadingLight> lights;
  PhotonMap photons;
  PhotonMap caustics;  // empty when the room has no caustic map
  // The global map holds a photon reflected at least once: without one the indirect estimate is
  // zero everywhere in the room and is not made. Set at the visit's first batch.
  bool indirect_photons = false;
};

ShadingLight PlaceLight(const Light& l, Vec3f offset) {
  ShadingLight s;
  s.id = l.id;
  s.rect = l.kind == LightKind::kRect;
  s.position = l.position + offset;
  s.edge_u = l.edge_u;
  s.edge_v = l.edge_v;
  if (s.rect) {
    const Vec3f n = Cross(l.edge_u, l.edge_v);
    const float len = Length(n);
    s.normal = len > 0 ? n / len : Vec3f{0, 0, 1};
    s.scale = l.power / kPiF;
    if (!(len > 0)) s.scale = {0, 0, 0};  // a degenerate rectangle emits nothing
  } else {
    s.scale = l.power / (4 * kPiF);
  }
  return s;
}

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
    const Vec3f d = Normalize(cam_.forward + cam_.right * (sx * cam_.tan_half_fov) +
                              cam_.up * (sy * cam_.tan_half_fov));
    TraceCamera(cam_.eye, d, 0.0f, Vec3f{1, 1, 1}, pixel, 0, s);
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
    if (q.kind == uint16_t(RayKind::kShadow)) {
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

  // Follows a camera path inside this room: mirrors in place, a portal queues it, a diffuse
  // surface shades it and ends it.
  void TraceCamera(Vec3f o, Vec3f d, float t_near, Vec3f w, uint32_t pixel, uint32_t depth,
                   ThreadScratch* s) const {
    for (;;) {
      ++s->camera_rays;
      const std::optional<RayHit> hit = r_.geometry->accel->Intersect(o, d, t_near, INFINITY);
      if (!hit) return;  // left the geometry: black
      const Vec3f x = o + d * hit->t;
      const uint16_t material = r_.geometry->room.triangle_material[hit->triangle];
      if (material == kPortalMaterial) {
        const int portal = r_.geometry->room.PortalOfTriangle(hit->triangle);
        if (portal < 0 || depth >= opt_.max_depth) return;
        Queue(r_.geometry->room.portals[portal].neighbour, x, d, w, pixel, INFINITY,
              RayKind::kCamera, depth + 1, s);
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
      ShadeDiffuse(x, n, d, m, w, pixel, s);
      return;
    }
  }

  void ShadeDiffuse(Vec3f x, Vec3f n, Vec3f d, const Material& m, Vec3f w, uint32_t pixel,
                    ThreadScratch* s) const {
    if (opt_.direct) sums_->Add(pixel, w * m.emission);
    if (!(MaxComponent(m.albedo) > 0)) return;  // a light panel: nothing is reflected
    const Vec3f brdf_w = w * m.albedo / kPiF;   // throughput times f_r
    if (opt_.direct && !r_.lights.empty()) {
      const uint64_t key = SegmentKey(opt_.seed, pixel, d);
      for (const ShadingLight& light : r_.lights) {
        Vec3f p = light.position;
        if (light.rect) {
          const uint64_t u = HashKey(key, light.id, kLightStream, 0);
          p += light.edge_u * UnitFloat(u) + light.edge_v * UnitFloat(SplitMix64Next(u));
        }
        const Vec3f to = p - x;
        const float d2 = Dot(to, to);
        if (!(d2 > 1e-12f)) continue;
        const float dist = std::sqrt(d2);
        const Vec3f wi = to / dist;
        const float cos_surface = Dot(n, wi);
        if (!(cos_surface > 0)) continue;
        const float cos_light = light.rect ? -Dot(light.normal, wi) : 1.0f;
        if (!(cos_light > 0)) continue;  // behind a one-sided rectangle
        const Vec3f contribution = brdf_w * light.scale * (cos_surface * cos_light / d2);
        if (!(MaxComponent(contribution) > 0)) continue;
        // Stop short of the light so that a rect light's own panel does not occlude it.
        const float t_max = dist * (1.0f - 1e-4f) - 1e-4f;
        if (t_max <= kSurfaceEpsilon) {
          sums_->Add(pixel, contribution);
          continue;
        }
        TraceShadowFrom(x, wi, kSurfaceEpsilon, t_max, contribution, pixel, 0, s);
      }
    }
    if (opt_.indirect && r_.indirect_photons) {
      ++s->indirect_gathers;
      // bounce-0 photons are direct light, counted by the shadow rays
      Estimate(r_.photons, x, n, opt_.k_nearest, opt_.max_radius, 1, brdf_w, pixel, s);
    }
    if (opt_.indirect && r_.caustics.size() > 0) {
      ++s->caustic_gathers;
      Estimate(r_.caustics, x, n, opt_.caustic_k_nearest, opt_.caustic_max_radius, 0, brdf_w, pixel,
               s);
    }
  }

  // Jensen's constant-kernel estimate: the flux of the k nearest accepted photons over the disc
  // that holds them, times the BRDF (in brdf_w).
  void Estimate(const PhotonMap& map, Vec3f x, Vec3f n, uint32_t k, float max_radius,
                uint8_t min_bounce, Vec3f brdf_w, uint32_t pixel, ThreadScratch* s) const {
    PhotonQuery q;
    q.position = x;
    q.normal = n;
    q.max_radius = max_radius;
    q.k = k;
    q.min_bounce = min_bounce;
    q.min_normal_cos = 0.5f;
    float radius2 = 0;
    const size_t found = map.FindNearest(q, s->found.data(), &radius2);
    if (found > 0 && radius2 > 0) {
      Vec3f flux{0, 0, 0};
      const PhotonNode* nodes = map.nodes();
      for (size_t i = 0; i < found; ++i) {
        const uint8_t* rgbe = nodes[s->found[i].index].power;
        flux += Vec3f{float(rgbe[0]), float(rgbe[1]), float(rgbe[2])} * rgbe_scale_[rgbe[3]];
      }
      sums_->Add(pixel, brdf_w * flux / (kPiF * radius2));
    }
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

Status CheckOptions(const RenderOptions& o) {
  if (o.width <= 0 || o.height <= 0) {
    return Status::InvalidArgument("image size " + std::to_string(o.width) + "x" +
                                   std::to_string(o.height) + " is empty");
  }
  if (uint64_t(o.width) * uint64_t(o.height) > UINT32_MAX) {
    return Status::InvalidArgument("image of " + std::to_string(o.width) + "x" +
                                   std::to_string(o.height) +
                                   " pixels does not fit 32-bit pixel numbers");
  }
  if (o.spp <= 0) return Status::InvalidArgument("spp must be positive");
  if (o.k_nearest == 0) return Status::InvalidArgument("k_nearest must be positive");
  if (!(o.max_radius > 0)) return Status::InvalidArgument("max_radius must be positive");
  if (o.caustic_k_nearest == 0) {
    return Status::InvalidArgument("caustic_k_nearest must be positive");
  }
  if (!(o.caustic_max_radius > 0)) {
    return Status::InvalidArgument("caustic_max_radius must be positive");
  }
  if (o.max_depth > UINT16_MAX) {
    return Status::InvalidArgument("max_depth " + std::to_string(o.max_depth) + " exceeds " +
                                   std::to_string(UINT16_MAX));
  }
  const float fov = o.camera.vertical_fov_degrees;
  if (!(fov > 0 && fov < 180)) {
    return Status::InvalidArgument("vertical field of view " + std::to_string(fov) +
                                   " degrees is not in (0, 180)");
  }
  return Status::OK();
}

std::string Format(Vec3d v) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.3f, %.3f, %.3f)", v.x, v.y, v.z);
  return buf;
}

// Places the camera in its room's frame; InvalidArgument when the eye is outside the room's
// bounds or the view direction is degenerate.
Status MakeCameraFrame(const RenderOptions& o, const Room& room, CameraFrame* cam) {
  Bounds3f b;
  for (const Vec3f& v : room.vertices) b.Extend(v);
  const Vec3d eye_local = o.camera.eye - room.origin;
  const Vec3d lo = room.origin + Vec3d(b.lo), hi = room.origin + Vec3d(b.hi);
  if (b.Empty() || eye_local.x < b.lo.x || eye_local.y < b.lo.y || eye_local.z < b.lo.z ||
      eye_local.x > b.hi.x || eye_local.y > b.hi.y || eye_local.z > b.hi.z) {
    return Status::InvalidArgument("camera eye " + Format(o.camera.eye) + " is outside room " +
                                   std::to_string(room.id) + " '" + room.name + "' (bounds " +
                                   Format(lo) + " to " + Format(hi) + ")");
  }
  const Vec3d fd = o.camera.target - o.camera.eye;
  const double flen = std::sqrt(fd.x * fd.x + fd.y * fd.y + fd.z * fd.z);
  if (!(flen > 0)) return Status::InvalidArgument("camera target equals its eye");
  cam->eye = eye_local.ToFloat();
  cam->forward = Vec3d(fd.x / flen, fd.y / flen, fd.z / flen).ToFloat();
  const Vec3f right = Cross(cam->forward, o.camera.up);
  if (!(Length(right) > 1e-6f)) {
    return Status::InvalidArgument("camera up vector is parallel to the view direction");
  }
  cam->right = Normalize(right);
  cam->up = Cross(cam->right, cam->forward);
  cam->tan_half_fov = std::tan(o.camera.vertical_fov_degrees * kPiF / 360.0f);
  cam->aspect = float(o.width) / float(o.height);
  return Status::OK();
}

// The whole render: the scheduler and the room visits.
class RenderRun {
 public:
  RenderRun(BuildingDb& db, const RenderOptions& o, RenderSummary* summary)
      : db_(db),
        t_(db.tables()),
        opt_(o),
        summary_(summary),
        sums_(size_t(o.width) * size_t(o.height)),
        total_samples_(uint64_t(o.width) * uint64_t(o.height) * uint64_t(o.spp)),
        arena_(o.threads > 0 ? o.threads : tbb::task_arena::automatic) {}

  Status Run(Image* image) {
    {
      ReadTransaction txn;
      CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&txn));
      // Light visibility and photon maps come from the trace: a finished one, or a preview.
      if (!opt_.preview) {
        TraceState trace;
        CELLAR_RETURN_IF_ERROR(ReadTraceState(txn, t_, db_.meta().room_count, &trace));
        CELLAR_RETURN_IF_ERROR(RequireFinishedTrace(trace, db_.path(), "cellar render"));
      }
      Room room;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, t_, opt_.camera.room, &room));
      CELLAR_RETURN_IF_ERROR(MakeCameraFrame(opt_, room, &camera_));
    }
    // Rays left by a render killed half-way belong to no image.
    CELLAR_RETURN_IF_ERROR(
        db_.env().Update([&](WriteTransaction& txn) { return txn.Clear(t_.rays); }));
    CELLAR_RETURN_IF_ERROR(RayDevice::Create(&device_));

    uint32_t room;
    while (PickRoom(&room)) CELLAR_RETURN_IF_ERROR(Visit(room));
    if (opt_.progress) std::fprintf(stderr, "\n");

    image->width = opt_.width;
    image->height = opt_.height;
    image->rgb.resize(3 * size_t(opt_.width) * size_t(opt_.height));
    const double inv_spp = 1.0 / double(opt_.spp);
    for (size_t i = 0; i < image->rgb.size(); ++i) image->rgb[i] = float(sums_.Get(i) * inv_spp);
    summary_->rooms_touched = touched_.size();
    return Status::OK();
  }

 private:
  uint64_t Work(uint32_t room) const {
    auto it = queued_.find(room);
    uint64_t w = it == queued_.end() ? 0 : it->second;
    if (room == opt_.camera.room) w += total_samples_ - generated_;
    return w;
  }

  // The paper's scheduler: the room with the most rays waiting (ties: the lowest id).
  bool PickRoom(uint32_t* room) const {
    uint64_t best = Work(opt_.camera.room);
    *room = opt_.camera.room;
    for (const auto& entry : queued_) {
      const uint32_t r = entry.first;
      const uint64_t w = Work(r);
      if (w > best || (w == best && w > 0 && r < *room)) {
        best = w;
        *room = r;
      }
    }
    return best > 0;
  }

  Status LoadRoom(const ReadTransaction& txn, uint32_t id, LoadedRoom* lr) {
    if (opt_.indirect) CELLAR_RETURN_IF_ERROR(CheckRoomMaps(txn, t_, id, db_.path(), opt_.preview));
    lr->geometry = cache_.Get(id);
    if (!lr->geometry) {
      auto fresh = std::make_shared<LoadedRoomGeometry>();
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, t_, id, &fresh->room, &validated_));
      CELLAR_RETURN_IF_ERROR(
          LoadRoomAccel(opt_.accel, *device_, txn, t_, fresh->room, &fresh->accel));
      lr->geometry = std::move(fresh);
      cache_.Put(id, lr->geometry);
      ++summary_->room_loads;
    }
    const Room& room = lr->geometry->room;
    std::vector<RoomLight> lights;
    CELLAR_RETURN_IF_ERROR(ReadRoomLights(txn, t_, id, room, &lights));
    lr->lights.clear();
    for (const RoomLight& l : lights) {
      // The room's own lights: origin - room.origin is exactly 0.
      lr->lights.push_back(PlaceLight(l.light, (l.origin - room.origin).ToFloat()));
    }
    return Status::OK();
  }

  // One room load: batches until the room has no ray waiting.
  Status Visit(uint32_t id) {
    ++summary_->room_visits;
    touched_.insert(id);
    LoadedRoom lr;
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&txn));
    CELLAR_RETURN_IF_ERROR(LoadRoom(txn, id, &lr));
    const size_t budget =
        std::max(kRayBlockRays, size_t(opt_.rays_per_batch) / (lr.lights.size() + 1));
    for (bool first_batch = true;; first_batch = false) {
      if (!txn.active()) CELLAR_RETURN_IF_ERROR(db_.env().BeginRead(&txn));
      std::vector<PhotonNode> map_fallback, caustic_fallback;
      PhotonMapView map, caustic_map;
      Status s = ReadPhotonMap(txn, t_, id, &map_fallback, &map);
      if (s.IsNotFound()) {
        lr.photons = PhotonMap();
      } else {
        CELLAR_RETURN_IF_ERROR(s);
        lr.photons = PhotonMap(map);
      }
      s = ReadCausticMap(txn, t_, id, &caustic_fallback, &caustic_map);
      if (s.IsNotFound()) {
        lr.caustics = PhotonMap();
      } else {
        CELLAR_RETURN_IF_ERROR(s);
        lr.caustics = PhotonMap(caustic_map);
      }
      if (first_batch) {  // the maps do not change during a render
        lr.indirect_photons = false;
        for (size_t i = 0; i < lr.photons.size() && !lr.indirect_photons; ++i) {
          lr.indirect_photons = lr.photons.nodes()[i].bounce() >= 1;
        }
      }

      // The first blocks of the room, up to the budget (at least one).
      std::vector<uint64_t> seqs;
      std::vector<MappedArray<QueuedRay>> blocks;
      std::vector<size_t> block_start;
      std::deque<std::vector<QueuedRay>> fallbacks;  // stable addresses
      size_t from_blocks = 0;
      CELLAR_RETURN_IF_ERROR(txn.ForEachWithPrefix(
          t_.rays, RoomKey(id), [&](ByteView key, MappedBytes value, bool* stop) -> Status {
            uint32_t r;
            uint64_t seq;
            const std::string where = Transaction::Where(t_.rays, key);
            if (!ParseRoomSeqKey(key, &r, &seq)) {
              return Status::Corruption(where + ": not a room+sequence key");
            }
            fallbacks.emplace_back();
            MappedArray<QueuedRay> items;
            CELLAR_RETURN_IF_ERROR(
                DecodeBlock(value.bytes(), kRayBlockFormat, where, &fallbacks.back(), &items));
            seqs.push_back(seq);
            block_start.push_back(from_blocks);
            blocks.push_back(items);
            from_blocks += items.size();
            *stop = from_blocks >= budget;
            return Status::OK();
          }));
      uint64_t from_camera = 0;
      if (id == opt_.camera.room && from_blocks < budget) {
        from_camera = std::min<uint64_t>(total_samples_ - generated_, budget - from_blocks);
      }
      if (seqs.empty() && from_camera == 0) break;

      // Trace. Items [0, from_blocks) are the stored rays, the rest camera samples.
      BatchTracer tracer(lr, opt_, camera_, &sums_);
      const uint64_t first_sample = generated_;
      const size_t items = from_blocks + size_t(from_camera);
      auto trace_range = [&](const tbb::blocked_range<size_t>& range) {
        ThreadScratch& sc = scratch_.local();
        const size_t k = std::max(opt_.k_nearest, opt_.caustic_k_nearest);
        if (sc.found.size() < k) sc.found.resize(k);
        // The block holding item i is the last one starting at or before i.
        size_t b = size_t(std::upper_bound(block_start.begin(), block_start.end(), range.begin()) -
                          block_start.begin());
        for (size_t i = range.begin(); i < range.end(); ++i) {
          if (i >= from_blocks) {
            tracer.TraceCameraSample(first_sample + (i - from_blocks), &sc);
            continue;
          }
          while (b < blocks.size() && block_start[b] <= i) ++b;
          tracer.TraceQueued(blocks[b - 1][i - block_start[b - 1]], &sc);
        }
      };
      arena_.execute(
          [&] { tbb::parallel_for(tbb::blocked_range<size_t>(0, items, 256), trace_range); });
      lr.photons = PhotonMap();
      lr.caustics = PhotonMap();
      txn.Close();  // every view above is invalid from here on
      blocks.clear();
      fallbacks.clear();

      CELLAR_RETURN_IF_ERROR(WriteBatch(id, seqs));
      auto it = queued_.find(id);
      if (it != queued_.end()) {
        it->second -= std::min<uint64_t>(it->second, from_blocks);
        if (it->second == 0) queued_.erase(it);
      }
      generated_ += from_camera;
      ++summary_->batches;
      if (opt_.progress) {
        uint64_t waiting = 0;
        for (const auto& [r, n] : queued_) waiting += n;
        std::fprintf(stderr,
                     "\rrender: visit %llu (room %u, %zu lights): %zu rays traced; camera samples "
                     "%llu of %llu; %llu rays waiting in %zu rooms   ",
                     (unsigned long long)summary_->room_visits, id, lr.lights.size(), items,
                     (unsigned long long)generated_, (unsigned long long)total_samples_,
                     (unsigned long long)waiting, queued_.size());
      }
      if (Work(id) == 0) break;
    }
    return Status::OK();
  }

  // Deletes the consumed blocks of `room` and appends every thread's queued rays to the rooms
  // they are bound for, in one write transaction.
  Status WriteBatch(uint32_t room, const std::vector<uint64_t>& consumed) {
    std::set<uint32_t> neighbours;
    for (ThreadScratch& sc : scratch_) {
      for (const NeighbourQueue& q : sc.queues) {
        if (!q.rays.empty()) neighbours.insert(q.room);
      }
    }
    // Runs again from the start after a map growth: it only reads `consumed` and the queues.
    CELLAR_RETURN_IF_ERROR(db_.env().Update([&](WriteTransaction& txn) -> Status {
      for (uint64_t seq : consumed) {
        CELLAR_RETURN_IF_ERROR(txn.Delete(t_.rays, RoomSeqKey(room, seq)));
      }
      for (uint32_t n : neighbours) {
        uint64_t seq;
        CELLAR_RETURN_IF_ERROR(NextBlockSequence(txn, t_.rays, n, &seq));
        for (ThreadScratch& sc : scratch_) {
          for (const NeighbourQueue& q : sc.queues) {
            if (q.room != n) continue;
            for (size_t i = 0; i < q.rays.size(); i += kRayBlockRays) {
              const size_t count = std::min(kRayBlockRays, q.rays.size() - i);
              CELLAR_RETURN_IF_ERROR(WriteRayBlock(txn, t_, n, seq++, q.rays.data() + i, count));
            }
          }
        }
      }
      return Status::OK();
    }));
    for (ThreadScratch& sc : scratch_) {
      for (NeighbourQueue& q : sc.queues) {
        queued_[q.room] += q.rays.size();
        q.rays.clear();  // keeps its capacity for the next batch
      }
      summary_->camera_rays += sc.camera_rays;
      summary_->shadow_rays += sc.shadow_rays;
      summary_->rays_through_portals += sc.queued;
      summary_->indirect_gathers += sc.indirect_gathers;
      summary_->caustic_gathers += sc.caustic_gathers;
      sc.camera_rays = sc.shadow_rays = sc.queued = 0;
      sc.indirect_gathers = sc.caustic_gathers = 0;
    }
    for (auto it = queued_.begin(); it != queued_.end();) {
      it = it->second == 0 ? queued_.erase(it) : std::next(it);
    }
    return Status::OK();
  }

  BuildingDb& db_;
  const BuildingTables& t_;
  const RenderOptions& opt_;
  RenderSummary* summary_;
  PixelSums sums_;
  const uint64_t total_samples_;
  uint64_t generated_ = 0;               // camera samples traced so far
  std::map<uint32_t, uint64_t> queued_;  // rays waiting in the rays table, per room
  std::set<uint32_t> touched_;
  CameraFrame camera_;
  std::unique_ptr<RayDevice> device_;
  RoomCache cache_{opt_.cache_bytes};
  // Rooms validated once per render: the views' rooms are loaded again and again.
  ValidatedRooms validated_;
  tbb::task_arena arena_;
  tbb::enumerable_thread_specific<ThreadScratch> scratch_;
};

}  // namespace

Status CameraFromView(BuildingDb& db, const std::string& view_name, CameraSpec* camera) {
  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
  View v;
  CELLAR_RETURN_IF_ERROR(ReadView(txn, db.tables(), view_name, &v));
  camera->room = v.room;
  camera->eye = v.eye;
  camera->target = v.target;
  camera->up = v.up;
  camera->vertical_fov_degrees = v.vertical_fov_degrees;
  return Status::OK();
}

Status RenderImage(BuildingDb& db, const RenderOptions& options, Image* image,
                   RenderSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  RenderSummary local;
  if (!summary) summary = &local;
  *summary = RenderSummary();
  CELLAR_RETURN_IF_ERROR(CheckOptions(options));
  RenderRun run(db, options, summary);
  Status s = run.Run(image);
  summary->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

uint64_t RenderMemoryBytes(const RenderOptions& options, uint64_t largest_room_triangles) {
  const uint64_t pixels =
      uint64_t(std::max(options.width, 0)) * uint64_t(std::max(options.height, 0));
  // PixelSums (3 fixed-point sums a pixel) and the Image (3 floats a pixel) it is copied into.
  uint64_t bytes = pixels * (3 * sizeof(int64_t) + 3 * sizeof(float));
  // The rays a batch queues for the neighbours, in vectors that grow by doubling, and the blocks
  // it reads when they cannot be viewed in place: about rays_per_batch rays each.
  bytes += 3 * uint64_t(options.rays_per_batch) * sizeof(QueuedRay);
  const uint64_t threads =
      uint64_t(options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency());
  bytes += threads * std::max(options.k_nearest, options.caustic_k_nearest) * sizeof(FoundPhoton);
  // A room decoded with its Embree BVH takes about 85 bytes a triangle (docs/architecture.md,
  // "Acceleration structures and the room cache"); the cache keeps others up to its budget.
  constexpr uint64_t kLoadedRoomBytesPerTriangle = 85;
  bytes += largest_room_triangles * kLoadedRoomBytesPerTriangle + options.cache_bytes;
  return bytes;
}

}  // namespace cellar
