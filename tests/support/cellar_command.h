// Running the built `cellar` command from a test, as a user runs it: one run's exit code and
// everything it wrote, through the shell (RunCellar, RunCellarLimited under ulimit) or with an
// exact argument list and an optional SIGKILL (RunCellarArgv) or a watchdog (RunCellarWatched),
// and the checks that a failure was reported the way every command reports one
// (ExpectOneLineError; ExpectUsageError for a wrong command line).
//
// The binary is the build's `cellar` target (cellar_command.cc is compiled with its path); a test
// program that runs it adds a dependency on that target (add_dependencies(<test> cellar)).
#pragma once

#include <string>
#include <vector>

#include "tests/support/sanitizers.h"

namespace cellar {

// How many times longer than in the Release build a command may take: sanitized builds run it
// several times slower. Watchdog times and kill delays are multiplied by it.
inline constexpr int kSlowdown = kUnderAddressSanitizer ? 6 : 1;

// The path of the `cellar` binary under test.
const char* CellarBinary();

// What one run of `cellar` did.
struct CommandResult {
  int exit_code = -1;     // the exit status, or -1 when the process did not exit by itself
  bool killed = false;    // true when RunCellarArgv's SIGKILL ended it
  bool signaled = false;  // true when another signal ended it (a crash)
  std::string out, err;   // everything it wrote to stdout and to stderr
};

// Runs `cellar <args>` through the shell (`args` is one command line: words split, redirections
// allowed) and waits for it, after the shell commands `limits` (say "ulimit -v 3000000", which
// then applies to this run alone; empty for none). stdout and stderr go through the files
// `stdout` and `stderr` in `scratch_dir`, which each run overwrites. The shell reports a command
// a signal ended as exit status 128 + the signal: `signaled` counts any status above 125 (126 and
// 127: the command could not be run) as one.
CommandResult RunCellarLimited(const std::string& scratch_dir, const std::string& limits,
                               const std::string& args);

// RunCellarLimited without limits.
CommandResult RunCellar(const std::string& scratch_dir, const std::string& args);

// Runs `cellar` with exactly `args` (no shell) and waits for it; when kill_after_ms >= 0 and it
// is still running after that many milliseconds, kills it with SIGKILL (then `killed` is true
// and exit_code -1). Output is captured as by RunCellar, in the same two files of scratch_dir.
CommandResult RunCellarArgv(const std::string& scratch_dir, const std::vector<std::string>& args,
                            int kill_after_ms = -1);

// RunCellarArgv under a watchdog of `seconds` (times kSlowdown): a run still going then is
// killed, and the test fails saying it hangs.
CommandResult RunCellarWatched(const std::string& scratch_dir, const std::vector<std::string>& args,
                               int seconds);

// Expects a failure reported as every command reports one: a non-zero exit and exactly one line
// on stderr, which contains `needle`. `context` (the command line, say) starts every failure
// message.
void ExpectOneLineError(const CommandResult& r, const std::string& needle,
                        const std::string& context = "");

// Expects a usage error (cli/errors.h): exit code 2 and exactly one line on stderr, which
// contains `needle` and ends by pointing to the help of `command` ("(see cellar render --help)";
// "(see cellar --help)" when `command` is empty).
void ExpectUsageError(const CommandResult& r, const std::string& command, const std::string& needle,
                      const std::string& context = "");

}  // namespace cellar
