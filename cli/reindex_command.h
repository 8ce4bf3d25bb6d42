// `cellar reindex DB`: every room's uniform grid (accel/uniform_grid.h) built again from its
// room, for `--accel grid` and the tracer's grid visits, e.g. after `verify` refused a grid.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace cellar {

struct ReindexCommandOptions {
  std::string db;
};

// Registers `reindex` on `app`: its options and the callback that runs it.
void SetupReindexCommand(CLI::App& app);

// Runs it: the exit code (cli/errors.h), after one line on stderr when it is not 0.
int RunReindexCommand(const ReindexCommandOptions& options);

}  // namespace cellar
