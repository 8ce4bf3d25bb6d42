// Ray casting inside one loaded room.
//
// RoomAccel is the one interface the tracer and the renderer cast rays through; an implementation
// owns the acceleration structure of one room. EmbreeRoomAccel builds Embree 3's BVH when the room
// is loaded (robust traversal, so rays do not slip between the triangles of a wall), over quads
// made of the room's consecutive pairs of triangles (room_accel.cc, PairTriangles).
//
// Thread safety: after construction, Intersect and Occluded may be called from any number of
// threads at once. RayDevice is shared by every RoomAccel of the process.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "engine/status.h"
#include "schema/room.h"
#include "schema/vec.h"

typedef struct RTCDeviceTy* RTCDevice;
typedef struct RTCSceneTy* RTCScene;

namespace cellar {

struct RayHit {
  float t;            // distance along the (unit) direction
  uint32_t triangle;  // index into Room::triangles
  Vec3f normal;       // unit geometric normal (Cross(v1 - v0, v2 - v0) normalized)
};

// Rays cast together by RoomAccel::IntersectLanes, laid out as Embree's 8-wide ray packets.
inline constexpr int kRayLanes = 8;
struct RayLanes {
  alignas(32) int valid[kRayLanes];  // -1: cast this lane's ray; 0: leave the lane out
  alignas(32) float org_x[kRayLanes];
  alignas(32) float org_y[kRayLanes];
  alignas(32) float org_z[kRayLanes];
  alignas(32) float dir_x[kRayLanes];  // unit length
  alignas(32) float dir_y[kRayLanes];
  alignas(32) float dir_z[kRayLanes];
  alignas(32) float t_near[kRayLanes];
  alignas(32) float t_far[kRayLanes];
};

class RoomAccel {
 public:
  virtual ~RoomAccel() = default;
  // The nearest triangle hit with t in [t_near, t_far], or nothing. `dir` must be unit length.
  virtual std::optional<RayHit> Intersect(Vec3f origin, Vec3f dir, float t_near,
                                          float t_far) const = 0;
  // Intersect for every valid lane of `rays` into hits[lane] (the other lanes' hits are left
  // as they are). A lane's hit depends only on its own ray. This implementation casts the lanes
  // one at a time.
  virtual void IntersectLanes(const RayLanes& rays, std::optional<RayHit>* hits) const;
  // True when any triangle lies along the segment [t_near, t_far].
  virtual bool Occluded(Vec3f origin, Vec3f dir, float t_near, float t_far) const = 0;
  // Bytes held by the structure (not counting the Room it was built from).
  virtual size_t MemoryBytes() const = 0;
};

// The process's Embree device. Embree errors are routed to stderr once, through its callback.
class RayDevice {
 public:
  ~RayDevice();
  static Status Create(std::unique_ptr<RayDevice>* out);
  RTCDevice handle() const { return device_; }
  // Bytes Embree holds now, as reported to its memory monitor.
  int64_t EmbreeBytes() const { return bytes_.load(); }

 private:
  RayDevice() = default;
  static bool MonitorMemory(void* user, ssize_t bytes, bool post);
  RTCDevice device_ = nullptr;
  std::atomic<int64_t> bytes_{0};
};

// How Embree builds a room's BVH: a trade between the time of the build and the time of every ray
// cast through it (bench_tracer's BM_BuildBvh and BM_RawEmbree measure both on the long-runs
// rooms). The traversal is robust in both, and each gives the same hits for the same room every
// time; the two may differ from each other in the last bits of a hit distance.
enum class BvhBuild : uint8_t {
  kFastTraversal = 0,  // RTC_BUILD_QUALITY_MEDIUM: Embree's SAH builder; for rays by the million
  kFastBuild = 1,      // RTC_BUILD_QUALITY_LOW: Embree's Morton builder, several times faster to
                       // build, rays about 1.5 times slower; for a room visited by few photons
};

class EmbreeRoomAccel final : public RoomAccel {
 public:
  // Builds the BVH of every triangle of `room` (portal triangles included: a ray that reaches a
  // portal reports it like any other triangle).
  static Status Build(RayDevice& device, const Room& room, std::unique_ptr<RoomAccel>* out,
                      BvhBuild build = BvhBuild::kFastTraversal);
  // The same BVH, but Embree reads the room's vertex array in place instead of copying it (less
  // memory and no copy per load; the quads' index array is the accel's own). Reserves one more
  // vertex of capacity if needed: Embree reads the last vertex with a 16-byte load.
  // REQUIRES: *room outlives *out and its vertices are not modified while *out lives.
  static Status BuildSharing(RayDevice& device, Room* room, std::unique_ptr<RoomAccel>* out,
                             BvhBuild build = BvhBuild::kFastTraversal);
  ~EmbreeRoomAccel() override;

  std::optional<RayHit> Intersect(Vec3f origin, Vec3f dir, float t_near,
                                  float t_far) const override;
  // One rtcIntersect8 (Embree's packet traversal) for all the lanes.
  void IntersectLanes(const RayLanes& rays, std::optional<RayHit>* hits) const override;
  bool Occluded(Vec3f origin, Vec3f dir, float t_near, float t_far) const override;
  size_t MemoryBytes() const override { return bytes_; }

 private:
  EmbreeRoomAccel() = default;
  static Status BuildImpl(RayDevice& device, const Room& room, bool share, BvhBuild build,
                          std::unique_ptr<RoomAccel>* out);
  // The hit Embree reported on primitive `quad` at (u, v) with geometric normal `ng`.
  RayHit HitOf(float t, uint32_t quad, float u, float v, Vec3f ng) const;
  RTCScene scene_ = nullptr;
  size_t bytes_ = 0;
  std::vector<uint32_t> quad_indices_;   // Embree's index buffer: 4 vertices per quad
  std::vector<uint32_t> quad_triangle_;  // per quad: its first triangle, | kPairedQuad if two
};

}  // namespace cellar
