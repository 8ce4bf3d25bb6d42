#include "cli/reindex_command.h"

#include <unistd.h>

#include <cstdio>
#include <memory>

#include "accel/room_accel_loader.h"
#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "schema/building_db.h"

namespace cellar {

void SetupReindexCommand(CLI::App& app) {
  auto o = std::make_shared<ReindexCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "reindex",
      "Rebuild every room's uniform grid (for --accel grid), e.g. after a grid was refused");
  AddDatabaseArgument(*cmd, &o->db);
  cmd->callback([o] { ExitWith(RunReindexCommand(*o)); });
}

int RunReindexCommand(const ReindexCommandOptions& a) {
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(a.db, BuildingOpenOptions(), &db);
  if (!s.ok()) return Fail(s);
  s = db->env().LockForJob("cellar reindex");
  if (!s.ok()) return Fail(s);
  const bool tty = isatty(STDERR_FILENO);
  GridBuildSummary sum;
  s = BuildGrids(
      *db,
      [&](uint32_t done, uint32_t total) {
        if (tty) std::fprintf(stderr, "\rreindex: %u/%u rooms", done, total);
      },
      &sum);
  if (tty) std::fputc('\n', stderr);
  if (!s.ok()) return Fail(s);
  std::printf("rebuilt %s room grids: %s cells, %s triangle references, %s on disk in %s\n",
              Thousands(sum.rooms).c_str(), Thousands(sum.cells).c_str(),
              Thousands(sum.triangle_references).c_str(), Bytes(sum.stored_bytes).c_str(),
              Duration(sum.seconds).c_str());
  return kExitSuccess;
}

}  // namespace cellar
