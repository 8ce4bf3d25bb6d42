// Running the real `cellar` command from a test, as a user runs it: one run's exit code and
// everything it wrote, through the shell (RunCellar, RunCellarLimited under ulimit) or with an
// exact argument list and an optional SIGKILL (RunCellarArgv), and the checks that a failure was
// reported the way every command reports one (ExpectOneLineError; ExpectUsageError for a wrong
// command line).
//
// REQUIRES: CELLAR_COMMAND is defined as the path of the `cellar` binary (the test's CMake target
// defines it).
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "tests/engine/test_util.h"

namespace cellar {

// What one run of `cellar` did.
struct CommandResult {
  int exit_code = -1;    // the exit status, or -1 when the process did not exit by itself
  bool killed = false;   // true when RunCellarArgv's SIGKILL ended it
  std::string out, err;  // everything it wrote to stdout and to stderr
};

// Runs `cellar <args>` through the shell (`args` is one command line: words split, redirections
// allowed) and waits for it, after the shell commands `limits` (say "ulimit -v 3000000", which
// then applies to this run alone; empty for none). stdout and stderr go through the files
// `stdout` and `stderr` in `scratch_dir`, which each run overwrites.
inline CommandResult RunCellarLimited(const std::string& scratch_dir, const std::string& limits,
                                      const std::string& args) {
  const std::string out = scratch_dir + "/stdout", err = scratch_dir + "/stderr";
  const std::string cmd = (limits.empty() ? "" : limits + "; ") + std::string(CELLAR_COMMAND) +
                          " " + args + " >" + out + " 2>" + err;
  const int rc = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = ReadFileBytes(out);
  r.err = ReadFileBytes(err);
  return r;
}

// RunCellarLimited without limits.
inline CommandResult RunCellar(const std::string& scratch_dir, const std::string& args) {
  return RunCellarLimited(scratch_dir, "", args);
}

// Runs `cellar` with exactly `args` (no shell) and waits for it; when kill_after_ms >= 0 and it
// is still running after that many milliseconds, kills it with SIGKILL (then `killed` is true
// and exit_code -1). Output is captured as by RunCellar, in the same two files of scratch_dir.
inline CommandResult RunCellarArgv(const std::string& scratch_dir,
                                   const std::vector<std::string>& args, int kill_after_ms = -1) {
  const std::string out = scratch_dir + "/stdout", err = scratch_dir + "/stderr";
  pid_t pid = fork();
  if (pid == 0) {
    int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(o, 1);
    dup2(e, 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(CELLAR_COMMAND));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(CELLAR_COMMAND, argv.data());
    _exit(127);
  }
  CommandResult r;
  int status = 0;
  bool exited = false;
  if (kill_after_ms >= 0) {
    auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kill_after_ms);
    while (std::chrono::steady_clock::now() < deadline) {
      if (waitpid(pid, &status, WNOHANG) == pid) {
        exited = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (!exited) kill(pid, SIGKILL);
  }
  if (!exited) waitpid(pid, &status, 0);
  r.killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFileBytes(out);
  r.err = ReadFileBytes(err);
  return r;
}

// Expects a failure reported as every command reports one: a non-zero exit and exactly one line
// on stderr, which contains `needle`. `context` (the command line, say) starts every failure
// message.
inline void ExpectOneLineError(const CommandResult& r, const std::string& needle,
                               const std::string& context = "") {
  EXPECT_NE(r.exit_code, 0) << context;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << context << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << context << r.err;
}

// Expects a usage error (cli/errors.h): exit code 2 and exactly one line on stderr, which
// contains `needle` and ends by pointing to the help of `command` ("(see cellar render --help)";
// "(see cellar --help)" when `command` is empty).
inline void ExpectUsageError(const CommandResult& r, const std::string& command,
                             const std::string& needle, const std::string& context = "") {
  ExpectOneLineError(r, needle, context);
  EXPECT_EQ(r.exit_code, 2) << context << r.err;
  const std::string see =
      std::string("(see cellar") + (command.empty() ? "" : " " + command) + " --help)\n";
  EXPECT_TRUE(r.err.size() >= see.size() && r.err.substr(r.err.size() - see.size()) == see)
      << context << r.err;
}

}  // namespace cellar
