#include "cli/errors.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>

namespace cellar {

std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

Status RoomNotFound(uint32_t room, uint32_t room_count) {
  return Status::NotFound("room " + std::to_string(room) + " does not exist (the building has " +
                          std::to_string(room_count) + " rooms)");
}

namespace {
// The subcommand being run, for Fail's prefix (set once, before its callback runs).
std::string& RunningCommand() {
  static std::string command;
  return command;
}
}  // namespace

void SetRunningCommand(std::string_view command) { RunningCommand() = std::string(command); }

int Fail(const Status& s) {
  const std::string& command = RunningCommand();
  const std::string name = command.empty() ? "cellar" : "cellar " + command;
  std::fprintf(stderr, "%s: %s\n", name.c_str(), OneLine(s.ToString()).c_str());
  return kExitFailure;
}

int FailIn(std::string_view command, std::string_view message) {
  const std::string name = command.empty() ? "cellar" : "cellar " + std::string(command);
  std::fprintf(stderr, "%s: %s\n", name.c_str(), OneLine(std::string(message)).c_str());
  return kExitFailure;
}

int FailIn(std::string_view command, const Status& s) { return FailIn(command, s.message()); }

int FailUsage(std::string_view command, std::string_view message) {
  const std::string name = command.empty() ? "cellar" : "cellar " + std::string(command);
  std::fprintf(stderr, "%s: %s (see %s --help)\n", name.c_str(),
               OneLine(std::string(message)).c_str(), name.c_str());
  return kExitUsage;
}

void ExitWith(int exit_code) {
  if (exit_code != kExitSuccess) throw CLI::RuntimeError(exit_code);
}

}  // namespace cellar
