// `cellar report DB`: the work-plane illuminance of every room (or of the rooms --room names), as
// EN 12464-1 asks for it: floor area, mean, minimum and maximum illuminance and the uniformity
// Emin / Emean, from the work-plane probe on a grid per room (render/work_plane.h); as text,
// CSV or JSON; and with --plan-dir a false-colour floor plan of the illuminance per storey.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "render/probe.h"
#include "render/work_plane.h"

namespace cellar {

enum class ReportFormat : uint8_t { kText, kCsv, kJson };

struct ReportCommandOptions {
  std::string db;
  std::vector<std::string> rooms;  // by number or name; empty: every room
  WorkPlaneOptions plane;
  ProbeOptions probe;
  ReportFormat format = ReportFormat::kText;
  std::string plan_dir;
  std::string scale;              // --scale MIN:MAX for the plans
  std::optional<bool> log_scale;  // --scale-mapping; default linear
  bool progress = true;
};

// Registers `report` on `app`: its options and the callback that runs it.
void SetupReportCommand(CLI::App& app);

// Runs it (read-only on the database): the exit code (cli/errors.h), after one line on stderr
// when it is not 0. Nothing is written to --plan-dir unless every room was probed.
int RunReportCommand(const ReportCommandOptions& options);

}  // namespace cellar
