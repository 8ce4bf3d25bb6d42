// `cellar digest DB [--json]`: one hash of the impacts and photon maps in canonical order
// (schema/digest.h), equal for equal results however the trace was run or interrupted.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace cellar {

struct DigestCommandOptions {
  std::string db;
  bool json = false;
};

// Registers `digest` on `app`: its options and the callback that runs it.
void SetupDigestCommand(CLI::App& app);

// Runs it (read-only): the exit code (cli/errors.h), after one line on stderr when it is not 0.
int RunDigestCommand(const DigestCommandOptions& options);

}  // namespace cellar
