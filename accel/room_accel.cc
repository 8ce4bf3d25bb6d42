#include "accel/room_accel.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace cellar {
namespace {

void ReportEmbreeError(void*, RTCError code, const char* message) {
  std::fprintf(stderr, "cellar: embree error %d: %s\n", int(code), message ? message : "");
}

// Set in a quad's first triangle for a quad of two triangles. A room has fewer than 2^27
// triangles (its record is at most kMaxRecordRawSize, 12 bytes per triangle), so the bit is free.
constexpr uint32_t kPairedQuad = 0x80000000u;

// The BVH is built over Embree quads, whose quad (v0, v1, v2, v3) is exactly the two triangles
// (v0, v1, v3) and (v2, v3, v1): the generated rooms store their walls, floors and furniture faces
// as consecutive pairs of triangles (92% of Octagon's triangles, 96% of Tower's), so the BVH has
// about half as many primitives. On bench_tracer's rooms that made the builds 42 to 50% faster,
// and the rays 2% slower (the tower room) to 11% faster (Octagon's largest). Triangles t and t + 1
// make a quad when they have the same material, are not portal triangles (a portal's triangles stay
// alone, so a hit names its portal whatever the rounding on the shared edge), and run their shared
// edge in opposite directions (the same winding): t = (p, x, y) and t + 1 = (q, y, x) give the quad
// (p, x, q, y). Any other triangle is the quad (a, b, c, c), whose second half is empty. A hit then
// names a triangle of the same material as the one it lies in, and Embree's normal is that of the
// half it hit.
void PairTriangles(const Room& room, std::vector<uint32_t>* indices,
                   std::vector<uint32_t>* first_triangle) {
  const size_t n = room.triangles.size();
  indices->clear();
  first_triangle->clear();
  indices->reserve(4 * (n / 2 + 1));
  first_triangle->reserve(n / 2 + 1);
  for (size_t t = 0; t < n;) {
    const uint32_t* a = room.triangles[t].v;
    if (t + 1 < n && room.triangle_material[t] == room.triangle_material[t + 1] &&
        room.triangle_material[t] != kPortalMaterial) {
      const uint32_t* b = room.triangles[t + 1].v;
      bool paired = false;
      for (int i = 0; i < 3 && !paired; ++i) {
        const uint32_t x = a[i], y = a[(i + 1) % 3], p = a[(i + 2) % 3];
        for (int j = 0; j < 3; ++j) {
          if (b[j] == y && b[(j + 1) % 3] == x && b[(j + 2) % 3] != p) {
            indices->insert(indices->end(), {p, x, b[(j + 2) % 3], y});
            first_triangle->push_back(uint32_t(t) | kPairedQuad);
            paired = true;
            break;
          }
        }
      }
      if (paired) {
        t += 2;
        continue;
      }
    }
    indices->insert(indices->end(), {a[0], a[1], a[2], a[2]});
    first_triangle->push_back(uint32_t(t));
    t += 1;
  }
}

}  // namespace

void RoomAccel::IntersectLanes(const RayLanes& rays, std::optional<RayHit>* hits) const {
  for (int i = 0; i < kRayLanes; ++i) {
    if (!rays.valid[i]) continue;
    hits[i] = Intersect(Vec3f{rays.org_x[i], rays.org_y[i], rays.org_z[i]},
                        Vec3f{rays.dir_x[i], rays.dir_y[i], rays.dir_z[i]}, rays.t_near[i],
                        rays.t_far[i]);
  }
}

bool RayDevice::MonitorMemory(void* user, ssize_t bytes, bool) {
  static_cast<RayDevice*>(user)->bytes_ += bytes;
  return true;
}

RayDevice::~RayDevice() {
  if (device_) rtcReleaseDevice(device_);
}

Status RayDevice::Create(std::unique_ptr<RayDevice>* out) {
  std::unique_ptr<RayDevice> d(new RayDevice());
  d->device_ = rtcNewDevice("verbose=0");
  if (!d->device_) {
    return Status::IOError("rtcNewDevice: " + std::to_string(int(rtcGetDeviceError(nullptr))));
  }
  rtcSetDeviceErrorFunction(d->device_, ReportEmbreeError, nullptr);
  rtcSetDeviceMemoryMonitorFunction(d->device_, &RayDevice::MonitorMemory, d.get());
  *out = std::move(d);
  return Status::OK();
}

EmbreeRoomAccel::~EmbreeRoomAccel() {
  if (scene_) rtcReleaseScene(scene_);
}

Status EmbreeRoomAccel::Build(RayDevice& device, const Room& room, std::unique_ptr<RoomAccel>* out,
                              BvhBuild build) {
  return BuildImpl(device, room, /*share=*/false, build, out);
}

Status EmbreeRoomAccel::BuildSharing(RayDevice& device, Room* room, std::unique_ptr<RoomAccel>* out,
                                     BvhBuild build) {
  static_assert(sizeof(Vec3f) == 3 * sizeof(float) && sizeof(Triangle) == 3 * sizeof(uint32_t));
  // Embree reads a float3 vertex with a 16-byte load: the array must extend 4 bytes past the
  // last vertex. Capacity (not size) is enough: the bytes are allocated, and never used as data.
  if (room->vertices.capacity() == room->vertices.size()) {
    room->vertices.reserve(room->vertices.size() + 1);
  }
  return BuildImpl(device, *room, /*share=*/true, build, out);
}

Status EmbreeRoomAccel::BuildImpl(RayDevice& device, const Room& room, bool share, BvhBuild build,
                                  std::unique_ptr<RoomAccel>* out) {
  // The scene's quality picks the top-level builder and the geometry's the mesh's own BVH; both
  // are set so that kFastBuild never runs the SAH builder.
  const RTCBuildQuality quality =
      build == BvhBuild::kFastBuild ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM;
  std::unique_ptr<EmbreeRoomAccel> a(new EmbreeRoomAccel());
  const int64_t before = device.EmbreeBytes();
  a->scene_ = rtcNewScene(device.handle());
  rtcSetSceneFlags(a->scene_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(a->scene_, quality);
  if (!room.triangles.empty()) {
    PairTriangles(room, &a->quad_indices_, &a->quad_triangle_);
    RTCGeometry geom = rtcNewGeometry(device.handle(), RTC_GEOMETRY_TYPE_QUAD);
    if (share) {
      rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                 room.vertices.data(), 0, sizeof(Vec3f), room.vertices.size());
    } else {
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                            room.vertices.size()));
      if (!v) {
        rtcReleaseGeometry(geom);
        return Status::IOError("rtcSetNewGeometryBuffer failed for room " +
                               std::to_string(room.id));
      }
      for (size_t i = 0; i < room.vertices.size(); ++i) {
        v[3 * i] = room.vertices[i].x;
        v[3 * i + 1] = room.vertices[i].y;
        v[3 * i + 2] = room.vertices[i].z;
      }
    }
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4,
                               a->quad_indices_.data(), 0, 4 * sizeof(uint32_t),
                               a->quad_triangle_.size());
    rtcSetGeometryBuildQuality(geom, quality);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(a->scene_, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(a->scene_);
  RTCError err = rtcGetDeviceError(device.handle());
  if (err != RTC_ERROR_NONE) {
    return Status::IOError("rtcCommitScene failed for room " + std::to_string(room.id) +
                           " (embree error " + std::to_string(int(err)) + ")");
  }
  a->bytes_ = size_t(std::max<int64_t>(0, device.EmbreeBytes() - before)) +
              a->quad_indices_.capacity() * sizeof(uint32_t) +
              a->quad_triangle_.capacity() * sizeof(uint32_t);
  *out = std::move(a);
  return Status::OK();
}

std::optional<RayHit> EmbreeRoomAccel::Intersect(Vec3f o, Vec3f d, float t_near,
                                                 float t_far) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = o.x;
  rh.ray.org_y = o.y;
  rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x;
  rh.ray.dir_y = d.y;
  rh.ray.dir_z = d.z;
  rh.ray.tnear = t_near;
  rh.ray.tfar = t_far;
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return HitOf(rh.ray.tfar, rh.hit.primID, rh.hit.u, rh.hit.v,
               Vec3f{rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z});
}

RayHit EmbreeRoomAccel::HitOf(float t, uint32_t quad, float u, float v, Vec3f ng) const {
  const float len = Length(ng);
  // The second half of a quad has u + v above 1 (Embree's u = 1 - u', v = 1 - v' there).
  const uint32_t q = quad_triangle_[quad];
  const uint32_t triangle = (q & ~kPairedQuad) + ((q & kPairedQuad) && u + v > 1.0f ? 1 : 0);
  return RayHit{t, triangle, len > 0 ? ng / len : Vec3f{0, 0, 1}};
}

void EmbreeRoomAccel::IntersectLanes(const RayLanes& rays, std::optional<RayHit>* hits) const {
  static_assert(kRayLanes == 8, "one RTCRayHit8 per call");
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  alignas(32) RTCRayHit8 rh;
  for (int i = 0; i < kRayLanes; ++i) {
    rh.ray.org_x[i] = rays.org_x[i];
    rh.ray.org_y[i] = rays.org_y[i];
    rh.ray.org_z[i] = rays.org_z[i];
    rh.ray.dir_x[i] = rays.dir_x[i];
    rh.ray.dir_y[i] = rays.dir_y[i];
    rh.ray.dir_z[i] = rays.dir_z[i];
    rh.ray.tnear[i] = rays.t_near[i];
    rh.ray.tfar[i] = rays.t_far[i];
    rh.ray.time[i] = 0;
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.id[i] = 0;
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect8(rays.valid, scene_, &ctx, &rh);
  for (int i = 0; i < kRayLanes; ++i) {
    if (!rays.valid[i]) continue;
    if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) {
      hits[i].reset();
    } else {
      hits[i] = HitOf(rh.ray.tfar[i], rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i],
                      Vec3f{rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]});
    }
  }
}

bool EmbreeRoomAccel::Occluded(Vec3f o, Vec3f d, float t_near, float t_far) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray;
  ray.org_x = o.x;
  ray.org_y = o.y;
  ray.org_z = o.z;
  ray.dir_x = d.x;
  ray.dir_y = d.y;
  ray.dir_z = d.z;
  ray.tnear = t_near;
  ray.tfar = t_far;
  ray.time = 0;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(scene_, &ctx, &ray);
  return ray.tfar < 0;  // Embree sets tfar to -inf on a hit
}

}  // namespace cellar
