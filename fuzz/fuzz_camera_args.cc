// libFuzzer harness: `cellar render --camera ROOM X Y Z TX TY TZ` parsing (cli/camera_args.h) on
// arbitrary words. The input is split at spaces into words; the parser must accept or refuse them
// with a Status, never crash or hit undefined behaviour (a huge ROOM cast to uint32_t, say), and
// what it accepts must be finite with distinct eye and target.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "cli/camera_args.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cellar;
  std::vector<std::string> words(1);
  for (size_t i = 0; i < size; ++i) {
    if (data[i] == ' ') {
      words.emplace_back();
    } else {
      words.back().push_back(char(data[i]));
    }
  }
  CameraSpec camera;
  if (ParseCameraArgs(words, &camera).ok()) {
    const double v[6] = {camera.eye.x,    camera.eye.y,    camera.eye.z,
                         camera.target.x, camera.target.y, camera.target.z};
    for (double x : v) {
      if (!std::isfinite(x)) std::abort();
    }
    if (camera.eye == camera.target) std::abort();
  }
  return 0;
}
