// What waits to enter a room through a portal: pending photons (tracing) and queued rays
// (rendering), 64 bytes each. Both are stored as arrays and read in place; the static_asserts pin
// their layout. They carry world coordinates in double, so that crossing a portal loses no
// precision.
#pragma once

#include <cstdint>

namespace cellar {

// ---------------------------------------------------------------------------------------------
// pending: photons waiting to enter a room through a portal, 64 bytes each

struct PendingPhoton {
  double position[3];  // world coordinates, on the portal
  float direction[3];  // unit
  float power[3];      // RGB watts
  uint64_t path_id;    // (light id << 32) | photon index: the path's random stream
  uint16_t bounce;     // reflections so far
  uint16_t flags;      // kPendingPrimary when the photon has not been reflected yet
  uint32_t from_room;
};
static_assert(sizeof(PendingPhoton) == 64 && alignof(PendingPhoton) == 8);
inline constexpr uint16_t kPendingPrimary = 1;
// The photon has been reflected, and only by mirrors: its next diffuse impact is a caustic photon.
inline constexpr uint16_t kPendingCaustic = 2;

inline uint64_t MakePathId(uint32_t light, uint32_t photon) {
  return (uint64_t(light) << 32) | photon;
}

// ---------------------------------------------------------------------------------------------
// rays: camera and shadow rays waiting to enter a room (rendering), 64 bytes each

// kGather: a final-gather ray (render/renderer.h), shaded by the photon maps where it lands.
enum class RayKind : uint16_t { kCamera = 0, kShadow = 1, kGather = 2 };

struct QueuedRay {
  double origin[3];    // world coordinates
  float direction[3];  // unit
  float weight[3];     // camera: path throughput; shadow: radiance to add when unoccluded
  uint32_t pixel;      // y * width + x
  float t_max;         // distance still to cover (shadow rays); infinity for camera rays
  uint16_t kind;       // RayKind
  uint16_t depth;      // portal crossings and mirror bounces so far
  uint32_t from_room;
};
static_assert(sizeof(QueuedRay) == 64 && alignof(QueuedRay) == 8);

}  // namespace cellar
