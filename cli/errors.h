// How a `cellar` command ends: its exit code and, when it fails, the one line it prints on
// stderr. Every command reports through these, so that every failure reads the same way.
//
//   0  success
//   1  the command ran and failed, or `verify` found a problem: one line says what
//   2  the command line is wrong (unknown option, bad value, missing argument): nothing was done,
//      one line names the option and points to the command's --help
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "engine/status.h"

namespace cellar {

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

// The exit codes as `cellar --help` and README.md list them.
inline constexpr const char* kExitCodesHelp =
    "Exit codes: 0 success; 1 the command failed (one line on stderr says why; for verify, a "
    "problem was found); 2 the command line is wrong (one line names the option; nothing was "
    "done).";

// NotFound "room N does not exist (the building has M rooms)", for a --room or --camera room
// past the building's last.
Status RoomNotFound(uint32_t room, uint32_t room_count);

// Every failure line starts "cellar COMMAND: " (plain "cellar: " before a command is known).
// The command is set by RunCommandLine (cli/main.cc) once the command line is parsed.
void SetRunningCommand(std::string_view command);

// Prints "cellar COMMAND: CODE: MESSAGE" (Status::ToString) on one line of stderr; returns
// kExitFailure.
int Fail(const Status& s);

// Prints "cellar COMMAND: MESSAGE" (the message without its code) on one line of stderr; returns
// kExitFailure. For refusals that read best with the command's name: "cellar render: --out x.exr:
// only PNG images are written (.png)". "cellar: MESSAGE" when `command` is empty.
int FailIn(std::string_view command, const Status& s);
int FailIn(std::string_view command, std::string_view message);

// Prints "cellar COMMAND: MESSAGE (see cellar COMMAND --help)" on one line of stderr ("cellar:
// MESSAGE (see cellar --help)" when `command` is empty); returns kExitUsage.
int FailUsage(std::string_view command, std::string_view message);

// `text` on one line: each newline becomes a space. A message that spans lines would break the
// one-line rule (what an exception says, say).
std::string OneLine(std::string text);

// Ends a subcommand's callback with `exit_code`: returns for kExitSuccess, throws
// CLI::RuntimeError(exit_code) otherwise, which RunCommandLine (cli/main.cc) turns into the
// process's exit code. The command has printed its line already.
void ExitWith(int exit_code);

}  // namespace cellar
