// `cellar trace DB [...]`: photons traced room by room (tracer/trace.h); an interrupted trace
// resumes where its last commit left it.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "cli/common_options.h"
#include "schema/photon_packing.h"
#include "tracer/trace.h"

namespace cellar {

struct TraceCommandOptions {
  std::string db;
  TraceOptions trace;  // accel, cache_bytes and impact_blocks filled from the options below
  AccelOptions accel;
  StorageOptions storage;
  std::optional<ImpactLayout> impact_layout;  // unset: the default, or the resumed trace's own
  std::optional<Codec> impact_codec;
};

// Registers `trace` on `app`: its options and the callback that runs it.
void SetupTraceCommand(CLI::App& app);

// Runs it: the exit code (cli/errors.h), after one line on stderr when it is not 0.
int RunTraceCommand(const TraceCommandOptions& options);

}  // namespace cellar
