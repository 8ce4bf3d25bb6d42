#include "cli/export_command.h"

#include <cstdio>
#include <memory>

#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "cli/room_args.h"
#include "modeler/obj_export.h"
#include "schema/building_db.h"

namespace cellar {

void SetupExportCommand(CLI::App& app) {
  auto o = std::make_shared<ExportCommandOptions>();
  CLI::App* cmd =
      app.add_subcommand("export", "Write the geometry as Wavefront OBJ + MTL (world coordinates)");
  AddDatabaseArgument(*cmd, &o->db);
  cmd->add_option("--obj", o->obj, "OBJ file to write (the .mtl goes beside it)")->required();
  cmd->add_option("--room", o->room_word, "Only this room (number or name)")->type_name("ROOM");
  cmd->callback([o] { ExitWith(RunExportCommand(*o)); });
}

int RunExportCommand(const ExportCommandOptions& a) {
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(a.db, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  std::optional<uint32_t> only_room = a.room;
  if (!a.room_word.empty()) {
    uint32_t room = 0;
    s = ResolveRoom(*db, a.room_word, "--room", &room);
    if (!s.ok()) return Fail(s);
    only_room = room;
  }
  if (only_room && *only_room >= db->meta().room_count) {
    return Fail(RoomNotFound(*only_room, db->meta().room_count));
  }
  ObjExportSummary sum;
  s = ExportObj(*db, a.obj, only_room, &sum);
  if (!s.ok()) return Fail(s);
  std::printf("exported %s rooms, %s triangles, %s portal triangles, %s lights -> %s\n",
              Thousands(sum.rooms).c_str(), Thousands(sum.triangles).c_str(),
              Thousands(sum.portal_triangles).c_str(), Thousands(sum.lights).c_str(),
              a.obj.c_str());
  return kExitSuccess;
}

}  // namespace cellar
