#include "tests/support/cellar_command.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "tests/support/files.h"

namespace cellar {

const char* CellarBinary() { return CELLAR_COMMAND; }

CommandResult RunCellarLimited(const std::string& scratch_dir, const std::string& limits,
                               const std::string& args) {
  const std::string out = scratch_dir + "/stdout", err = scratch_dir + "/stderr";
  const std::string cmd = (limits.empty() ? "" : limits + "; ") + std::string(CellarBinary()) +
                          " " + args + " >" + out + " 2>" + err;
  const int rc = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.signaled = WIFSIGNALED(rc) || (WIFEXITED(rc) && WEXITSTATUS(rc) >= 126);
  r.out = ReadFileBytes(out);
  r.err = ReadFileBytes(err);
  return r;
}

CommandResult RunCellar(const std::string& scratch_dir, const std::string& args) {
  return RunCellarLimited(scratch_dir, "", args);
}

CommandResult RunCellarArgv(const std::string& scratch_dir, const std::vector<std::string>& args,
                            int kill_after_ms) {
  const std::string out = scratch_dir + "/stdout", err = scratch_dir + "/stderr";
  const char* binary = CellarBinary();
  pid_t pid = fork();
  if (pid == 0) {
    int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(o, 1);
    dup2(e, 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(binary));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(binary, argv.data());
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
  r.signaled = WIFSIGNALED(status) && !r.killed;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFileBytes(out);
  r.err = ReadFileBytes(err);
  return r;
}

CommandResult RunCellarWatched(const std::string& scratch_dir, const std::vector<std::string>& args,
                               int seconds) {
  CommandResult r = RunCellarArgv(scratch_dir, args, seconds * kSlowdown * 1000);
  if (r.killed) {
    std::string line = "cellar";
    for (const std::string& a : args) line += " " + a;
    ADD_FAILURE() << line << " did not finish within " << seconds * kSlowdown << " s: it hangs";
  }
  return r;
}

void ExpectOneLineError(const CommandResult& r, const std::string& needle,
                        const std::string& context) {
  EXPECT_NE(r.exit_code, 0) << context;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << context << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << context << r.err;
}

void ExpectUsageError(const CommandResult& r, const std::string& command, const std::string& needle,
                      const std::string& context) {
  ExpectOneLineError(r, needle, context);
  EXPECT_EQ(r.exit_code, 2) << context << r.err;
  const std::string see =
      std::string("(see cellar") + (command.empty() ? "" : " " + command) + " --help)\n";
  EXPECT_TRUE(r.err.size() >= see.size() && r.err.substr(r.err.size() - see.size()) == see)
      << context << r.err;
}

}  // namespace cellar
