// libFuzzer harness: `cellar probe`'s point parsing (cli/probe_args.h) on arbitrary bytes. The
// first byte picks the parser: --point words, --plane words, or the text of a --points file
// (the rest of the input, as is); words are split at spaces. Every parser must accept or refuse
// with a Status, never crash or hit undefined behaviour (a huge NU cast to an integer, a normal
// whose length overflows), and what it accepts must be finite points with unit normals, no more
// than kMaxProbePoints of them, and *points untouched on refusal.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "cli/probe_args.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace cellar;
  if (size == 0) return 0;
  const uint8_t mode = data[0] % 3;
  const std::string rest(reinterpret_cast<const char*>(data + 1), size - 1);
  std::vector<std::string> words(1);
  for (char c : rest) {
    if (c == ' ') {
      words.emplace_back();
    } else {
      words.back().push_back(c);
    }
  }
  // One point already there: a refusal must leave it, an acceptance append after it.
  std::vector<ProbePoint> points = {ProbePoint{{1, 2, 3}, {0, 0, 1}}};
  Status s;
  if (mode == 0) {
    s = ParseProbePointArgs(words, &points);
  } else if (mode == 1) {
    s = ParseProbePlaneArgs(words, &points);
  } else {
    s = ParseProbePointsText(rest, "fuzz", &points);
  }
  if (!s.ok()) {
    if (points.size() != 1) std::abort();
    if (s.ToString().empty()) std::abort();
    return 0;
  }
  if (points.size() < 2 || points.size() > kMaxProbePoints + 1) std::abort();
  if (!(points[0].position == Vec3d{1, 2, 3})) std::abort();
  for (const ProbePoint& p : points) {
    if (!std::isfinite(p.position.x) || !std::isfinite(p.position.y) ||
        !std::isfinite(p.position.z)) {
      std::abort();
    }
    const double len = std::sqrt(double(p.normal.x) * p.normal.x + double(p.normal.y) * p.normal.y +
                                 double(p.normal.z) * p.normal.z);
    if (!(std::fabs(len - 1) < 1e-5)) std::abort();
  }
  return 0;
}
