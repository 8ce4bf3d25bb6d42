#include "accel/portal_entry.h"

#include <cmath>

namespace cellar {
namespace {

double DotD(Vec3d a, Vec3d b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3d ScaleD(Vec3d v, double s) { return {v.x * s, v.y * s, v.z * s}; }
Vec3d CrossD(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
// a + u (b - a) + v (c - a).
Vec3d OnTriangle(Vec3d a, Vec3d b, Vec3d c, double u, double v) {
  return a + ScaleD(b - a, u) + ScaleD(c - a, v);
}

// The point of the triangle (a, b, c) nearest to p (Ericson, Real-Time Collision Detection,
// 5.1.5): the region of p's projection decides between a vertex, an edge and the inside.
Vec3d ClosestOnTriangle(Vec3d p, Vec3d a, Vec3d b, Vec3d c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = DotD(ab, ap), d2 = DotD(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3d bp = p - b;
  const double d3 = DotD(ab, bp), d4 = DotD(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return OnTriangle(a, b, c, d1 / (d1 - d3), 0);
  const Vec3d cp = p - c;
  const double d5 = DotD(ab, cp), d6 = DotD(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return OnTriangle(a, b, c, 0, d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    return b + ScaleD(c - b, (d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double denom = 1 / (va + vb + vc);
  return OnTriangle(a, b, c, vb * denom, vc * denom);
}

}  // namespace

namespace {

// The nearest triangle of `room`'s portals back to `from`, moved `inset` inwards, and the point of
// it nearest to `local`; the unit normal towards `dir`'s side. False when there is no such portal.
struct EntryTriangle {
  Vec3d corner[3];  // the triangle inset (or its centroid three times, if too small)
  Vec3d on;         // the point of it nearest to `local`
  Vec3d n;          // unit normal, on the side `dir` heads to
};

bool FindEntryTriangle(const Room& room, uint32_t from, Vec3d local, Vec3f dir, float inset,
                       EntryTriangle* out) {
  double best = INFINITY;
  Vec3d a, b, c;
  for (const Portal& portal : room.portals) {
    if (portal.neighbour != from) continue;
    for (uint32_t t = portal.first_triangle; t - portal.first_triangle < portal.triangle_count;
         ++t) {
      const Triangle& tri = room.triangles[t];
      const Vec3d ta = Vec3d(room.vertices[tri.v[0]]), tb = Vec3d(room.vertices[tri.v[1]]),
                  tc = Vec3d(room.vertices[tri.v[2]]);
      const Vec3d q = ClosestOnTriangle(local, ta, tb, tc) - local;
      if (DotD(q, q) < best) {
        best = DotD(q, q);
        a = ta, b = tb, c = tc;
      }
    }
  }
  if (best == INFINITY) return false;
  // The triangle with its edges moved `inset` inwards: the points whose barycentric coordinate
  // for each vertex is at least inset / (the vertex's height over the opposite edge). A triangle
  // too small for that (no portal Cellar builds) gives its centroid.
  const Vec3d normal = CrossD(b - a, c - a);
  const double twice_area = std::sqrt(DotD(normal, normal));
  auto share = [&](Vec3d p, Vec3d q) {  // inset / the height over the edge (p, q)
    const Vec3d e = q - p;
    return double(inset) * std::sqrt(DotD(e, e)) / twice_area;
  };
  const double sa = share(b, c), sb = share(c, a), sc = share(a, b);
  if (sa + sb + sc < 1) {
    auto corner = [&](double wa, double wb, double wc) {
      return ScaleD(a, wa) + ScaleD(b, wb) + ScaleD(c, wc);
    };
    out->corner[0] = corner(1 - sb - sc, sb, sc);
    out->corner[1] = corner(sa, 1 - sa - sc, sc);
    out->corner[2] = corner(sa, sb, 1 - sa - sb);
    out->on = ClosestOnTriangle(local, out->corner[0], out->corner[1], out->corner[2]);
  } else {
    out->corner[0] = out->corner[1] = out->corner[2] = out->on = ScaleD(a + b + c, 1.0 / 3.0);
  }
  out->n = ScaleD(normal, (DotD(normal, Vec3d(dir)) < 0 ? -1.0 : 1.0) / twice_area);
  return true;
}

}  // namespace

Vec3f PortalEntryPoint(const Room& room, uint32_t from, Vec3d local, Vec3f dir, float inset) {
  EntryTriangle e;
  if (!FindEntryTriangle(room, from, local, dir, inset, &e)) return local.ToFloat();
  return (e.on + ScaleD(e.n, inset)).ToFloat();
}

Vec3f PortalEntryOnRay(const Room& room, uint32_t from, Vec3d local, Vec3f dir, float inset) {
  EntryTriangle e;
  if (!FindEntryTriangle(room, from, local, dir, inset, &e)) return local.ToFloat();
  // Where the ray's line is `inset` past the portal's plane, if that is at most
  // kMaxAlongRay * inset along it and over the inset triangle.
  constexpr double kMaxAlongRay = 4;
  const Vec3d d(dir);
  const double cos_in = DotD(d, e.n);
  const double along = (double(inset) - DotD(local - e.corner[0], e.n)) / cos_in;
  if (cos_in > 0 && along >= 0 && along <= kMaxAlongRay * double(inset)) {
    const Vec3d p = local + ScaleD(d, along);
    const Vec3d in_plane = p - ScaleD(e.n, double(inset));
    const Vec3d gap = ClosestOnTriangle(in_plane, e.corner[0], e.corner[1], e.corner[2]) - in_plane;
    if (DotD(gap, gap) <= 1e-18) return p.ToFloat();  // over the triangle, to a nanometre
  }
  return (e.on + ScaleD(e.n, inset)).ToFloat();
}

}  // namespace cellar
