// `cellar render DB [--view NAME | --camera ROOM X Y Z TX TY TZ] [...] --out FILE.png`: an image
// rendered room by room through the portals (render/renderer.h).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "cli/common_options.h"
#include "render/renderer.h"

namespace cellar {

struct RenderCommandOptions {
  std::string db, view = "default", out;
  std::vector<std::string> camera;  // ROOM X Y Z TX TY TZ, checked by ParseCameraArgs
  float exposure = 0;               // 0: automatic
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
