// The directions of photon paths: a uniform sphere for point lights, a cosine-weighted hemisphere
// for area lights and diffuse bounces. Shared by the tracer and bench_tracer's bare-Embree
// baseline, so that both sample alike. The azimuth comes from polynomials instead of libm's
// sincosf, which showed in profiles of whole traces: a little faster per direction and closer to
// the exact circle (CirclePoint below; docs/design-measurements.md, "Design figures").
#pragma once

#include <algorithm>
#include <cmath>

#include "schema/vec.h"

namespace cellar {

// The point of the unit circle at azimuth 2 pi u - pi / 4, for u in [0, 1): uniform on the circle
// like 2 pi u, the constant turn being what lets the quadrant reduction below centre each
// quadrant's polynomials on zero. The quadrant q = floor(4 u) and a = (4 u - q - 1/2) pi / 2, in
// [-pi/4, pi/4), give the angle q pi / 2 + a; sin a and cos a are their Taylor polynomials to
// a^9 and a^8, whose truncation (below 1.8e-9 and 2.5e-8 at pi / 4) is under float rounding.
// Branch-free: the quadrant picks among the values with selects.
inline void CirclePoint(float u, float* c, float* s) {
  const float x = 4.0f * u;
  const int q = std::clamp(int(x), 0, 3);
  const float a = (x - float(q) - 0.5f) * 1.57079632679489662f;
  const float a2 = a * a;
  const float sin_a =
      a *
      (1.0f + a2 * (-1.0f / 6 + a2 * (1.0f / 120 + a2 * (-1.0f / 5040 + a2 * (1.0f / 362880)))));
  const float cos_a =
      1.0f + a2 * (-0.5f + a2 * (1.0f / 24 + a2 * (-1.0f / 720 + a2 * (1.0f / 40320))));
  // Turning by q quarter turns: (cos, sin) -> (-sin, cos) for odd q, negated for q >= 2.
  const bool odd = q & 1;
  const float sign = q & 2 ? -1.0f : 1.0f;
  *c = sign * (odd ? -sin_a : cos_a);
  *s = sign * (odd ? cos_a : sin_a);
}

// A direction uniform on the unit sphere.
inline Vec3f UniformSphere(float u1, float u2) {
  const float z = 1.0f - 2.0f * u1;
  const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
  float c, s;
  CirclePoint(u2, &c, &s);
  return {r * c, r * s, z};
}

// A cosine-weighted direction about the unit normal n.
inline Vec3f CosineHemisphere(Vec3f n, float u1, float u2) {
  const float r = std::sqrt(u1);
  float c, s;
  CirclePoint(u2, &c, &s);
  Vec3f t, b;
  OrthonormalBasis(n, &t, &b);
  const float z = std::sqrt(std::max(0.0f, 1.0f - u1));
  return Normalize(t * (r * c) + b * (r * s) + n * z);
}

}  // namespace cellar
