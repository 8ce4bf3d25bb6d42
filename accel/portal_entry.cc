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

Vec3f PortalEntryPoint(const Room& room, uint32_t from, Vec3d local, Vec3f dir, float inset) {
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
  if (best == INFINITY) return local.ToFloat();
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
  Vec3d on;
  if (sa + sb + sc < 1) {
    auto corner = [&](double wa, double wb, double wc) {
      return ScaleD(a, wa) + ScaleD(b, wb) + ScaleD(c, wc);
    };
    on = ClosestOnTriangle(local, corner(1 - sb - sc, sb, sc), corner(sa, 1 - sa - sc, sc),
                           corner(sa, sb, 1 - sa - sb));
  } else {
    on = ScaleD(a + b + c, 1.0 / 3.0);
  }
  const Vec3d n = ScaleD(normal, (DotD(normal, Vec3d(dir)) < 0 ? -1.0 : 1.0) / twice_area);
  return (on + ScaleD(n, inset)).ToFloat();
}

}  // namespace cellar
