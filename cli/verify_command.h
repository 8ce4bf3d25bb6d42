// `cellar verify DB [--json]`: every record decoded and every invariant the writers keep checked
// (audit/verify.h); read-only, one snapshot, so it runs beside a trace.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace cellar {

struct VerifyCommandOptions {
  std::string db;
  bool json = false;
};

// Registers `verify` on `app`: its options and the callback that runs it.
void SetupVerifyCommand(CLI::App& app);

// Runs it: kExitSuccess when no problem is found, kExitFailure when one is (each listed on
// stdout) or when the database cannot be read (one line on stderr).
int RunVerifyCommand(const VerifyCommandOptions& options);

}  // namespace cellar
