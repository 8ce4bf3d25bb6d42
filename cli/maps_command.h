// `cellar maps DB [--no-caustic-map] [--rebuild] [--preview]`: one left-balanced kd-tree photon
// map per room, and a caustic one where caustic photons landed (render/map_builder.h); resumable.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "cli/common_options.h"
#include "render/map_builder.h"

namespace cellar {

struct MapsCommandOptions {
  std::string db;
  MapBuildOptions build;
  bool no_caustic_map = false;
  StorageOptions storage;
};

// Registers `maps` on `app`: its options and the callback that runs it.
void SetupMapsCommand(CLI::App& app);

// Runs it: the exit code (cli/errors.h), after one line on stderr when it is not 0.
int RunMapsCommand(const MapsCommandOptions& options);

}  // namespace cellar
