#include "accel/uniform_grid.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace cellar {
namespace {

std::string Thousands(uint64_t v) {
  const std::string digits = std::to_string(v);
  std::string s;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) s.push_back(',');
    s.push_back(digits[i]);
  }
  return s;
}

// Margin by which cell boxes grow when triangles are binned (and the grid's bounds when rays are
// clipped against it): a hit computed a few ulps outside a cell is still found in that cell.
float GridMargin(Vec3f lo, Vec3f hi) {
  const float extent = MaxComponent(hi - lo);
  return 1e-5f * std::max(extent, 1.0f);
}

// Separating-axis test of a triangle against an axis-aligned box (Akenine-Moeller 2001), in
// double: true when they overlap (touching counts).
bool TriangleOverlapsBox(const double center[3], const double half[3], const Vec3f& a,
                         const Vec3f& b, const Vec3f& c) {
  double v[3][3];
  for (int k = 0; k < 3; ++k) {
    v[0][k] = double(a[k]) - center[k];
    v[1][k] = double(b[k]) - center[k];
    v[2][k] = double(c[k]) - center[k];
  }
  // 1. The box's face normals: the triangle's bounds against the box.
  for (int k = 0; k < 3; ++k) {
    const double mn = std::min({v[0][k], v[1][k], v[2][k]});
    const double mx = std::max({v[0][k], v[1][k], v[2][k]});
    if (mn > half[k] || mx < -half[k]) return false;
  }
  double e[3][3];
  for (int k = 0; k < 3; ++k) {
    e[0][k] = v[1][k] - v[0][k];
    e[1][k] = v[2][k] - v[1][k];
    e[2][k] = v[0][k] - v[2][k];
  }
  // 2. The triangle's plane.
  const double n[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                       e[0][0] * e[1][1] - e[0][1] * e[1][0]};
  const double d = n[0] * v[0][0] + n[1] * v[0][1] + n[2] * v[0][2];
  const double r = half[0] * std::abs(n[0]) + half[1] * std::abs(n[1]) + half[2] * std::abs(n[2]);
  if (std::abs(d) > r) return false;
  // 3. The nine cross products of box axes and triangle edges.
  for (int i = 0; i < 3; ++i) {       // edge
    for (int ax = 0; ax < 3; ++ax) {  // box axis
      // axis = unit(ax) x e[i]
      double axis[3] = {0, 0, 0};
      const int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
      axis[a1] = -e[i][a2];
      axis[a2] = e[i][a1];
      double p[3];
      for (int k = 0; k < 3; ++k) p[k] = axis[0] * v[k][0] + axis[1] * v[k][1] + axis[2] * v[k][2];
      const double mn = std::min({p[0], p[1], p[2]}), mx = std::max({p[0], p[1], p[2]});
      const double rad =
          half[0] * std::abs(axis[0]) + half[1] * std::abs(axis[1]) + half[2] * std::abs(axis[2]);
      if (mn > rad || mx < -rad) return false;
    }
  }
  return true;
}

// The watertight ray-triangle test (Woop, Benthin & Wald 2013): the per-ray part. Coordinates are
// read through arrays indexed by the permuted axes (kx, ky, kz), not through Vec3f::operator[],
// whose selects cost more than the test itself.
struct WatertightRay {
  int kx, ky, kz;
  float sx, sy;
  float origin[3];
  float dir[3];
  explicit WatertightRay(Vec3f o, Vec3f d) : origin{o.x, o.y, o.z}, dir{d.x, d.y, d.z} {
    const float ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
    kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
    kx = (kz + 1) % 3;
    ky = (kx + 1) % 3;
    if (dir[kz] < 0.0f) std::swap(kx, ky);  // keeps the winding, so the sign test is consistent
    sx = dir[kx] / dir[kz];
    sy = dir[ky] / dir[kz];
  }
  // Distance to the triangle (v0, v1, v2), when hit with t in [t_min, t_max].
  bool Hit(const Vec3f& v0, const Vec3f& v1, const Vec3f& v2, float t_min, float t_max,
           float* t) const {
    const float a[3] = {v0.x - origin[0], v0.y - origin[1], v0.z - origin[2]};
    const float b[3] = {v1.x - origin[0], v1.y - origin[1], v1.z - origin[2]};
    const float c[3] = {v2.x - origin[0], v2.y - origin[1], v2.z - origin[2]};
    const float ax = a[kx] - sx * a[kz], ay = a[ky] - sy * a[kz];
    const float bx = b[kx] - sx * b[kz], by = b[ky] - sy * b[kz];
    const float cx = c[kx] - sx * c[kz], cy = c[ky] - sy * c[kz];
    float u = cx * by - cy * bx;
    float w = bx * ay - by * ax;
    float vv = ax * cy - ay * cx;
    if (u == 0.0f || vv == 0.0f || w == 0.0f) {  // on an edge in float: decide in double
      u = float(double(cx) * double(by) - double(cy) * double(bx));
      vv = float(double(ax) * double(cy) - double(ay) * double(cx));
      w = float(double(bx) * double(ay) - double(by) * double(ax));
    }
    if ((u < 0.0f || vv < 0.0f || w < 0.0f) && (u > 0.0f || vv > 0.0f || w > 0.0f)) return false;
    if (u + vv + w == 0.0f) return false;
    // The distance from the triangle's plane, as Embree's robust intersector computes it. The
    // test's own t, the barycentric mean of the vertices' distances along the ray, cancels
    // catastrophically for a large triangle hit close to the origin: 0.1 mm above the floor of
    // the Tower's 157 m corridor it came out centimetres off, often negative, and the photon went
    // through the floor and escaped (1,123 of 5.4 million paths with --accel grid). For an
    // axis-aligned face the normal has exact zeros and this t is exact.
    const float e1[3] = {v1.x - v0.x, v1.y - v0.y, v1.z - v0.z};
    const float e2[3] = {v2.x - v0.x, v2.y - v0.y, v2.z - v0.z};
    const float ng[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    const float den = dir[0] * ng[0] + dir[1] * ng[1] + dir[2] * ng[2];
    if (den == 0.0f) return false;
    const float tt = (a[0] * ng[0] + a[1] * ng[1] + a[2] * ng[2]) / den;
    if (!(tt >= t_min && tt <= t_max)) return false;
    *t = tt;
    return true;
  }
};

}  // namespace

void BuildRoomGrid(const Room& room, RoomGrid* grid, double density) {
  *grid = RoomGrid();
  grid->room = room.id;
  grid->triangle_count = uint32_t(room.triangles.size());
  const RoomFingerprint fingerprint = FingerprintOf(room);
  grid->geometry_hash = fingerprint.geometry_hash;
  const Bounds3f bounds = fingerprint.bounds;
  grid->bounds_lo = bounds.lo;
  grid->bounds_hi = bounds.hi;

  // Resolution: cells as close to cubes as the room allows, about k^3 N cells in all.
  const Vec3f extent = bounds.hi - bounds.lo;
  const double max_extent = std::max<double>(MaxComponent(extent), 1e-6);
  double ext[3], volume = 1;
  for (int a = 0; a < 3; ++a) {
    ext[a] = std::max<double>(extent[a], max_extent * 1e-3);
    volume *= ext[a];
  }
  const double n = double(std::max<size_t>(room.triangles.size(), 1));
  double factor = std::cbrt(density * density * density * n / volume);
  uint64_t cells;
  for (;;) {
    cells = 1;
    for (int a = 0; a < 3; ++a) {
      const double r = extent[a] > 0 ? std::round(ext[a] * factor) : 1.0;
      grid->resolution[a] = uint32_t(std::clamp<double>(r, 1.0, double(kGridMaxResolution)));
      cells *= grid->resolution[a];
    }
    if (cells <= kGridMaxCells) break;
    factor *= 0.9;
  }

  // Binning: (cell, triangle) pairs, then a counting sort by cell. Triangles are visited in
  // order, so each cell lists its triangles in ascending order.
  const float margin = GridMargin(bounds.lo, bounds.hi);
  double cell_size[3];
  for (int a = 0; a < 3; ++a) {
    cell_size[a] = extent[a] > 0 ? double(extent[a]) / grid->resolution[a] : 1.0;
  }
  auto cell_of = [&](int a, double x) {
    const double f = std::floor((x - double(bounds.lo[a])) / cell_size[a]);
    return uint32_t(std::clamp<double>(f, 0.0, double(grid->resolution[a] - 1)));
  };
  const uint32_t rx = grid->resolution[0], ry = grid->resolution[1];
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  pairs.reserve(room.triangles.size() * 2);
  for (uint32_t t = 0; t < room.triangles.size(); ++t) {
    const Vec3f& a = room.vertices[room.triangles[t].v[0]];
    const Vec3f& b = room.vertices[room.triangles[t].v[1]];
    const Vec3f& c = room.vertices[room.triangles[t].v[2]];
    uint32_t c0[3], c1[3];
    for (int k = 0; k < 3; ++k) {
      c0[k] = cell_of(k, double(std::min({a[k], b[k], c[k]})) - margin);
      c1[k] = cell_of(k, double(std::max({a[k], b[k], c[k]})) + margin);
    }
    const bool single = c0[0] == c1[0] && c0[1] == c1[1] && c0[2] == c1[2];
    for (uint32_t z = c0[2]; z <= c1[2]; ++z) {
      for (uint32_t y = c0[1]; y <= c1[1]; ++y) {
        for (uint32_t x = c0[0]; x <= c1[0]; ++x) {
          if (!single) {
            const uint32_t idx[3] = {x, y, z};
            double center[3], half[3];
            for (int k = 0; k < 3; ++k) {
              center[k] = double(bounds.lo[k]) + (idx[k] + 0.5) * cell_size[k];
              half[k] = 0.5 * cell_size[k] + margin;
            }
            if (!TriangleOverlapsBox(center, half, a, b, c)) continue;
          }
          pairs.emplace_back(x + rx * (y + ry * z), t);
        }
      }
    }
  }
  std::vector<uint32_t> offsets(cells + 1, 0);
  for (const auto& p : pairs) offsets[p.first + 1]++;
  for (uint64_t i = 0; i < cells; ++i) offsets[i + 1] += offsets[i];
  std::vector<uint32_t> indices(pairs.size());
  std::vector<uint32_t> fill(offsets.begin(), offsets.end() - 1);
  for (const auto& p : pairs) indices[fill[p.first]++] = p.second;
  grid->SetCells(offsets, indices);
}

Status CheckGridMatchesRoom(const RoomGrid& grid, const Room& room,
                            const RoomFingerprint* fingerprint) {
  const std::string who = "grid of room " + std::to_string(room.id);
  const std::string fix = ": run `cellar reindex DB`";
  if (grid.room != room.id) {
    return Status::InvalidArgument(who + " was built for room " + std::to_string(grid.room) + fix);
  }
  if (grid.triangle_count != room.triangles.size()) {
    return Status::InvalidArgument(who + " does not match its room (built for " +
                                   Thousands(grid.triangle_count) + " triangles, room has " +
                                   Thousands(room.triangles.size()) + ")" + fix);
  }
  const RoomFingerprint f = fingerprint ? *fingerprint : FingerprintOf(room);
  if (grid.geometry_hash != f.geometry_hash) {
    return Status::InvalidArgument(who +
                                   " does not match its room (built for other geometry: "
                                   "geometry hash differs)" +
                                   fix);
  }
  if (!(grid.bounds_lo == f.bounds.lo) || !(grid.bounds_hi == f.bounds.hi)) {
    return Status::InvalidArgument(who + " does not match its room (its bounds differ)" + fix);
  }
  return Status::OK();
}

std::unique_ptr<UniformGridAccel> UniformGridAccel::Create(const Room& room, RoomGrid&& grid) {
  std::unique_ptr<UniformGridAccel> g(new UniformGridAccel());
  g->vertices_ = room.vertices.data();
  g->triangles_ = room.triangles.data();
  g->triangle_count_ = room.triangles.size();
  g->cell_offsets_ = std::as_const(grid).cell_offsets().data();
  g->narrow_indices_ = grid.index_bytes() == 2;
  g->cell_triangles_ = g->narrow_indices_
                           ? static_cast<const void*>(grid.triangle_indices<uint16_t>().data())
                           : static_cast<const void*>(grid.triangle_indices<uint32_t>().data());
  g->cells_ = grid.ReleaseCells();
  g->lo_ = grid.bounds_lo;
  g->hi_ = grid.bounds_hi;
  for (int a = 0; a < 3; ++a) {
    g->res_[a] = grid.resolution[a];
    const float extent = g->hi_[a] - g->lo_[a];
    g->cell_size_[a] = extent > 0 ? extent / float(g->res_[a]) : 1.0f;
    g->inv_cell_size_[a] = 1.0f / g->cell_size_[a];
  }
  return g;
}

size_t UniformGridAccel::MemoryBytes() const { return cells_.capacity() + sizeof(*this); }

template <bool kAny, typename Index>
bool UniformGridAccel::Traverse(Vec3f o, Vec3f d, float t_near, float t_far, float* t_hit,
                                uint32_t* triangle) const {
  if (triangle_count_ == 0 || !(t_near <= t_far)) return false;
  // Clip the ray to the grid's bounds, grown by the binning margin.
  const float margin = GridMargin(lo_, hi_);
  float t0 = t_near, t1 = t_far;
  for (int a = 0; a < 3; ++a) {
    const float lo = lo_[a] - margin, hi = hi_[a] + margin;
    if (d[a] == 0.0f) {
      if (o[a] < lo || o[a] > hi) return false;
      continue;
    }
    const float inv = 1.0f / d[a];
    float ta = (lo - o[a]) * inv, tb = (hi - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }

  // The DDA's state: current cell, the t of the next cell face per axis, and the t between faces.
  int cell[3], step[3], stop[3];
  float next[3], delta[3];
  for (int a = 0; a < 3; ++a) {
    const float p = o[a] + d[a] * t0;
    const int c = int(std::floor((p - lo_[a]) * inv_cell_size_[a]));
    cell[a] = std::clamp(c, 0, int(res_[a]) - 1);
    if (d[a] > 0.0f) {
      step[a] = 1;
      stop[a] = int(res_[a]);
      next[a] = (lo_[a] + float(cell[a] + 1) * cell_size_[a] - o[a]) / d[a];
      delta[a] = cell_size_[a] / d[a];
    } else if (d[a] < 0.0f) {
      step[a] = -1;
      stop[a] = -1;
      next[a] = (lo_[a] + float(cell[a]) * cell_size_[a] - o[a]) / d[a];
      delta[a] = -cell_size_[a] / d[a];
    } else {
      step[a] = 0;
      stop[a] = -2;
      next[a] = INFINITY;
      delta[a] = INFINITY;
    }
  }

  const WatertightRay ray(o, d);
  const Index* cell_triangles = static_cast<const Index*>(cell_triangles_);
  float best = t_far;
  bool found = false;
  // The cell's linear number moves by a fixed stride per step along each axis.
  const int stride[3] = {step[0], step[1] * int(res_[0]), step[2] * int(res_[0] * res_[1])};
  int c = cell[0] + int(res_[0]) * (cell[1] + int(res_[1]) * cell[2]);
  for (;;) {
    const uint32_t end = cell_offsets_[c + 1];
    for (uint32_t i = cell_offsets_[c]; i < end; ++i) {
      const uint32_t tri = cell_triangles[i];
      float t;
      const Triangle& v = triangles_[tri];
      if (ray.Hit(vertices_[v.v[0]], vertices_[v.v[1]], vertices_[v.v[2]], t_near, best, &t)) {
        if constexpr (kAny) return true;
        // Equal distances (a shared edge): the lower index wins, whatever the cell order.
        if (!found || t < best || tri < *triangle) {
          best = t;
          *triangle = tri;
          found = true;
        }
      }
    }
    const int axis = next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
    const float exit = next[axis];
    if ((found && best <= exit) || exit > t1) break;
    cell[axis] += step[axis];
    if (cell[axis] == stop[axis]) break;
    c += stride[axis];
    next[axis] += delta[axis];
  }
  if (found) *t_hit = best;
  return found;
}

std::optional<RayHit> UniformGridAccel::Intersect(Vec3f o, Vec3f d, float t_near,
                                                  float t_far) const {
  float t;
  uint32_t tri = 0;
  const bool hit = narrow_indices_ ? Traverse<false, uint16_t>(o, d, t_near, t_far, &t, &tri)
                                   : Traverse<false, uint32_t>(o, d, t_near, t_far, &t, &tri);
  if (!hit) return std::nullopt;
  const Triangle& v = triangles_[tri];
  const Vec3f v0 = vertices_[v.v[0]], v1 = vertices_[v.v[1]], v2 = vertices_[v.v[2]];
  const Vec3f n = Cross(v1 - v0, v2 - v0);
  const float len = Length(n);
  return RayHit{t, tri, len > 0 ? n / len : Vec3f{0, 0, 1}};
}

bool UniformGridAccel::Occluded(Vec3f o, Vec3f d, float t_near, float t_far) const {
  float t;
  uint32_t tri;
  return narrow_indices_ ? Traverse<true, uint16_t>(o, d, t_near, t_far, &t, &tri)
                         : Traverse<true, uint32_t>(o, d, t_near, t_far, &t, &tri);
}

}  // namespace cellar
