// `cellar plan DB [--json]`: what a trace and a render of the building will simulate, and why
// (tracer/plan.h).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace cellar {

struct PlanCommandArgs {
  std::string db;
  bool json = false;
};

// Registers the `plan` subcommand on `app`, filling *args when it is parsed.
CLI::App* AddPlanCommand(CLI::App* app, PlanCommandArgs* args);

// Runs it: prints the plan, returns the exit code (1 with a one-line error on failure).
int RunPlanCommand(const PlanCommandArgs& args);

}  // namespace cellar
