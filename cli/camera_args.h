// The numbers of `cellar render --camera ROOM X Y Z TX TY TZ`, parsed and checked in one place
// (fuzzed by fuzz/fuzz_camera_args.cc).
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "engine/status.h"
#include "render/renderer.h"

namespace cellar {

// Fills camera->room, eye and target from the seven words of --camera. Every word must be a whole
// finite number (strtod syntax, nothing after it); ROOM a whole number in [0, 2^32); the eye and
// the target distinct. Returns InvalidArgument naming the word otherwise, leaving *camera as it
// was. Whether the room exists is the caller's business.
inline Status ParseCameraArgs(const std::vector<std::string>& words, CameraSpec* camera) {
  static const char* const kNames[7] = {"ROOM", "X", "Y", "Z", "TX", "TY", "TZ"};
  if (words.size() != 7) {
    return Status::InvalidArgument("--camera takes 7 numbers, ROOM X Y Z TX TY TZ, not " +
                                   std::to_string(words.size()));
  }
  double v[7];
  for (int i = 0; i < 7; ++i) {
    const std::string& w = words[size_t(i)];
    const char* begin = w.c_str();
    char* end = nullptr;
    errno = 0;
    v[i] = std::strtod(begin, &end);
    if (w.empty() || end != begin + w.size() || !std::isfinite(v[i]) || errno == ERANGE) {
      return Status::InvalidArgument(std::string("--camera ") + kNames[i] +
                                     " must be a finite number, not '" + w + "'");
    }
  }
  // Compared as doubles before any conversion: casting a double outside uint32_t's range to it
  // is undefined behaviour.
  if (!(v[0] >= 0 && v[0] < 4294967296.0 && v[0] == std::floor(v[0]))) {
    return Status::InvalidArgument("--camera ROOM must be a room number, not '" + words[0] + "'");
  }
  if (v[1] == v[4] && v[2] == v[5] && v[3] == v[6]) {
    return Status::InvalidArgument("--camera: the eye and the target are the same point");
  }
  camera->room = uint32_t(v[0]);
  camera->eye = {v[1], v[2], v[3]};
  camera->target = {v[4], v[5], v[6]};
  return Status::OK();
}

}  // namespace cellar
