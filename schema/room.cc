#include "schema/room.h"

#include <cmath>

#include "engine/hash.h"

namespace cellar {

uint64_t Room::SurfaceTriangleCount() const {
  uint64_t n = 0;
  for (uint16_t m : triangle_material) n += m != kPortalMaterial;
  return n;
}

int Room::PortalOfTriangle(uint32_t triangle) const {
  for (size_t i = 0; i < portals.size(); ++i) {
    const Portal& p = portals[i];
    if (triangle >= p.first_triangle && triangle - p.first_triangle < p.triangle_count) {
      return int(i);
    }
  }
  return -1;
}

namespace {

bool FiniteVec(Vec3f v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// False when the triangle (a, b, c) has no normal: its vertices are collinear, or so nearly that
// the float cross product Embree computes for its normal is zero. Relative to the longest edge, so
// the test does not depend on the room's size.
inline bool HasArea(Vec3f a, Vec3f b, Vec3f c) {
  const Vec3f n = Cross(b - a, c - a);
  const double n2 = double(n.x) * n.x + double(n.y) * n.y + double(n.z) * n.z;
  auto length2 = [](Vec3f e) { return double(e.x) * e.x + double(e.y) * e.y + double(e.z) * e.z; };
  const double longest2 = std::max(std::max(length2(b - a), length2(c - b)), length2(a - c));
  // |n| = 2 area <= longest^2; below 1e-12 of it the triangle is a line at float precision.
  return n2 > 0 && std::isfinite(n2) && n2 > 1e-24 * longest2 * longest2;
}

// HasArea's quick half, in float for finite vertices: true only for a triangle whose normal is
// far above HasArea's bound (|n|^2 > 1e-8 longest^2, where HasArea asks 1e-24; a float's rounding
// of these products is about 1e-7 relative), so that a true answer is always HasArea's. A false
// answer (a sliver, a tiny or an enormous triangle) goes to HasArea. Every triangle Cellar builds
// takes this path: a room load runs it for each one, and the double products cost twice as much.
inline bool ClearlyHasArea(Vec3f a, Vec3f b, Vec3f c) {
  const Vec3f e0 = b - a, e1 = c - b, e2 = a - c;
  const Vec3f n = Cross(e0, -e2);
  const float n2 = Dot(n, n);
  const float longest2 = std::max(std::max(Dot(e0, e0), Dot(e1, e1)), Dot(e2, e2));
  // Both sides normal floats (no overflow, no underflow): longest2 within [1e-12, 1e12].
  return longest2 > 1e-12f && longest2 < 1e12f && n2 > 1e-8f * longest2 * longest2;
}

// The triangle checks of Room::Validate as one pass that only says yes or no: every room load
// runs it (a 60,000-triangle room in a fraction of a millisecond), and only a room that fails
// goes through the checks that name the fault.
bool TrianglesAreValid(const Room& room) {
  bool finite = true;
  for (const Vec3f& v : room.vertices) finite &= FiniteVec(v);
  if (!finite || room.triangle_material.size() != room.triangles.size()) return false;
  const size_t vertices = room.vertices.size(), materials = room.materials.size();
  const Vec3f* vx = room.vertices.data();
  for (size_t i = 0; i < room.triangles.size(); ++i) {
    const Triangle& t = room.triangles[i];
    const uint16_t m = room.triangle_material[i];
    const bool bad = (t.v[0] >= vertices) | (t.v[1] >= vertices) | (t.v[2] >= vertices) |
                     (t.v[0] == t.v[1]) | (t.v[1] == t.v[2]) | (t.v[0] == t.v[2]) |
                     (m != kPortalMaterial && m >= materials);
    if (bad) return false;
    const Vec3f a = vx[t.v[0]], b = vx[t.v[1]], c = vx[t.v[2]];
    if (!ClearlyHasArea(a, b, c) && !HasArea(a, b, c)) return false;
  }
  return true;
}

}  // namespace

Status Room::Validate() const {
  const std::string who = "room " + std::to_string(id) + " (" + name + ")";
  if (triangle_material.size() != triangles.size()) {
    return Status::Corruption(who + ": " + std::to_string(triangle_material.size()) +
                              " triangle materials for " + std::to_string(triangles.size()) +
                              " triangles");
  }
  // The common case in one quick pass; the loop below only runs to name a fault.
  const size_t checked = TrianglesAreValid(*this) ? triangles.size() : 0;
  for (size_t i = checked; i < triangles.size(); ++i) {
    for (uint32_t v : triangles[i].v) {
      if (v >= vertices.size()) {
        return Status::Corruption(who + ": triangle " + std::to_string(i) + " uses vertex " +
                                  std::to_string(v) + " of " + std::to_string(vertices.size()));
      }
    }
    uint16_t m = triangle_material[i];
    if (m != kPortalMaterial && m >= materials.size()) {
      return Status::Corruption(who + ": triangle " + std::to_string(i) + " uses material " +
                                std::to_string(m) + " of " + std::to_string(materials.size()));
    }
    // A triangle without a normal would give the tracer a NaN direction at its first hit.
    const Triangle& t = triangles[i];
    if (t.v[0] == t.v[1] || t.v[1] == t.v[2] || t.v[0] == t.v[2]) {
      return Status::Corruption(who + ": triangle " + std::to_string(i) +
                                " is degenerate (it uses a vertex twice)");
    }
    const Vec3f a = vertices[t.v[0]], b = vertices[t.v[1]], c = vertices[t.v[2]];
    if (!FiniteVec(a) || !FiniteVec(b) || !FiniteVec(c)) {
      return Status::Corruption(who + ": triangle " + std::to_string(i) +
                                " has a non-finite vertex");
    }
    if (!HasArea(a, b, c)) {
      return Status::Corruption(who + ": triangle " + std::to_string(i) +
                                " has zero area (its vertices are collinear)");
    }
  }
  uint64_t portal_triangles = 0;
  for (const Portal& p : portals) {
    if (uint64_t(p.first_triangle) + p.triangle_count > triangles.size()) {
      return Status::Corruption(who + ": portal to room " + std::to_string(p.neighbour) +
                                " runs past the last triangle");
    }
    for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
      if (triangle_material[t] != kPortalMaterial) {
        return Status::Corruption(who + ": portal triangle " + std::to_string(t) +
                                  " is not marked as a portal");
      }
    }
    portal_triangles += p.triangle_count;
  }
  if (portal_triangles != triangles.size() - SurfaceTriangleCount()) {
    return Status::Corruption(who + ": a portal triangle belongs to no portal");
  }
  for (const Material& m : materials) {
    for (int c = 0; c < 3; ++c) {
      if (!(m.albedo[c] >= 0.0f && m.albedo[c] < 1.0f)) {
        return Status::Corruption(who + ": material '" + m.name + "' has albedo outside [0, 1)");
      }
      if (!(std::isfinite(m.emission[c]) && m.emission[c] >= 0.0f)) {
        return Status::Corruption(who + ": material '" + m.name +
                                  "' has an emission that is not finite and >= 0");
      }
    }
  }
  if (!std::isfinite(origin.x) || !std::isfinite(origin.y) || !std::isfinite(origin.z)) {
    return Status::Corruption(who + ": origin is not finite");
  }
  for (const Light& l : lights) {
    const std::string light = who + ": light " + std::to_string(l.id);
    if (!FiniteVec(l.position) || !FiniteVec(l.edge_u) || !FiniteVec(l.edge_v)) {
      return Status::Corruption(light + " has a non-finite position or edge");
    }
    if (!(FiniteVec(l.power) && l.power.x >= 0.0f && l.power.y >= 0.0f && l.power.z >= 0.0f)) {
      return Status::Corruption(light + " has a power that is not finite and >= 0");
    }
    if (l.kind == LightKind::kRect &&
        !HasArea(l.position, l.position + l.edge_u, l.position + l.edge_v)) {
      return Status::Corruption(light + " is a rectangle of zero area");
    }
    if (l.kind == LightKind::kGoniometric) {
      if (!l.intensity) return Status::Corruption(light + " is goniometric without a table");
      const float aim = Length(l.edge_v), c0 = Length(l.edge_u);
      if (!(std::abs(aim - 1) < 1e-4f && std::abs(c0 - 1) < 1e-4f &&
            std::abs(Dot(l.edge_u, l.edge_v)) < 1e-4f)) {
        return Status::Corruption(light + " has an aim and C0 axis that are not unit and perpendicular");
      }
    }
  }
  return Status::OK();
}

RoomFingerprint FingerprintOf(const Room& room) {
  RoomFingerprint f;
  Xxh3Stream hash;
  hash.Update(room.vertices.data(), room.vertices.size() * sizeof(Vec3f));
  hash.Update(room.triangles.data(), room.triangles.size() * sizeof(Triangle));
  f.geometry_hash = hash.Digest();
  for (const Vec3f& v : room.vertices) f.bounds.Extend(v);
  if (f.bounds.Empty()) f.bounds.lo = f.bounds.hi = Vec3f{0, 0, 0};
  return f;
}

RoomFacts FactsOfRoom(const Room& room) {
  RoomFacts f;
  f.id = room.id;
  f.name = room.name;
  f.lights = uint32_t(room.lights.size());
  for (const Light& l : room.lights) {
    f.emitting_lights += l.power.x > 0 || l.power.y > 0 || l.power.z > 0 ? 1 : 0;
    f.light_powers.push_back(l.power);
  }
  for (const Portal& p : room.portals) f.portal_neighbours.push_back(p.neighbour);
  for (uint16_t m : room.triangle_material) {
    if (m == kPortalMaterial || m >= room.materials.size()) continue;
    const Material& mat = room.materials[m];
    const bool reflects = MaxComponent(mat.albedo) > 0;
    f.reflects |= reflects;
    if (mat.kind == MaterialKind::kMirror) {
      f.mirror_triangles++;
      f.reflecting_mirror |= reflects;
    }
  }
  return f;
}

}  // namespace cellar
