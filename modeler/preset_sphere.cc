// sphere: an integrating sphere, the second analytic test scene. One room, a closed sphere of
// radius kSphereRadius = 1 m centred on the origin, every triangle diffuse with the same albedo
// rho (default 0.5), lit by one isotropic 100 W point light at the centre or moved off it along
// +x. Whatever the light's place, the light reflected once or more is uniform over the wall:
// every bounce spreads the power it reflects uniformly over a sphere, so the indirect irradiance
// is rho Phi / (4 pi R^2 (1 - rho)) everywhere; with the light at the centre the direct part is
// uniform too, Phi / (4 pi R^2), and the total Phi / (4 pi R^2 (1 - rho)).
//
// The wall is an octahedron whose faces are cut into kSphereSubdivision^2 triangles each and
// whose vertices are pushed onto the sphere: 8 * 64^2 = 32,768 triangles with edges of 1.6 to
// 3.2 cm. A triangle's plane lies at most about 2e-4 R inside the sphere (its sagitta, (edge /
// sqrt(3))^2 / (2 R)), so the irradiance of the faceted wall differs from the sphere's by about
// that much relative, a hundred times below what the tests resolve; tests/render/sphere_test.cc
// measures it on the mesh (its area against 4 pi R^2).

#include <cmath>
#include <cstdio>
#include <string>

#include "modeler/presets.h"
#include "modeler/room_builder.h"

namespace cellar {
namespace {

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

Status GenerateSphere(float albedo, double light_offset, BuildingWriter* writer,
                      PresetResult* result) {
  if (!(albedo >= 0 && albedo <= kSphereMaxAlbedo)) {
    return Status::InvalidArgument("--albedo must be in [0, " + Number(kSphereMaxAlbedo) +
                                   "], not " + Number(albedo));
  }
  if (!(light_offset >= 0 && light_offset <= kSphereMaxLightOffset)) {
    return Status::InvalidArgument("--light-offset must be in [0, " +
                                   Number(kSphereMaxLightOffset) + "] m, not " +
                                   Number(light_offset));
  }
  writer->set_total_rooms(1);
  const double R = kSphereRadius;
  const int n = kSphereSubdivision;
  RoomBuilder b(0, "sphere", 0, Vec3d{0, 0, 0});
  Material wall;
  wall.albedo = {albedo, albedo, albedo};
  wall.name = "sphere wall";
  const uint16_t m = b.AddMaterial(wall);
  // The octahedron's 8 faces, each (a, b, c) with a, b, c unit axis vectors.
  const Vec3d axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  auto on_sphere = [&](Vec3d p) {
    const double len = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    return Vec3d{p.x * R / len, p.y * R / len, p.z * R / len};
  };
  for (int sx = 0; sx < 2; ++sx) {
    for (int sy = 0; sy < 2; ++sy) {
      for (int sz = 0; sz < 2; ++sz) {
        const Vec3d A = axes[sx], B = axes[2 + sy], C = axes[4 + sz];
        // Barycentric grid point (i, j): A + (B - A) i / n + (C - A) j / n, i + j <= n.
        auto grid = [&](int i, int j) {
          const double u = double(i) / n, v = double(j) / n, w = 1 - u - v;
          return on_sphere(Vec3d{A.x * w + B.x * u + C.x * v, A.y * w + B.y * u + C.y * v,
                                 A.z * w + B.z * u + C.z * v});
        };
        for (int i = 0; i < n; ++i) {
          for (int j = 0; i + j < n; ++j) {
            b.AddTriangle(grid(i, j), grid(i + 1, j), grid(i, j + 1), m);
            if (i + j + 1 < n) b.AddTriangle(grid(i + 1, j), grid(i + 1, j + 1), grid(i, j + 1), m);
          }
        }
      }
    }
  }
  b.AddPointLight(0, {light_offset, 0, 0}, {kSpherePower, kSpherePower, kSpherePower});
  if (b.dropped_triangles() != 0) {
    return Status::InvalidArgument("sphere: " + std::to_string(b.dropped_triangles()) +
                                   " degenerate triangles");
  }
  CELLAR_RETURN_IF_ERROR(writer->WriteRoom(b.Finish()));

  View view;
  view.name = "default";
  view.room = 0;
  view.eye = {-0.6 * R, -0.3 * R, 0.2 * R};
  view.target = {0.6 * R, 0.4 * R, -0.1 * R};
  view.vertical_fov_degrees = 80.0f;
  result->floors = 1;
  result->views = {view};
  return Status::OK();
}

}  // namespace cellar
