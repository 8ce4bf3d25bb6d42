// The `cellar` command: generate a building, trace its photons room by room, build the photon
// maps, render, probe, and query statistics. Each subcommand lives in its own file
// (cli/*_command.h: its options and the callback that runs it); this file wires them together,
// and turns what ends the command line into the exit codes of cli/errors.h: a usage error is one
// line naming the option and exit 2, a failure one line and exit 1, success 0.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <string>

#include "cli/digest_command.h"
#include "cli/errors.h"
#include "cli/export_command.h"
#include "cli/generate_command.h"
#include "cli/import_command.h"
#include "cli/info_command.h"
#include "cli/maps_command.h"
#include "cli/plan_command.h"
#include "cli/probe_command.h"
#include "cli/reindex_command.h"
#include "cli/render_command.h"
#include "cli/report_command.h"
#include "cli/stats_command.h"
#include "cli/trace_command.h"
#include "cli/verify_command.h"
#include "engine/process_memory.h"

#ifndef CELLAR_VERSION
#error "CELLAR_VERSION (the CMake project version) is defined by cli/CMakeLists.txt"
#endif

namespace cellar {
namespace {

// The command line's work, called by main(), which turns what it throws into one line. *command
// receives the subcommand's name once the command line is parsed.
int RunCommandLine(int argc, char** argv, std::string* command) {
  // Room visits and map builds allocate and free buffers of many megabytes over and over: keep
  // them in one heap, faulted in as huge pages (engine/process_memory.h). 256 MiB covers what
  // `cellar trace` allocates on every preset (the peaks in docs/results.md, Table 3).
  PrepareProcessHeap(size_t(256) << 20);
  // Named here, not from argv[0], so that the usage lines read "cellar render ...".
  CLI::App app{
      "cellar: out-of-core photon mapping for large buildings.\n"
      "A building is one database directory. Typical session:\n"
      "  cellar generate --preset lshape DB\n"
      "  cellar trace DB && cellar maps DB\n"
      "  cellar render DB --out image.png\n"
      "  cellar stats DB",
      "cellar"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print help for every command");
  app.set_version_flag("--version", "cellar " CELLAR_VERSION, "Print the version and exit");
  app.footer(std::string(kExitCodesHelp) + " `cellar COMMAND --help` explains a command.");

  SetupGenerateCommand(app);
  SetupImportCommand(app);
  SetupInfoCommand(app);
  SetupPlanCommand(app);
  SetupExportCommand(app);
  SetupTraceCommand(app);
  SetupMapsCommand(app);
  SetupDigestCommand(app);
  SetupRenderCommand(app);
  SetupProbeCommand(app);
  SetupReportCommand(app);
  SetupReindexCommand(app);
  SetupStatsCommand(app);
  SetupVerifyCommand(app);

  // Runs before the subcommand's callback: from here on, what escapes is named by the command.
  app.parse_complete_callback([&] {
    if (!app.get_subcommands().empty()) *command = app.get_subcommands().front()->get_name();
    SetRunningCommand(*command);
  });
  try {
    // The subcommand's callback runs the command inside parse(): it returns for success and
    // throws CLI::RuntimeError with any other exit code (ExitWith, cli/errors.h).
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    // --help, --help-all and --version are ParseErrors that succeed: CLI11 prints them.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    // Everything else is a usage error, named by the subcommand it was found in.
    const std::vector<CLI::App*> parsed = app.get_subcommands();
    if (!parsed.empty()) return FailUsage(parsed.front()->get_name(), e.what());
    // CLI11 reports a first word that is no command as a missing command: name the word.
    if (argc > 1 && argv[1][0] != '-') {
      std::string commands;
      const CLI::App& registered = app;
      for (const CLI::App* sub :
           registered.get_subcommands([](const CLI::App* a) { return !a->get_name().empty(); })) {
        commands += (commands.empty() ? "" : ", ") + sub->get_name();
      }
      return FailUsage(
          "", "'" + std::string(argv[1]) + "' is not a command; the commands are " + commands);
    }
    return FailUsage("", e.what());
  }
  return kExitSuccess;
}

}  // namespace
}  // namespace cellar

int main(int argc, char** argv) {
  // A file size limit (ulimit -f) makes the write that meets it fail with EFBIG, reported as an
  // error like a full disk, rather than killing the process half-way through a file.
  std::signal(SIGXFSZ, SIG_IGN);
  // engine/ and schema/ return Status and throw nothing; what escapes a command is an allocation
  // that failed (std::bad_alloc, from the standard library or a dependency) or a bug, and is one
  // line naming the command, exit 1, like every other error, never an abort. The destructors of
  // the command's objects have run: transactions aborted, temporary files removed.
  std::string command;
  try {
    return cellar::RunCommandLine(argc, argv, &command);
  } catch (const std::bad_alloc&) {
    return cellar::FailIn(command, "out of memory (std::bad_alloc)");
  } catch (const std::exception& e) {
    return cellar::FailIn(command,
                          std::string("internal error, an uncaught exception: ") + e.what());
  } catch (...) {
    return cellar::FailIn(command, "internal error, an uncaught exception of unknown type");
  }
}
