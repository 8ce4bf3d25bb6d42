// `cellar export DB --obj FILE [--room R]`: the building's geometry as Wavefront OBJ + MTL, in
// world coordinates (modeler/obj_export.h).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

namespace cellar {

struct ExportCommandOptions {
  std::string db, obj;
  std::optional<uint32_t> room;  // unset: every room
  std::string room_word;         // --room, a number or a name (cli/room_args.h); sets `room`
};

// Registers `export` on `app`: its options and the callback that runs it.
void SetupExportCommand(CLI::App& app);

// Runs it (read-only): the exit code (cli/errors.h), after one line on stderr when it is not 0.
int RunExportCommand(const ExportCommandOptions& options);

}  // namespace cellar
