// The camera's geometry: where each pixel's ray starts and where it goes, for the perspective
// and orthographic cameras of CameraSpec (render/renderer.h), and the plan view (straight down
// over a box, orthographic) that `cellar render --plan ROOM` asks for.
//
// Image coordinates: sx in [-aspect, aspect] from left to right, sy in [-1, 1] from bottom to
// top, (0, 0) the image's centre; pixel (px, py) with jitter (jx, jy) in [0, 1) is at
// sx = (2 (px + jx) / width - 1) aspect, sy = 1 - 2 (py + jy) / height. A perspective camera's ray
// starts at the eye and goes through forward + right sx tan(fov/2) + up sy tan(fov/2); an
// orthographic camera's starts at eye + right sx h/2 + up sy h/2 (h = CameraSpec::ortho_height)
// and goes along forward. Orthographic rays must start inside the camera's room: a ray whose
// start lies outside it (beyond a wall, past the corner of an L-shaped room) sees nothing in
// particular, and what it shows is not meaningful.
#pragma once

#include "engine/status.h"
#include "render/renderer.h"
#include "schema/room.h"

namespace cellar {

struct CameraFrame {
  Vec3f eye;  // room-local in the camera's room
  Vec3f forward, right, up;
  float tan_half_fov = 0, aspect = 1;
  float ortho_half_height = 0;  // > 0: orthographic, half the image's height in metres
};

// Places options.camera in its room's frame; InvalidArgument when the eye is outside the room's
// bounds, the view direction is degenerate or the up vector is parallel to it.
Status MakeCameraFrame(const RenderOptions& options, const Room& room, CameraFrame* camera);

// The ray at image coordinates (sx, sy) (the file comment): its start in the room's frame and its
// unit direction.
inline void CameraRay(const CameraFrame& cam, float sx, float sy, Vec3f* origin, Vec3f* direction) {
  if (cam.ortho_half_height > 0) {
    *origin =
        cam.eye + cam.right * (sx * cam.ortho_half_height) + cam.up * (sy * cam.ortho_half_height);
    *direction = cam.forward;
    return;
  }
  *origin = cam.eye;
  *direction = Normalize(cam.forward + cam.right * (sx * cam.tan_half_fov) +
                         cam.up * (sy * cam.tan_half_fov));
}

// How far below the box's top a plan view's eye sits (metres): inside the room, under its
// ceiling.
inline constexpr double kPlanEyeBelowTop = 0.01;

// A plan view of the box [lo, hi] (world coordinates) in room `room` for a width x height image:
// orthographic, straight down from kPlanEyeBelowTop under the top of the box at the centre of its
// footprint, north (+y) up the image, the whole footprint in view (its longer side, against the
// image's aspect, fills the image).
CameraSpec PlanCamera(uint32_t room, Vec3d lo, Vec3d hi, int width, int height);

}  // namespace cellar
