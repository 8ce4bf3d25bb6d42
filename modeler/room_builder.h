// RoomBuilder: assembles one Room record from walls, furniture primitives, portals and lights.
//
// Every position given to a RoomBuilder is in world coordinates (metres, z up), in double; the
// builder stores it as a float relative to the room's origin, so two rooms that place a point at
// the same world position store the same world position up to float rounding of small local
// numbers. Vertices at the same local float position are shared, which is what makes walls
// watertight: neighbouring triangles reference the same vertex, not two copies of it.
//
// Orientation contract: a triangle (p0, p1, p2) faces Cross(p1 - p0, p2 - p0). Room shells face
// into the room; furniture primitives (boxes, cylinders, spheres) face outward.
//
// Thread safety: a RoomBuilder is used by one thread.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/room.h"
#include "schema/vec.h"

namespace cellar {

// A rigid placement in the horizontal plane: local (x, y, z) maps to origin + R(x, y) + z, where R
// rotates about z. Quarter turns are exact (cos and sin are 0 or +-1), so furniture turned to face
// a wall stays axis-aligned to the last bit.
struct Frame {
  Vec3d origin;
  double cos = 1, sin = 0;

  static Frame At(Vec3d origin, int quarter_turns = 0);
  // This frame turned about its own z axis by `radians` (for small random jitter).
  Frame Turned(double radians) const;
  // A frame placed inside this one at `local_origin`, turned by quarter turns.
  Frame Child(Vec3d local_origin, int quarter_turns = 0) const;
  Vec3d Point(Vec3d local) const {
    return {origin.x + cos * local.x - sin * local.y, origin.y + sin * local.x + cos * local.y,
            origin.z + local.z};
  }
  Vec3d Direction(Vec3d local) const {
    return {cos * local.x - sin * local.y, sin * local.x + cos * local.y, local.z};
  }
};

// The tangent axes (a, b) of a plane whose normal is `normal_axis` (0 x, 1 y, 2 z): walls of
// constant x span (y, z), walls of constant y span (x, z), floors and ceilings span (x, y).
inline std::array<int, 2> TangentAxes(int normal_axis) {
  return normal_axis == 0
             ? std::array<int, 2>{1, 2}
             : (normal_axis == 1 ? std::array<int, 2>{0, 2} : std::array<int, 2>{0, 1});
}

// A rectangular hole in a Wall, in the wall's tangent coordinates (world values).
struct WallOpening {
  double a0 = 0, a1 = 0, b0 = 0, b1 = 0;
  // The room behind the hole: the hole is covered by portal triangles leading there. Without a
  // neighbour the hole is left open (both sides belong to the same room).
  std::optional<uint32_t> neighbour;
};

// An axis-aligned rectangular face of a room shell: points p with p[normal_axis] == plane and
// (p[a], p[b]) in [a0, a1] x [b0, b1] for (a, b) = TangentAxes(normal_axis).
struct Wall {
  int normal_axis = 0;
  double plane = 0;
  bool faces_positive = true;  // the triangles face +normal_axis (true) or -normal_axis (false)
  double a0 = 0, a1 = 0, b0 = 0, b1 = 0;
  uint16_t material = 0;
  // REQUIRES: inside the face, a0 < a1 and b0 < b1, pairwise apart along a (holes side by side).
  std::vector<WallOpening> openings;
};

// The six faces of a box room, in the order AddShell takes their materials and openings.
enum class ShellFace : uint8_t { kWest, kEast, kSouth, kNorth, kFloor, kCeiling };

struct ShellOpening {
  ShellFace face = ShellFace::kWest;
  WallOpening hole;
};

class RoomBuilder {
 public:
  RoomBuilder(uint32_t id, std::string name, uint32_t floor, Vec3d origin);

  // Appends a material and returns its index. A material whose name is already present returns
  // the existing index (names identify materials inside a room).
  uint16_t AddMaterial(const Material& material);

  // The index of the vertex at world position p (shared when the local float position repeats).
  uint32_t Vertex(Vec3d p);
  // Triangles whose corners collapse onto one another in float are dropped (counted).
  void AddTriangle(Vec3d p0, Vec3d p1, Vec3d p2, uint16_t material);
  // Two triangles (p0, p1, p2) and (p0, p2, p3); the quad faces Cross(p1 - p0, p2 - p0).
  void AddQuad(Vec3d p0, Vec3d p1, Vec3d p2, Vec3d p3, uint16_t material);

  // Furniture primitives, in `frame`'s local coordinates, closed and facing outward.
  // An axis-aligned box [lo, hi] of the frame: 12 triangles.
  void AddBox(const Frame& frame, Vec3d lo, Vec3d hi, uint16_t material);
  // A capped cylinder along local z from base_centre up `height`: 4 * segments triangles.
  void AddCylinder(const Frame& frame, Vec3d base_centre, double radius, double height,
                   int segments, uint16_t material);
  // A capped truncated cone from p0 (radius r0) to p1 (radius r1) along any axis: 2 * segments
  // side triangles (segments for a cone, one radius 0) plus segments per cap of nonzero radius.
  // REQUIRES: p0 != p1, r0 > 0 or r1 > 0.
  void AddFrustum(const Frame& frame, Vec3d p0, Vec3d p1, double r0, double r1, int segments,
                  uint16_t material);
  // An ellipsoid with semi-axes `radii` along the frame's axes: 2 * slices * (rings - 1)
  // triangles. REQUIRES: slices >= 3, rings >= 2.
  void AddSphere(const Frame& frame, Vec3d centre, Vec3d radii, int slices, int rings,
                 uint16_t material);

  // One rectangular face with rectangular holes, tessellated without T-junctions: every point of
  // `seam_points` (and of the wall's own decomposition) that lies on the boundary of a piece
  // becomes a vertex of that piece, so the wall shares its edge vertices with the faces that meet
  // it. Holes with a neighbour are covered by two portal triangles spanning exactly the hole's
  // corners (the same two triangles the neighbour builds on its side). InvalidArgument when the
  // holes are outside the face or overlap, or when a seam point would split a portal's edge.
  Status AddWallWithOpenings(const Wall& wall, const std::vector<Vec3d>& seam_points = {});
  // The corners of the pieces AddWallWithOpenings cuts `wall` into: the points a face meeting this
  // wall must put on the shared edge.
  static std::vector<Vec3d> WallPoints(const Wall& wall);

  // A closed box room [lo, hi] facing inward: six walls with `materials` in ShellFace order,
  // holes per `openings`, watertight along all twelve edges.
  Status AddShell(Vec3d lo, Vec3d hi, const std::array<uint16_t, 6>& materials,
                  const std::vector<ShellOpening>& openings);

  // Portal triangles (p00, p10, p11) and (p00, p11, p01) leading to `neighbour`, turned to face
  // `facing` (a world direction). The diagonal always joins p00 and p11, so both rooms of a
  // portal build the same two triangles.
  void AddPortal(uint32_t neighbour, Vec3d p00, Vec3d p10, Vec3d p11, Vec3d p01, Vec3d facing);
  // One portal triangle (p0, p1, p2) leading to `neighbour`, joined to the portal already leading
  // there if any (imported models give portals as triangles, not rectangles).
  void AddPortalTriangle(uint32_t neighbour, Vec3d p0, Vec3d p1, Vec3d p2);

  // A one-sided rectangular light emitting towards Cross(edge_u, edge_v), plus its visible panel:
  // two triangles on the rectangle facing the same way, with albedo 0 and emitted radiance
  // power / (pi * area). `id` is the building-wide light number.
  void AddRectLight(uint32_t id, Vec3d corner, Vec3d edge_u, Vec3d edge_v, Vec3f power);
  // An isotropic point light, without geometry.
  void AddPointLight(uint32_t id, Vec3d position, Vec3f power);

  // Triangles so far, portal triangles excluded.
  uint64_t surface_triangles() const { return room_.triangles.size(); }
  uint64_t dropped_triangles() const { return dropped_; }
  const Vec3d& origin() const { return room_.origin; }

  // The room: surface triangles first, then each portal's triangles as one contiguous range.
  // The builder is empty afterwards.
  Room Finish();

 private:
  // The index of the vertex with exactly the bits of `local`, added when new.
  uint32_t FindOrAddVertex(Vec3f local);
  // Appends a triangle of vertex indices unless two of them are the same vertex (counted).
  void AddTriangle(const Triangle& t, uint16_t material);
  void GrowVertexIndex();

  struct PendingPortal {
    uint32_t neighbour;
    std::vector<Triangle> triangles;
  };

  Room room_;
  // Open addressing over room_.vertices: each slot holds a vertex index + 1 (0: empty); the key is
  // the vertex's own bits, so a slot is 4 bytes. At most half full.
  std::vector<uint32_t> vertex_slots_;
  std::vector<PendingPortal> portals_;
  uint64_t dropped_ = 0;
};

}  // namespace cellar
