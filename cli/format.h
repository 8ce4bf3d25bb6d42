// Human-readable numbers for the command's output.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "base/format.h"  // Thousands

namespace cellar {

// Bytes with a binary unit: "3.5 MiB".
inline std::string Bytes(uint64_t n) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double v = double(n);
  int u = 0;
  while (v >= 1024 && u < 4) {
    v /= 1024;
    ++u;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", v, units[u]);
  return buf;
}

// Seconds as "1.23 s", or "2m 03s" past a minute.
inline std::string Duration(double s) {
  char buf[32];
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%.2f s", s);
  } else {
    std::snprintf(buf, sizeof buf, "%dm %02ds", int(s) / 60, int(s) % 60);
  }
  return buf;
}

}  // namespace cellar
