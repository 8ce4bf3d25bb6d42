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

}  // namespace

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
    RTCGeometry geom = rtcNewGeometry(device.handle(), RTC_GEOMETRY_TYPE_TRIANGLE);
    if (share) {
      rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                 room.vertices.data(), 0, sizeof(Vec3f), room.vertices.size());
      rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                 room.triangles.data(), 0, sizeof(Triangle), room.triangles.size());
    } else {
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                            room.vertices.size()));
      auto* idx = static_cast<uint32_t*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(uint32_t), room.triangles.size()));
      if (!v || !idx) {
        rtcReleaseGeometry(geom);
        return Status::IOError("rtcSetNewGeometryBuffer failed for room " +
                               std::to_string(room.id));
      }
      for (size_t i = 0; i < room.vertices.size(); ++i) {
        v[3 * i] = room.vertices[i].x;
        v[3 * i + 1] = room.vertices[i].y;
        v[3 * i + 2] = room.vertices[i].z;
      }
      for (size_t i = 0; i < room.triangles.size(); ++i) {
        for (int k = 0; k < 3; ++k) idx[3 * i + k] = room.triangles[i].v[k];
      }
    }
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
  a->bytes_ = size_t(std::max<int64_t>(0, device.EmbreeBytes() - before));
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
  Vec3f n{rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
  float len = Length(n);
  return RayHit{rh.ray.tfar, rh.hit.primID, len > 0 ? n / len : Vec3f{0, 0, 1}};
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
