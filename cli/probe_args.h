// The surface points of `cellar probe`, parsed and checked in one place (fuzzed by
// fuzz/fuzz_probe_args.cc):
//
//   --point X Y Z NX NY NZ                         one point and its surface normal (repeatable)
//   --points FILE                                  one "X Y Z NX NY NZ" per line (spaces, tabs or
//                                                  commas between; '#' starts a comment)
//   --plane OX OY OZ UX UY UZ VX VY VZ NU NV        a rectangle: corner O, edges U and V, sampled
//   at
//                                                  the centres of NU x NV cells, the normal
//                                                  U x V normalised (swap U and V to flip it)
//
// Coordinates are world coordinates in metres (doubles); the probe converts them into the room's
// frame. Every number must be finite (strtod syntax, nothing after it); a normal must not be zero.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "engine/status.h"
#include "render/probe.h"

namespace cellar {

// At most this many points per probe, over every source together (a plane of 1000 x 1000 cells).
inline constexpr uint64_t kMaxProbePoints = 1'000'000;

namespace probe_args_internal {

// A whole finite number; false for anything else (empty, trailing characters, inf, nan, ERANGE).
inline bool ParseFinite(const std::string& w, double* v) {
  if (w.empty()) return false;
  const char* begin = w.c_str();
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(begin, &end);
  return end == begin + w.size() && std::isfinite(*v) && errno != ERANGE;
}

// The unit vector along (x, y, z), computed without overflow or underflow (scaled by the largest
// component first). False for the zero vector.
inline bool UnitVector(double x, double y, double z, Vec3f* out) {
  const double m = std::max(std::fabs(x), std::max(std::fabs(y), std::fabs(z)));
  if (!(m > 0) || !std::isfinite(m)) return false;
  x /= m;
  y /= m;
  z /= m;
  const double len = std::sqrt(x * x + y * y + z * z);
  *out = {float(x / len), float(y / len), float(z / len)};
  return true;
}

// Six words X Y Z NX NY NZ into *point; `what` names them in errors ("--point 2", "f.txt:3").
inline Status ParseOnePoint(const std::string* w, const std::string& what, ProbePoint* point) {
  static const char* const kNames[6] = {"X", "Y", "Z", "NX", "NY", "NZ"};
  double v[6];
  for (int i = 0; i < 6; ++i) {
    if (!ParseFinite(w[i], &v[i])) {
      return Status::InvalidArgument(what + ": " + kNames[i] + " must be a finite number, not '" +
                                     w[i] + "'");
    }
  }
  if (!UnitVector(v[3], v[4], v[5], &point->normal)) {
    return Status::InvalidArgument(what + ": the normal (NX NY NZ) is zero");
  }
  point->position = {v[0], v[1], v[2]};
  return Status::OK();
}

}  // namespace probe_args_internal

// Appends the points of every --point option: `words` holds 6 words per point, in order.
// InvalidArgument naming the point ("--point 2: NY must be a finite number, not 'x'") otherwise;
// *points is left as it was on error.
inline Status ParseProbePointArgs(const std::vector<std::string>& words,
                                  std::vector<ProbePoint>* points) {
  if (words.size() % 6 != 0) {
    return Status::InvalidArgument("--point takes 6 numbers, X Y Z NX NY NZ, per point; got " +
                                   std::to_string(words.size()) + " words");
  }
  if (points->size() + words.size() / 6 > kMaxProbePoints) {
    return Status::InvalidArgument("more than " + std::to_string(kMaxProbePoints) + " points");
  }
  std::vector<ProbePoint> parsed(words.size() / 6);
  for (size_t i = 0; i < parsed.size(); ++i) {
    CELLAR_RETURN_IF_ERROR(probe_args_internal::ParseOnePoint(
        &words[6 * i], "--point " + std::to_string(i + 1), &parsed[i]));
  }
  points->insert(points->end(), parsed.begin(), parsed.end());
  return Status::OK();
}

// Appends the NU x NV points of --plane's 11 words (see the file comment), row by row (V outer, U
// inner). NU and NV are whole numbers >= 1 with NU * NV within kMaxProbePoints; U and V must
// span a rectangle (not zero, not parallel) and every point must be finite.
inline Status ParseProbePlaneArgs(const std::vector<std::string>& words,
                                  std::vector<ProbePoint>* points) {
  static const char* const kNames[11] = {"OX", "OY", "OZ", "UX", "UY", "UZ",
                                         "VX", "VY", "VZ", "NU", "NV"};
  if (words.size() != 11) {
    return Status::InvalidArgument(
        "--plane takes 11 numbers, OX OY OZ UX UY UZ VX VY VZ NU NV, not " +
        std::to_string(words.size()));
  }
  double v[11];
  for (int i = 0; i < 11; ++i) {
    if (!probe_args_internal::ParseFinite(words[size_t(i)], &v[i])) {
      return Status::InvalidArgument(std::string("--plane ") + kNames[i] +
                                     " must be a finite number, not '" + words[size_t(i)] + "'");
    }
  }
  for (int i = 9; i < 11; ++i) {
    // Compared as doubles before any conversion (a double outside uint32_t's range must not be
    // cast to it).
    if (!(v[i] >= 1 && v[i] <= double(kMaxProbePoints) && v[i] == std::floor(v[i]))) {
      return Status::InvalidArgument(std::string("--plane ") + kNames[i] +
                                     " must be a whole number of points >= 1, not '" +
                                     words[size_t(i)] + "'");
    }
  }
  const uint64_t nu = uint64_t(v[9]), nv = uint64_t(v[10]);
  if (nu * nv + points->size() > kMaxProbePoints) {
    return Status::InvalidArgument("--plane: " + std::to_string(nu) + " x " + std::to_string(nv) +
                                   " points, more than " + std::to_string(kMaxProbePoints));
  }
  // The normal from U and V each scaled to a largest component of 1: the direction of U x V,
  // computed without overflow whatever their size.
  Vec3f u_dir, v_dir;
  if (!probe_args_internal::UnitVector(v[3], v[4], v[5], &u_dir) ||
      !probe_args_internal::UnitVector(v[6], v[7], v[8], &v_dir)) {
    return Status::InvalidArgument("--plane: an edge vector (U or V) is zero");
  }
  const Vec3f c = Cross(u_dir, v_dir);
  Vec3f normal;
  if (!(Length(c) > 1e-6f) || !probe_args_internal::UnitVector(c.x, c.y, c.z, &normal)) {
    return Status::InvalidArgument("--plane: the edges U and V are parallel");
  }
  std::vector<ProbePoint> parsed;
  parsed.reserve(size_t(nu * nv));
  for (uint64_t j = 0; j < nv; ++j) {
    const double fv = (double(j) + 0.5) / double(nv);
    for (uint64_t i = 0; i < nu; ++i) {
      const double fu = (double(i) + 0.5) / double(nu);
      ProbePoint p;
      p.position = {v[0] + v[3] * fu + v[6] * fv, v[1] + v[4] * fu + v[7] * fv,
                    v[2] + v[5] * fu + v[8] * fv};
      if (!std::isfinite(p.position.x) || !std::isfinite(p.position.y) ||
          !std::isfinite(p.position.z)) {
        return Status::InvalidArgument("--plane: its points overflow (edges too long)");
      }
      p.normal = normal;
      parsed.push_back(p);
    }
  }
  points->insert(points->end(), parsed.begin(), parsed.end());
  return Status::OK();
}

// Appends the points of a --points file's text, one "X Y Z NX NY NZ" per line; numbers are
// separated by spaces, tabs or commas, '#' starts a comment to the end of the line, blank lines
// are skipped. `name` (the file's path) prefixes errors with the line: "f.txt:3: NY must be ...".
inline Status ParseProbePointsText(const std::string& text, const std::string& name,
                                   std::vector<ProbePoint>* points) {
  std::vector<ProbePoint> parsed;
  size_t line_start = 0;
  uint64_t line_number = 0;
  while (line_start < text.size()) {
    size_t line_end = text.find('\n', line_start);
    if (line_end == std::string::npos) line_end = text.size();
    ++line_number;
    std::string line = text.substr(line_start, line_end - line_start);
    line_start = line_end + 1;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::string words[6];
    int count = 0;
    size_t i = 0;
    const auto is_sep = [](char ch) {
      return ch == ' ' || ch == '\t' || ch == ',' || ch == '\r' || ch == '\v' || ch == '\f';
    };
    const std::string where = name + ":" + std::to_string(line_number);
    while (i < line.size()) {
      while (i < line.size() && is_sep(line[i])) ++i;
      if (i >= line.size()) break;
      size_t j = i;
      while (j < line.size() && !is_sep(line[j])) ++j;
      if (count == 6) {
        return Status::InvalidArgument(where + ": more than 6 numbers (X Y Z NX NY NZ)");
      }
      words[count++] = line.substr(i, j - i);
      i = j;
    }
    if (count == 0) continue;
    if (count != 6) {
      return Status::InvalidArgument(where + ": " + std::to_string(count) +
                                     " numbers, a point takes 6 (X Y Z NX NY NZ)");
    }
    if (points->size() + parsed.size() >= kMaxProbePoints) {
      return Status::InvalidArgument(where + ": more than " + std::to_string(kMaxProbePoints) +
                                     " points");
    }
    ProbePoint p;
    CELLAR_RETURN_IF_ERROR(probe_args_internal::ParseOnePoint(words, where, &p));
    parsed.push_back(p);
  }
  if (parsed.empty()) return Status::InvalidArgument(name + ": no point in the file");
  points->insert(points->end(), parsed.begin(), parsed.end());
  return Status::OK();
}

}  // namespace cellar
