#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "base/math.h"

namespace cellar {
namespace {

std::string Format(Vec3d v) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.3f, %.3f, %.3f)", v.x, v.y, v.z);
  return buf;
}

}  // namespace

Status MakeCameraFrame(const RenderOptions& o, const Room& room, CameraFrame* cam) {
  Bounds3f b;
  for (const Vec3f& v : room.vertices) b.Extend(v);
  const Vec3d eye_local = o.camera.eye - room.origin;
  const Vec3d lo = room.origin + Vec3d(b.lo), hi = room.origin + Vec3d(b.hi);
  if (b.Empty() || eye_local.x < b.lo.x || eye_local.y < b.lo.y || eye_local.z < b.lo.z ||
      eye_local.x > b.hi.x || eye_local.y > b.hi.y || eye_local.z > b.hi.z) {
    return Status::InvalidArgument("camera eye " + Format(o.camera.eye) + " is outside room " +
                                   std::to_string(room.id) + " '" + room.name + "' (bounds " +
                                   Format(lo) + " to " + Format(hi) + ")");
  }
  const Vec3d fd = o.camera.target - o.camera.eye;
  const double flen = std::sqrt(fd.x * fd.x + fd.y * fd.y + fd.z * fd.z);
  if (!(flen > 0)) return Status::InvalidArgument("camera target equals its eye");
  cam->eye = eye_local.ToFloat();
  cam->forward = Vec3d(fd.x / flen, fd.y / flen, fd.z / flen).ToFloat();
  const Vec3f right = Cross(cam->forward, o.camera.up);
  if (!(Length(right) > 1e-6f)) {
    return Status::InvalidArgument("camera up vector is parallel to the view direction");
  }
  cam->right = Normalize(right);
  cam->up = Cross(cam->right, cam->forward);
  cam->tan_half_fov = std::tan(o.camera.vertical_fov_degrees * kPiF / 360.0f);
  cam->aspect = float(o.width) / float(o.height);
  cam->ortho_half_height = o.camera.ortho_height > 0 ? 0.5f * o.camera.ortho_height : 0.0f;
  return Status::OK();
}

CameraSpec PlanCamera(uint32_t room, Vec3d lo, Vec3d hi, int width, int height) {
  CameraSpec c;
  c.room = room;
  c.eye = {0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), hi.z - kPlanEyeBelowTop};
  c.target = {c.eye.x, c.eye.y, c.eye.z - 1};
  c.up = {0, 1, 0};
  const double aspect = double(width) / double(height);
  c.ortho_height = float(std::max(hi.y - lo.y, (hi.x - lo.x) / aspect));
  return c;
}

}  // namespace cellar
