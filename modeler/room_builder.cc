#include "modeler/room_builder.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <utility>

#include "base/math.h"

namespace cellar {
namespace {

double Coord(const Vec3d& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }

Vec3d Scale(Vec3d v, double s) { return {v.x * s, v.y * s, v.z * s}; }
double DotD(Vec3d a, Vec3d b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3d CrossD(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Vec3d NormalizeD(Vec3d v) { return Scale(v, 1.0 / std::sqrt(DotD(v, v))); }

// A rectangle in a wall's tangent coordinates.
struct Piece {
  double a0, a1, b0, b1;
};

Vec3d WallPoint(const Wall& wall, double a, double b) {
  double c[3];
  const std::array<int, 2> ax = TangentAxes(wall.normal_axis);
  c[wall.normal_axis] = wall.plane;
  c[ax[0]] = a;
  c[ax[1]] = b;
  return {c[0], c[1], c[2]};
}

std::string DescribeWall(const Wall& wall) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "wall %c=%g [%g, %g] x [%g, %g]", "xyz"[wall.normal_axis],
                wall.plane, wall.a0, wall.a1, wall.b0, wall.b1);
  return buf;
}

// The wall's openings sorted along a, checked to lie inside the face and apart from each other.
Status SortedOpenings(const Wall& wall, std::vector<WallOpening>* sorted) {
  *sorted = wall.openings;
  std::sort(sorted->begin(), sorted->end(),
            [](const WallOpening& x, const WallOpening& y) { return x.a0 < y.a0; });
  for (size_t i = 0; i < sorted->size(); ++i) {
    const WallOpening& h = (*sorted)[i];
    if (!(h.a0 < h.a1 && h.b0 < h.b1 && h.a0 >= wall.a0 && h.a1 <= wall.a1 && h.b0 >= wall.b0 &&
          h.b1 <= wall.b1)) {
      return Status::InvalidArgument(DescribeWall(wall) + ": opening [" + std::to_string(h.a0) +
                                     ", " + std::to_string(h.a1) + "] x [" + std::to_string(h.b0) +
                                     ", " + std::to_string(h.b1) +
                                     "] is empty or outside the wall");
    }
    if (i > 0 && !((*sorted)[i - 1].a1 < h.a0)) {
      return Status::InvalidArgument(DescribeWall(wall) +
                                     ": openings overlap or touch along the wall");
    }
  }
  return Status::OK();
}

// Cuts the wall minus its holes into rectangles: a full-height strip between holes, and above and
// below each hole a piece exactly as wide as the hole, so no piece corner falls inside a hole edge.
std::vector<Piece> WallPieces(const Wall& wall, const std::vector<WallOpening>& sorted) {
  std::vector<Piece> pieces;
  double a = wall.a0;
  for (const WallOpening& h : sorted) {
    if (h.a0 > a) pieces.push_back({a, h.a0, wall.b0, wall.b1});
    if (h.b0 > wall.b0) pieces.push_back({h.a0, h.a1, wall.b0, h.b0});
    if (h.b1 < wall.b1) pieces.push_back({h.a0, h.a1, h.b1, wall.b1});
    a = h.a1;
  }
  if (a < wall.a1) pieces.push_back({a, wall.a1, wall.b0, wall.b1});
  return pieces;
}

bool OnBoundary(const Piece& p, double a, double b) {
  const bool in_a = a >= p.a0 && a <= p.a1, in_b = b >= p.b0 && b <= p.b1;
  return ((a == p.a0 || a == p.a1) && in_b) || ((b == p.b0 || b == p.b1) && in_a);
}

// The points of `points` on the boundary of `p`, counter-clockwise in (a, b) from (a0, b0).
std::vector<std::pair<double, double>> BoundaryLoop(
    const Piece& p, const std::vector<std::pair<double, double>>& points) {
  std::vector<std::pair<double, double>> bottom, right, top, left;
  for (const auto& [a, b] : points) {
    if (!OnBoundary(p, a, b)) continue;
    if (b == p.b0 && a < p.a1) {
      bottom.push_back({a, b});
    } else if (a == p.a1 && b < p.b1) {
      right.push_back({a, b});
    } else if (b == p.b1 && a > p.a0) {
      top.push_back({a, b});
    } else if (a == p.a0 && b > p.b0) {
      left.push_back({a, b});
    }
  }
  std::sort(bottom.begin(), bottom.end());
  std::sort(right.begin(), right.end(), [](auto& x, auto& y) { return x.second < y.second; });
  std::sort(top.begin(), top.end(), [](auto& x, auto& y) { return x.first > y.first; });
  std::sort(left.begin(), left.end(), [](auto& x, auto& y) { return x.second > y.second; });
  std::vector<std::pair<double, double>> loop;
  for (auto* side : {&bottom, &right, &top, &left})
    loop.insert(loop.end(), side->begin(), side->end());
  return loop;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Frame

Frame Frame::At(Vec3d origin, int quarter_turns) {
  static constexpr double kCos[4] = {1, 0, -1, 0}, kSin[4] = {0, 1, 0, -1};
  const int q = ((quarter_turns % 4) + 4) % 4;
  return Frame{origin, kCos[q], kSin[q]};
}

Frame Frame::Turned(double radians) const {
  const double c = std::cos(radians), s = std::sin(radians);
  return Frame{origin, cos * c - sin * s, sin * c + cos * s};
}

Frame Frame::Child(Vec3d local_origin, int quarter_turns) const {
  const Frame turn = At({}, quarter_turns);
  return Frame{Point(local_origin), cos * turn.cos - sin * turn.sin,
               sin * turn.cos + cos * turn.sin};
}

// ---------------------------------------------------------------------------------------------
// RoomBuilder

namespace {

uint64_t VertexHash(uint32_t x, uint32_t y, uint32_t z) {
  uint64_t h = (uint64_t(x) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(y) * 0xC2B2AE3D27D4EB4Full) ^
               (uint64_t(z) * 0x165667B19E3779F9ull);
  h ^= h >> 29;
  return h * 0xBF58476D1CE4E5B9ull;  // the slot comes from the high bits
}

uint64_t VertexHash(const Vec3f& v) {
  return VertexHash(std::bit_cast<uint32_t>(v.x), std::bit_cast<uint32_t>(v.y),
                    std::bit_cast<uint32_t>(v.z));
}

bool SameBits(const Vec3f& a, const Vec3f& b) {
  return std::bit_cast<uint32_t>(a.x) == std::bit_cast<uint32_t>(b.x) &&
         std::bit_cast<uint32_t>(a.y) == std::bit_cast<uint32_t>(b.y) &&
         std::bit_cast<uint32_t>(a.z) == std::bit_cast<uint32_t>(b.z);
}

}  // namespace

void RoomBuilder::GrowVertexIndex() {
  const size_t size = std::max<size_t>(1024, 2 * vertex_slots_.size());
  const int shift = 64 - std::countr_zero(size);
  vertex_slots_.assign(size, 0);
  for (uint32_t i = 0; i < room_.vertices.size(); ++i) {
    size_t slot = size_t(VertexHash(room_.vertices[i]) >> shift);
    while (vertex_slots_[slot] != 0) slot = (slot + 1) & (size - 1);
    vertex_slots_[slot] = i + 1;
  }
}

uint32_t RoomBuilder::FindOrAddVertex(Vec3f local) {
  if (2 * (room_.vertices.size() + 1) > vertex_slots_.size()) GrowVertexIndex();
  const size_t size = vertex_slots_.size();
  const int shift = 64 - std::countr_zero(size);
  for (size_t slot = size_t(VertexHash(local) >> shift);; slot = (slot + 1) & (size - 1)) {
    const uint32_t held = vertex_slots_[slot];
    if (held == 0) {
      room_.vertices.push_back(local);
      vertex_slots_[slot] = uint32_t(room_.vertices.size());
      return uint32_t(room_.vertices.size() - 1);
    }
    if (SameBits(room_.vertices[held - 1], local)) return held - 1;
  }
}

RoomBuilder::RoomBuilder(uint32_t id, std::string name, uint32_t floor, Vec3d origin) {
  room_.id = id;
  room_.name = std::move(name);
  room_.floor = floor;
  room_.origin = origin;
}

uint16_t RoomBuilder::AddMaterial(const Material& material) {
  for (size_t i = 0; i < room_.materials.size(); ++i) {
    if (room_.materials[i].name == material.name) return uint16_t(i);
  }
  room_.materials.push_back(material);
  return uint16_t(room_.materials.size() - 1);
}

uint32_t RoomBuilder::Vertex(Vec3d p) {
  // Adding +0.0f turns -0.0f into +0.0f, so the two zeros share a vertex.
  const Vec3f local{float(p.x - room_.origin.x) + 0.0f, float(p.y - room_.origin.y) + 0.0f,
                    float(p.z - room_.origin.z) + 0.0f};
  return FindOrAddVertex(local);
}

void RoomBuilder::AddTriangle(Vec3d p0, Vec3d p1, Vec3d p2, uint16_t material) {
  AddTriangle(Triangle{{Vertex(p0), Vertex(p1), Vertex(p2)}}, material);
}

void RoomBuilder::AddTriangle(const Triangle& t, uint16_t material) {
  if (t.v[0] == t.v[1] || t.v[1] == t.v[2] || t.v[0] == t.v[2]) {
    ++dropped_;
    return;
  }
  room_.triangles.push_back(t);
  room_.triangle_material.push_back(material);
}

void RoomBuilder::AddQuad(Vec3d p0, Vec3d p1, Vec3d p2, Vec3d p3, uint16_t material) {
  AddTriangle(p0, p1, p2, material);
  AddTriangle(p0, p2, p3, material);
}

void RoomBuilder::AddBox(const Frame& f, Vec3d lo, Vec3d hi, uint16_t material) {
  auto c = [&](int i, int j, int k) {
    return f.Point({i ? hi.x : lo.x, j ? hi.y : lo.y, k ? hi.z : lo.z});
  };
  // The eight corners, looked up once in the order the six quads below first meet them (so the
  // vertices are numbered as if each quad looked its corners up itself).
  const uint32_t v000 = Vertex(c(0, 0, 0)), v001 = Vertex(c(0, 0, 1)), v011 = Vertex(c(0, 1, 1)),
                 v010 = Vertex(c(0, 1, 0)), v100 = Vertex(c(1, 0, 0)), v110 = Vertex(c(1, 1, 0)),
                 v111 = Vertex(c(1, 1, 1)), v101 = Vertex(c(1, 0, 1));
  auto quad = [&](uint32_t a, uint32_t b, uint32_t cc, uint32_t d) {
    AddTriangle(Triangle{{a, b, cc}}, material);
    AddTriangle(Triangle{{a, cc, d}}, material);
  };
  quad(v000, v001, v011, v010);  // -x
  quad(v100, v110, v111, v101);  // +x
  quad(v000, v100, v101, v001);  // -y
  quad(v010, v011, v111, v110);  // +y
  quad(v000, v010, v110, v100);  // -z
  quad(v001, v101, v111, v011);  // +z
}

void RoomBuilder::AddCylinder(const Frame& f, Vec3d base_centre, double radius, double height,
                              int segments, uint16_t material) {
  AddFrustum(f, base_centre, base_centre + Vec3d{0, 0, height}, radius, radius, segments, material);
}

void RoomBuilder::AddFrustum(const Frame& f, Vec3d p0, Vec3d p1, double r0, double r1, int segments,
                             uint16_t material) {
  const Vec3d axis = NormalizeD(p1 - p0);
  // (t, b, axis) is right-handed, so rings run counter-clockwise about the axis.
  const Vec3d helper = std::abs(axis.z) < 0.9 ? Vec3d{0, 0, 1} : Vec3d{1, 0, 0};
  const Vec3d t = NormalizeD(CrossD(axis, helper));
  const Vec3d b = CrossD(axis, t);
  auto ring = [&](Vec3d c, double r, int i) {
    const double angle = 2 * kPi * double(i % segments) / segments;
    return f.Point(c + Scale(t, r * std::cos(angle)) + Scale(b, r * std::sin(angle)));
  };
  const Vec3d c0 = f.Point(p0), c1 = f.Point(p1);
  for (int i = 0; i < segments; ++i) {
    const Vec3d b0 = ring(p0, r0, i), b1 = ring(p0, r0, i + 1);
    const Vec3d t0 = ring(p1, r1, i), t1 = ring(p1, r1, i + 1);
    if (r0 > 0 && r1 > 0) {
      AddTriangle(b0, b1, t1, material);
      AddTriangle(b0, t1, t0, material);
    } else if (r0 > 0) {
      AddTriangle(b0, b1, c1, material);  // a cone with its apex at p1
    } else {
      AddTriangle(c0, t1, t0, material);  // a cone with its apex at p0
    }
    if (r0 > 0) AddTriangle(c0, b1, b0, material);
    if (r1 > 0) AddTriangle(c1, t0, t1, material);
  }
}

void RoomBuilder::AddSphere(const Frame& f, Vec3d centre, Vec3d radii, int slices, int rings,
                            uint16_t material) {
  auto at = [&](int ring, int slice) {
    const double phi = kPi * ring / rings;
    const double theta = 2 * kPi * double(slice % slices) / slices;
    const double s = std::sin(phi);
    return f.Point(centre + Vec3d{radii.x * s * std::cos(theta), radii.y * s * std::sin(theta),
                                  radii.z * std::cos(phi)});
  };
  const Vec3d north = f.Point(centre + Vec3d{0, 0, radii.z});
  const Vec3d south = f.Point(centre + Vec3d{0, 0, -radii.z});
  for (int i = 0; i < slices; ++i) {
    AddTriangle(north, at(1, i), at(1, i + 1), material);
    for (int j = 1; j + 1 < rings; ++j) {
      AddQuad(at(j, i), at(j + 1, i), at(j + 1, i + 1), at(j, i + 1), material);
    }
    AddTriangle(south, at(rings - 1, i + 1), at(rings - 1, i), material);
  }
}

std::vector<Vec3d> RoomBuilder::WallPoints(const Wall& wall) {
  std::vector<WallOpening> sorted;
  if (!SortedOpenings(wall, &sorted).ok()) return {};
  std::vector<Vec3d> points;
  for (const Piece& p : WallPieces(wall, sorted)) {
    for (double a : {p.a0, p.a1}) {
      for (double b : {p.b0, p.b1}) points.push_back(WallPoint(wall, a, b));
    }
  }
  for (const WallOpening& h : sorted) {
    for (double a : {h.a0, h.a1}) {
      for (double b : {h.b0, h.b1}) points.push_back(WallPoint(wall, a, b));
    }
  }
  return points;
}

Status RoomBuilder::AddWallWithOpenings(const Wall& wall, const std::vector<Vec3d>& seam_points) {
  if (!(wall.a0 < wall.a1 && wall.b0 < wall.b1)) {
    return Status::InvalidArgument(DescribeWall(wall) + ": empty wall");
  }
  std::vector<WallOpening> sorted;
  CELLAR_RETURN_IF_ERROR(SortedOpenings(wall, &sorted));
  const std::vector<Piece> pieces = WallPieces(wall, sorted);
  const std::array<int, 2> ax = TangentAxes(wall.normal_axis);

  // Every point that must become a vertex where it touches a piece, in (a, b).
  std::vector<std::pair<double, double>> points;
  for (const Vec3d& p : WallPoints(wall)) points.push_back({Coord(p, ax[0]), Coord(p, ax[1])});
  for (const Vec3d& p : seam_points) {
    if (Coord(p, wall.normal_axis) != wall.plane) continue;
    points.push_back({Coord(p, ax[0]), Coord(p, ax[1])});
  }
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());

  // A portal is two triangles on its four corners; another vertex on its edge would be a T-gap.
  for (const WallOpening& h : sorted) {
    const Piece hole{h.a0, h.a1, h.b0, h.b1};
    for (const auto& [a, b] : points) {
      const bool corner = (a == h.a0 || a == h.a1) && (b == h.b0 || b == h.b1);
      if (!corner && OnBoundary(hole, a, b)) {
        char buf[96];
        std::snprintf(buf, sizeof(buf), ": a vertex at (%g, %g) splits the edge of opening", a, b);
        return Status::InvalidArgument(DescribeWall(wall) + buf);
      }
    }
  }

  // Counter-clockwise in (a, b) faces +normal_axis except on walls of constant y, where
  // Cross(x, z) = -y.
  const bool ccw_faces_positive = wall.normal_axis != 1;
  const bool reverse = ccw_faces_positive != wall.faces_positive;
  for (const Piece& p : pieces) {
    std::vector<std::pair<double, double>> loop = BoundaryLoop(p, points);
    if (reverse) std::reverse(loop.begin(), loop.end());
    auto at = [&](const std::pair<double, double>& q) {
      return WallPoint(wall, q.first, q.second);
    };
    if (loop.size() == 4) {
      // Pieces without extra vertices are split along the diagonal from their first corner.
      AddQuad(at(loop[0]), at(loop[1]), at(loop[2]), at(loop[3]), wall.material);
    } else {
      // Extra vertices lie on straight edges; a fan from the centre never makes a sliver of zero
      // area, which a fan from a corner would.
      const Vec3d centre = WallPoint(wall, 0.5 * (p.a0 + p.a1), 0.5 * (p.b0 + p.b1));
      for (size_t i = 0; i < loop.size(); ++i) {
        AddTriangle(centre, at(loop[i]), at(loop[(i + 1) % loop.size()]), wall.material);
      }
    }
  }

  Vec3d facing;
  (wall.normal_axis == 0 ? facing.x : (wall.normal_axis == 1 ? facing.y : facing.z)) =
      wall.faces_positive ? 1.0 : -1.0;
  for (const WallOpening& h : sorted) {
    if (!h.neighbour) continue;
    AddPortal(*h.neighbour, WallPoint(wall, h.a0, h.b0), WallPoint(wall, h.a1, h.b0),
              WallPoint(wall, h.a1, h.b1), WallPoint(wall, h.a0, h.b1), facing);
  }
  return Status::OK();
}

Status RoomBuilder::AddShell(Vec3d lo, Vec3d hi, const std::array<uint16_t, 6>& materials,
                             const std::vector<ShellOpening>& openings) {
  std::array<Wall, 6> walls;
  for (int f = 0; f < 6; ++f) {
    Wall& w = walls[f];
    w.normal_axis = f / 2;
    const bool min_side = f % 2 == 0;
    w.plane = Coord(min_side ? lo : hi, w.normal_axis);
    w.faces_positive = min_side;  // into the box
    const std::array<int, 2> ax = TangentAxes(w.normal_axis);
    w.a0 = Coord(lo, ax[0]);
    w.a1 = Coord(hi, ax[0]);
    w.b0 = Coord(lo, ax[1]);
    w.b1 = Coord(hi, ax[1]);
    w.material = materials[f];
  }
  for (const ShellOpening& o : openings) walls[int(o.face)].openings.push_back(o.hole);
  std::vector<Vec3d> points;
  for (const Wall& w : walls) {
    std::vector<Vec3d> p = WallPoints(w);
    points.insert(points.end(), p.begin(), p.end());
  }
  for (const Wall& w : walls) CELLAR_RETURN_IF_ERROR(AddWallWithOpenings(w, points));
  return Status::OK();
}

void RoomBuilder::AddPortal(uint32_t neighbour, Vec3d p00, Vec3d p10, Vec3d p11, Vec3d p01,
                            Vec3d facing) {
  const bool flip = DotD(CrossD(p10 - p00, p11 - p00), facing) < 0;
  PendingPortal portal{neighbour, {}};
  const uint32_t v00 = Vertex(p00), v10 = Vertex(p10), v11 = Vertex(p11), v01 = Vertex(p01);
  if (flip) {
    portal.triangles = {Triangle{{v00, v11, v10}}, Triangle{{v00, v01, v11}}};
  } else {
    portal.triangles = {Triangle{{v00, v10, v11}}, Triangle{{v00, v11, v01}}};
  }
  portals_.push_back(std::move(portal));
}

void RoomBuilder::AddPortalTriangle(uint32_t neighbour, Vec3d p0, Vec3d p1, Vec3d p2) {
  const Triangle t{{Vertex(p0), Vertex(p1), Vertex(p2)}};
  if (t.v[0] == t.v[1] || t.v[1] == t.v[2] || t.v[0] == t.v[2]) {
    ++dropped_;
    return;
  }
  for (PendingPortal& p : portals_) {
    if (p.neighbour == neighbour) {
      p.triangles.push_back(t);
      return;
    }
  }
  portals_.push_back(PendingPortal{neighbour, {t}});
}

void RoomBuilder::AddRectLight(uint32_t id, Vec3d corner, Vec3d edge_u, Vec3d edge_v, Vec3f power) {
  const Vec3d origin = room_.origin;
  Light light;
  light.id = id;
  light.kind = LightKind::kRect;
  light.position = (corner - origin).ToFloat();
  light.edge_u = edge_u.ToFloat();
  light.edge_v = edge_v.ToFloat();
  light.power = power;
  room_.lights.push_back(light);

  const double area = std::sqrt(DotD(CrossD(edge_u, edge_v), CrossD(edge_u, edge_v)));
  Material panel;
  panel.name = "light panel " + std::to_string(id);
  panel.albedo = {0, 0, 0};
  panel.emission = power * float(1.0 / (kPi * area));
  const uint16_t m = AddMaterial(panel);
  AddQuad(corner, corner + edge_u, corner + edge_u + edge_v, corner + edge_v, m);
}

void RoomBuilder::AddPointLight(uint32_t id, Vec3d position, Vec3f power) {
  Light light;
  light.id = id;
  light.kind = LightKind::kPoint;
  light.position = (position - room_.origin).ToFloat();
  light.power = power;
  room_.lights.push_back(light);
}

Room RoomBuilder::Finish() {
  for (const PendingPortal& p : portals_) {
    Portal portal;
    portal.neighbour = p.neighbour;
    portal.first_triangle = uint32_t(room_.triangles.size());
    portal.triangle_count = uint32_t(p.triangles.size());
    room_.triangles.insert(room_.triangles.end(), p.triangles.begin(), p.triangles.end());
    room_.triangle_material.insert(room_.triangle_material.end(), p.triangles.size(),
                                   kPortalMaterial);
    room_.portals.push_back(portal);
  }
  portals_.clear();
  vertex_slots_.clear();
  Room out = std::move(room_);
  room_ = Room();
  return out;
}

}  // namespace cellar
