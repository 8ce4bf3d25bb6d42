// `cellar probe`: irradiance and illuminance at surface points, from a traced building's photon
// maps (render/probe.h). The point syntax is parsed by cli/probe_args.h.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "render/probe.h"

namespace cellar {

struct ProbeCommandOptions {
  std::string db;
  std::string room;                      // a number or a name (cli/room_args.h)
  std::vector<std::string> point_words;  // 6 per --point, checked by ParseProbePointArgs
  std::string points_file;
  std::vector<std::string> plane_words;  // 11, checked by ParseProbePlaneArgs
  ProbeOptions options;
  bool json = false;
};

// Registers `probe` on `app`: its options and the callback that runs it.
void SetupProbeCommand(CLI::App& app);

// Runs it (read-only): the exit code (cli/errors.h), after one line on stderr when it is not 0.
// Malformed --point or --plane numbers, or no point at all, are usage errors (kExitUsage).
int RunProbeCommand(const ProbeCommandOptions& options);

}  // namespace cellar
