// Constants shared by every module: each is defined here once.
//
// base/ is the bottom layer: it includes nothing of the project, and every module may include it.
#pragma once

namespace cellar {

// Pi, in double and in float (the float is the double rounded to nearest).
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr float kPiF = float(kPi);
static_assert(kPiF == 3.14159265358979323846f);  // no double rounding

// A ray leaving a surface (a shadow ray, a ray continuing after a portal or a mirror) ignores hits
// closer than this to its start, so that it does not hit the triangle it starts on: 0.1 mm, far
// above float precision at building scale (local coordinates within a room).
inline constexpr float kSurfaceEpsilon = 1e-4f;

}  // namespace cellar
