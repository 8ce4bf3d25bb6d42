// A room of the building as the tracer and the renderer see it: its geometry (room-local float
// vertices about a double-precision origin), materials, lights and the portals that join it to
// its neighbours; its validation (Room::Validate), its geometry fingerprint (what a grid is checked
// against) and its facts (RoomFacts: what a scene plan needs of it without its geometry). The
// room's payload codec is in room_codec.h.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/intensity_table.h"
#include "schema/vec.h"

namespace cellar {

// ---------------------------------------------------------------------------------------------
// rooms: one per room

enum class MaterialKind : uint8_t {
  kDiffuse = 0,  // Lambertian with albedo
  kMirror = 1,   // perfect specular with reflectance `albedo`
  // An opening to the outside (a window, an outer door): a photon that reaches it leaves the
  // building and is counted as exited, apart from escaped (leaked) ones; it reflects nothing, so
  // its albedo is 0 and a camera sees it black. Room format 4 readers before it refuse it as an
  // unknown kind.
  kOutside = 2,
};

struct Material {
  MaterialKind kind = MaterialKind::kDiffuse;
  Vec3f albedo{0.5f, 0.5f, 0.5f};  // diffuse albedo or mirror reflectance, each in [0, 1)
  Vec3f emission{0, 0, 0};         // emitted radiance (W / m^2 / sr) of a light's visible panel
  std::string name;
};

enum class LightKind : uint8_t {
  kPoint = 0,  // isotropic point at `position`
  kRect = 1,   // one-sided rectangle: corner `position`, edges `edge_u`, `edge_v`; it emits
               // towards Cross(edge_u, edge_v) with a cosine (Lambertian) distribution
  kGoniometric = 2,  // a luminaire at `position` emitting by its intensity table (type C
                     // photometry, schema/intensity_table.h): `edge_v` its aim (theta 0, unit),
                     // `edge_u` its C0 axis (unit, perpendicular to the aim)
};

struct Light {
  uint32_t id = 0;  // building-wide light number, 0..light_count-1
  LightKind kind = LightKind::kPoint;
  Vec3f position;  // room-local
  Vec3f edge_u, edge_v;
  Vec3f power;  // RGB watts emitted in all
  // kGoniometric: the distribution, shared by the light's copies; the radiant intensity toward
  // local direction w is power * intensity->Intensity(w) / intensity->total(). Null otherwise.
  std::shared_ptr<const IntensityTable> intensity;
};

struct Triangle {
  uint32_t v[3];
};
static_assert(sizeof(Triangle) == 12);

// Portal triangles carry this material number; Room::portals says where they lead.
inline constexpr uint16_t kPortalMaterial = 0xFFFF;

// A door or opening: triangles [first_triangle, first_triangle + triangle_count) lead to
// `neighbour`. The building's adjacency graph exists only through these.
struct Portal {
  uint32_t neighbour = 0;
  uint32_t first_triangle = 0;
  uint32_t triangle_count = 0;
};
static_assert(sizeof(Portal) == 12);

struct Room {
  uint32_t id = 0;
  std::string name;
  uint32_t floor = 0;
  Vec3d origin;                 // world position of the local frame's origin
  std::vector<Vec3f> vertices;  // room-local
  std::vector<Triangle> triangles;
  std::vector<uint16_t> triangle_material;  // index into materials, or kPortalMaterial
  std::vector<Material> materials;
  std::vector<Portal> portals;
  std::vector<Light> lights;

  // Triangles that are not portals.
  uint64_t SurfaceTriangleCount() const;
  // The portal a triangle belongs to, or -1.
  int PortalOfTriangle(uint32_t triangle) const;
  // Checks indices, materials and portal ranges; names the first problem.
  Status Validate() const;
};

// What a grid is checked against (accel's CheckGridMatchesRoom): the XXH3-64 of the room's vertex
// array bytes then its triangle array bytes (the grid record's geometry_hash), and the bounds of
// its vertices (all 0 for a room without vertices).
struct RoomFingerprint {
  uint64_t geometry_hash = 0;
  Bounds3f bounds;
};
RoomFingerprint FingerprintOf(const Room& room);

// ---------------------------------------------------------------------------------------------
// rooms, beside each room's record: what the scene plan (tracer/plan.h) needs of the room, so
// that planning a trace reads a few bytes per room instead of decoding its geometry. Written with
// the room's record, in the same transaction, from the same Room (FactsOfRoom).

struct RoomFacts {
  uint32_t id = 0;
  std::string name;
  uint32_t lights = 0;
  uint32_t emitting_lights = 0;    // lights with a non-zero power
  uint64_t mirror_triangles = 0;   // surface triangles whose material is a mirror
  bool reflects = false;           // some surface triangle's material has a non-zero albedo
  bool reflecting_mirror = false;  // some mirror triangle has a non-zero albedo
  std::vector<uint32_t> portal_neighbours;  // Room::portals[i].neighbour, in portal order
  // Room::lights[i].power, in light order (facts format 2; empty when read from format 1), so
  // that the building's luminous flux is summed without decoding any geometry (`cellar info`).
  std::vector<Vec3f> light_powers;

  bool operator==(const RoomFacts&) const = default;
};

// The facts of `room` (which need not be valid: the caller validates).
RoomFacts FactsOfRoom(const Room& room);

}  // namespace cellar
