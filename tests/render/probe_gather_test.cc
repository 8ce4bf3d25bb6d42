// `cellar probe` off the surfaces (render/probe.h, IndirectMethod::kAuto and kGather): direct
// light at points in mid-air, gathering 1 mm above a surface against the surface's density
// estimate, and the points that cannot be probed.
#include <gtest/gtest.h>

#include <cmath>

#include "base/math.h"
#include "modeler/generate.h"
#include "render/map_builder.h"
#include "render/probe.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/traced_building.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

// The box: a 100 W point light at (2, 2, 1.5). At a point in mid-air with unit normal n the
// direct irradiance is I cos(theta) / r^2, I = Phi / (4 pi), nothing in between: exact up to
// float rounding (1e-4 allowed).
TEST(ProbeGather, PointLightInMidAirGivesICosOverR2) {
  TempDir tmp;
  auto db = TracedBuilding(tmp.Sub("box"), "box", 20000);
  const Vec3d light{2, 2, 1.5};
  std::vector<ProbePoint> points;
  for (double x : {0.5, 1.7, 3.2}) {
    for (double z : {0.4, 0.8, 2.6}) {
      for (Vec3f n : {Vec3f{0, 0, 1}, Vec3f{0, 0, -1}, Normalize(Vec3f{1, 0.5f, 0.2f})}) {
        points.push_back({{x, 1.1, z}, n});
      }
    }
  }
  ProbeOptions o;
  o.gather_rays = 16;
  std::vector<ProbeResult> r;
  ASSERT_OK(ProbeRoom(*db, 0, points, o, &r));
  for (const ProbeResult& x : r) {
    EXPECT_TRUE(x.gathered) << "a point in mid-air is gathered";
    const Vec3d p = x.point.position;
    const Vec3d to = light - p;
    const double r2 = to.x * to.x + to.y * to.y + to.z * to.z;
    const double cos =
        (to.x * x.point.normal.x + to.y * x.point.normal.y + to.z * x.point.normal.z) /
        std::sqrt(r2);
    const double exact = 100.0 / (4 * kPi) * std::max(0.0, cos) / r2;
    EXPECT_NEAR(x.direct.x, exact, 1e-4 * exact + 1e-9);
    EXPECT_GT(x.indirect.x, 0) << "every point sees lit walls";
  }
}

// 1 mm above the floor and the walls, gathering sees the rest of the room; the surface's own
// density estimate of its reflected photons must agree. Both with the Epanechnikov kernel
// (unbiased for a uniform or linear density). Noise: the density estimate has relative standard
// deviation about sqrt(4/3) / sqrt(n) for n photons (render/irradiance.h; sphere_test.cc), the
// gather its own standard error (ProbeResult::gather_std_error); independent, so the difference is
// allowed 5 sigma of the two together (P(|z| > 5) = 6e-7 per point, 8 points).
TEST(ProbeGather, OneMillimetreAboveASurfaceAgreesWithTheSurfaceEstimate) {
  TempDir tmp;
  auto db = TracedBuilding(tmp.Sub("box"), "box", 400000);
  std::vector<ProbePoint> surface, above;
  const struct {
    Vec3d p;
    Vec3f n;
  } spots[] = {{{1.0, 1.0, 0.0}, {0, 0, 1}},  {{3.0, 2.5, 0.0}, {0, 0, 1}},
               {{0.0, 2.0, 1.0}, {1, 0, 0}},  {{4.0, 1.0, 2.0}, {-1, 0, 0}},
               {{2.0, 0.0, 0.5}, {0, 1, 0}},  {{1.5, 4.0, 2.5}, {0, -1, 0}},
               {{1.0, 3.0, 3.0}, {0, 0, -1}}, {{2.5, 2.5, 3.0}, {0, 0, -1}}};
  for (const auto& s : spots) {
    surface.push_back({s.p, s.n});
    above.push_back({s.p + Vec3d(s.n * 1e-3f), s.n});
  }
  ProbeOptions o;
  o.irradiance.k = 400;
  o.irradiance.filter = IrradianceFilter::kEpanechnikov;
  o.direct = DirectMethod::kRays;
  std::vector<ProbeResult> rs, ra;
  ASSERT_OK(ProbeRoom(*db, 0, surface, o, &rs));
  o.indirect = IndirectMethod::kGather;
  o.gather_rays = 1024;
  ASSERT_OK(ProbeRoom(*db, 0, above, o, &ra));
  for (size_t i = 0; i < surface.size(); ++i) {
    ASSERT_FALSE(rs[i].gathered) << "a point on a surface keeps the density estimate";
    ASSERT_TRUE(ra[i].gathered);
    const double es = rs[i].indirect.x, eg = ra[i].indirect.x;
    const double n = rs[i].photons.photons - rs[i].photons.direct_photons;
    const double sigma_s = es * std::sqrt(4.0 / 3.0 / std::max(1.0, n - 2));
    const double sigma = std::sqrt(sigma_s * sigma_s +
                                   double(ra[i].gather_std_error) * double(ra[i].gather_std_error));
    EXPECT_NEAR(eg, es, 5 * sigma)
        << "point " << i << ": gather " << eg << " +- " << ra[i].gather_std_error << ", surface "
        << es << " +- " << sigma_s << " (" << n << " photons)";
    // The direct part is the same shadow rays 1 mm apart.
    EXPECT_NEAR(ra[i].direct.x, rs[i].direct.x, 2e-3 * rs[i].direct.x + 1e-9);
  }
}

// Points that cannot be probed: one is refused naming it, a grid marks and counts them.
TEST(ProbeGather, PointsOutsideTheRoomOrInsideFurnitureAreNamedOrMarked) {
  TempDir tmp;
  auto db = TracedBuilding(tmp.Sub("two"), "two-rooms", 5000);
  // Room 1's table: top 0.71 to 0.75 m over [5.4, 6.6] x [1.4, 2.6]; the point is inside it.
  const ProbePoint inside_table{{6.0, 2.0, 0.73}, {0, 0, 1}};
  const ProbePoint outside{{1.0, 2.0, 0.5}, {0, 0, 1}};  // in room 0
  const ProbePoint free_air{{5.0, 1.0, 1.0}, {0, 0, 1}};
  std::vector<ProbeResult> r;
  ProbeOptions o;
  o.gather_rays = 16;
  Status s = ProbeRoom(*db, 1, {inside_table}, o, &r);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.ToString().find("point 1 (6.000, 2.000, 0.730) is inside a solid"), std::string::npos)
      << s.ToString();
  s = ProbeRoom(*db, 1, {outside}, o, &r);
  EXPECT_NE(s.ToString().find("point 1 (1.000, 2.000, 0.500) is outside room 1"), std::string::npos)
      << s.ToString();
  o.mark_bad_points = true;
  ASSERT_OK(ProbeRoom(*db, 1, {free_air, inside_table, outside}, o, &r));
  EXPECT_EQ(r[0].problem, PointProblem::kNone);
  EXPECT_GT(r[0].total.x, 0);
  EXPECT_EQ(r[1].problem, PointProblem::kInsideSolid);
  EXPECT_EQ(r[2].problem, PointProblem::kOutsideRoom);
  EXPECT_EQ(r[1].total.x, 0);
  o.gather_rays = 0;
  s = ProbeRoom(*db, 1, {free_air}, o, &r);
  EXPECT_NE(s.ToString().find("--gather-rays must be in [1, 1048576], not 0"), std::string::npos)
      << s.ToString();
}

}  // namespace
}  // namespace cellar
