// `cellar render DB [--view NAME | --camera ROOM X Y Z TX TY TZ | --plan ROOM | --plan-storey N]
// [...] --out FILE`:
// an image rendered room by room through the portals (render/renderer.h), written as a tone
// mapped PNG, a linear OpenEXR (render/exr_image.h) or a false-colour luminance PNG with its
// legend (render/false_colour.h). `--list-views` prints the views the building offers.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cli/common_options.h"
#include "render/exr_image.h"
#include "render/false_colour.h"
#include "render/renderer.h"

namespace cellar {

struct RenderCommandOptions {
  std::string db, view = "default", out;
  std::vector<std::string> camera;  // ROOM X Y Z TX TY TZ, checked by ParseCameraArgs
  std::string plan_room;            // --plan: a room by number or name (cli/room_args.h)
  std::optional<uint32_t> plan_storey;  // --plan-storey: a storey (Room::floor)
  std::vector<std::string> up;          // --up X Y Z
  float fov = 0;                        // --fov: vertical, degrees; 0: the view's
  float ortho_height = 0;               // --ortho: image height in metres; 0: perspective
  float exposure = 0;               // 0: automatic
  float ev = 0;                     // --ev: exposure = 2^EV (when given)
  bool ev_given = false;
  ExrPixelType exr_type = ExrPixelType::kFloat;
  std::optional<PhotometricQuantity> false_colour;
  std::string scale;              // --scale MIN:MAX
  std::optional<bool> log_scale;  // --scale-mapping log (true) or linear; default log
  bool list_views = false;
  bool no_direct = false, no_indirect = false;
  AccelOptions accel;
  RenderOptions render;  // camera, direct, indirect, accel and cache_bytes filled from the above
};

// Registers `render` on `app`: its options and the callback that runs it.
void SetupRenderCommand(CLI::App& app);

// Runs it: the exit code (cli/errors.h), after one line on stderr when it is not 0. Before it
// renders, it checks the options, that the image can be written and that the render fits in the
// memory the process can still have (cli/render_checks.h).
int RunRenderCommand(const RenderCommandOptions& options);

}  // namespace cellar
