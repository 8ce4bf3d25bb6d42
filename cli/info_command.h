// `cellar info DB [--json]`: the building's figures (the paper's Tables 1 and 2) and the database
// file's space.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace cellar {

struct InfoCommandOptions {
  std::string db;
  bool json = false;
};

// Registers `info` on `app`: its options and the callback that runs it.
void SetupInfoCommand(CLI::App& app);

// Runs it (read-only): the exit code (cli/errors.h), after one line on stderr when it is not 0.
int RunInfoCommand(const InfoCommandOptions& options);

}  // namespace cellar
