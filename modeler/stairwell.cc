#include "modeler/stairwell.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace cellar {

void AddStairFlight(RoomBuilder& b, FloorSpace& space, const Palette& p, double floor_z,
                    const StairwellGeometry& s) {
  const double rise = kStairStorey / (kTreads + 1);
  const double rail_x = s.direction > 0 ? s.band_x1 - 0.04 : s.band_x0 + 0.04;
  std::vector<Vec3d> post_tops;
  for (int k = 1; k <= kTreads; ++k) {
    const double y_a = s.foot_y + s.direction * kTreadRun * (k - 1);
    const double y_b = s.foot_y + s.direction * kTreadRun * k;
    const double top = floor_z + k * rise;
    b.AddBox(Frame::At({0, 0, 0}), {s.band_x0, std::min(y_a, y_b), floor_z + 0.002},
             {s.band_x1, std::max(y_a, y_b), top}, p.tiles);
    if (top + 0.9 <= floor_z + 2.65) {
      const Vec3d foot{rail_x, 0.5 * (y_a + y_b), top};
      b.AddCylinder(Frame::At({0, 0, 0}), foot, 0.02, 0.9, 12, p.metal);
      post_tops.push_back(foot + Vec3d{0, 0, 0.9});
    }
  }
  b.AddFrustum(Frame::At({0, 0, 0}), post_tops.front(), post_tops.back(), 0.025, 0.025, 12,
               p.dark_wood);
  const double y_end = s.foot_y + s.direction * kTreadRun * kTreads;
  space.Occupy(Box3{{s.band_x0, std::min(s.foot_y, y_end), floor_z},
                    {s.band_x1, std::max(s.foot_y, y_end), floor_z + kStairStorey}});
  // The foot of the flight stays walkable.
  const double approach = s.foot_y - s.direction * 1.2;
  space.KeepClear(Box3{{s.band_x0, std::min(s.foot_y, approach), floor_z},
                       {s.band_x1, std::max(s.foot_y, approach), floor_z + kStairStorey}});
}

void AddStairwellRailing(RoomBuilder& b, FloorSpace& space, const Palette& p, double floor_z,
                         const StairwellGeometry& s) {
  const double m = 0.10;
  std::vector<std::pair<double, double>> corners;
  if (s.direction > 0) {  // arrives at hole_y1
    corners = {
        {s.hole_x0, s.hole_y0 - m}, {s.hole_x1 + m, s.hole_y0 - m}, {s.hole_x1 + m, s.hole_y1}};
  } else {  // arrives at hole_y0
    corners = {{s.hole_x0 - m, s.hole_y0},
               {s.hole_x0 - m, s.hole_y1 + m},
               {s.hole_x1 + m, s.hole_y1 + m},
               {s.hole_x1 + m, s.hole_y0}};
  }
  const Frame world = Frame::At({0, 0, 0});
  const double base = floor_z + FloorSpace::kFloorLift;
  auto post = [&](double x, double y) {
    b.AddCylinder(world, {x, y, base}, 0.02, 1.0, 12, p.metal);
  };
  post(corners[0].first, corners[0].second);
  for (size_t i = 0; i + 1 < corners.size(); ++i) {
    const auto [x0, y0] = corners[i];
    const auto [x1, y1] = corners[i + 1];
    const double length = std::hypot(x1 - x0, y1 - y0);
    const int spans = int(std::ceil(length / 0.35));
    for (int k = 1; k <= spans; ++k) {
      const double t = double(k) / spans;
      post(x0 + t * (x1 - x0), y0 + t * (y1 - y0));
    }
    for (double z : {0.5, 1.0}) {
      b.AddFrustum(world, {x0, y0, base + z}, {x1, y1, base + z}, 0.02, 0.02, 12, p.dark_wood);
    }
    space.Occupy(Box3{{std::min(x0, x1) - 0.03, std::min(y0, y1) - 0.03, floor_z},
                      {std::max(x0, x1) + 0.03, std::max(y0, y1) + 0.03, base + 1.03}});
  }
  // The landing where the flight arrives stays walkable.
  const double edge = s.direction > 0 ? s.hole_y1 : s.hole_y0;
  const double beyond = edge + s.direction * 1.2;
  space.KeepClear(Box3{{s.hole_x0, std::min(edge, beyond), floor_z},
                       {s.hole_x1, std::max(edge, beyond), floor_z + kStairStorey}});
}

}  // namespace cellar
