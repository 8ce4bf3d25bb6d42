// `cellar plan DB [--json]`: what a trace and a render of the building will simulate, and why
// (tracer/plan.h).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace cellar {

struct PlanCommandOptions {
  std::string db;
  bool json = false;
};

// Registers `plan` on `app`: its options and the callback that runs it.
void SetupPlanCommand(CLI::App& app);

// Runs it (read-only): prints the plan; the exit code (cli/errors.h), after one line on stderr
// when it is not 0.
int RunPlanCommand(const PlanCommandOptions& args);

}  // namespace cellar
