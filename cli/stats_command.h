// `cellar stats DB [--room R] [--json]`: the tracer's per-room statistics and the path ledger;
// read-only, so it runs beside a trace (on its last commit).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

namespace cellar {

struct StatsCommandOptions {
  std::string db;
  std::optional<uint32_t> room;  // unset: every room
  std::string room_word;         // --room, a number or a name (cli/room_args.h); sets `room`
  bool json = false;
};

// Registers `stats` on `app`: its options and the callback that runs it.
void SetupStatsCommand(CLI::App& app);

// Runs it: the exit code (cli/errors.h), after one line on stderr when it is not 0.
int RunStatsCommand(const StatsCommandOptions& options);

}  // namespace cellar
