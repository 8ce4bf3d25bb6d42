#include "cli/import_command.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "accel/room_accel_loader.h"
#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "cli/generate_command.h"
#include "modeler/import_model.h"
#include "modeler/luminaires.h"
#include "schema/building_db.h"

namespace cellar {

void SetupImportCommand(CLI::App& app) {
  auto o = std::make_shared<ImportCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "import",
      "Import a building from a model file (IFC 2x3 and IFC4; OBJ, glTF, ... as Assimp reads "
      "them) into a new database");
  cmd->footer(
      "Rooms: IFC IfcSpace solids (doors between two spaces are portals, windows openings to the "
      "outside); otherwise OBJ/glTF nodes named room:<name>, portal:<a>:<b>, window:<room>; "
      "otherwise rooms found in the geometry (--rooms find). See docs/tutorial.md.\n\n" +
      cmd->get_footer());
  cmd->add_option("FILE", o->file, "The model file")->required();
  AddDatabaseArgument(*cmd, &o->db, "Database directory to create");
  AddChoiceOption(*cmd, "--doors", &o->doors,
                  Choices<std::string>{{"open", "open"}, {"closed", "closed"}},
                  "Doors between rooms (IFC, found): open (portals, the default) or closed (walls; "
                  "windows stay open)");
  cmd->add_option("--materials", o->materials,
                  "File of `NAME = diffuse R G B | mirror R G B | outside` lines naming the "
                  "model's materials, objects or the shell faces floor, wall, ceiling");
  AddChoiceOption(*cmd, "--lights", &o->lights,
                  Choices<std::string>{{"ceiling", "ceiling"}, {"none", "none"}},
                  "ceiling (default): one 0.6 m square light under each room's ceiling; none");
  cmd->add_option("--light-watts", o->light_watts,
                  "Radiant watts of each ceiling light (default 5, about 3,400 lm at 683 lm/W)")
      ->check(FiniteNumber());
  cmd->add_option("--luminaires", o->luminaires,
                  "A luminaire schedule (JSON: position, aim, lumens or an IES LM-63 file, colour "
                  "temperature; docs/luminaires.md), each luminaire placed in the room containing "
                  "it; it replaces the ceiling lights (as --lights none)");
  AddChoiceOption(*cmd, "--rooms", &o->rooms,
                  Choices<std::string>{{"auto", "auto"}, {"find", "find"}},
                  "auto (default): IfcSpace, else room:<name> groups, else found in the geometry; "
                  "find: found in the geometry whatever the model names (storeys from its "
                  "floors, rooms from cuts above door heads, doors and windows from a cut at "
                  "1.1 m)");
  cmd->add_option("--cell", o->cell,
                  "Grid cell of --rooms find, metres (default 0.05): found walls lie within one "
                  "cell of the model's")
      ->check(CLI::Range(0.005, 1.0));
  AddChoiceOption(*cmd, "--ifc-reader", &o->ifc_reader,
                  Choices<std::string>{{"auto", "auto"}, {"ifcplusplus", "ifcplusplus"}},
                  "Reader of IFC files: auto (default: IFC 2x3 through Assimp, IFC4 and later "
                  "through IFC++) or ifcplusplus (every IFC file through IFC++)");
  cmd->add_flag("--z-up", o->z_up,
                "The model is z-up (default: y-up, as glTF and Assimp's IFC; IFC read by IFC++ is "
                "z-up whatever this says)");
  cmd->callback([o] { ExitWith(RunImportCommand(*o)); });
}

int RunImportCommand(const ImportCommandOptions& a) {
  if (!(a.light_watts > 0)) return FailUsage("import", "--light-watts: must be above 0");
  // The schedule (and its IES files) is read before anything is written.
  LuminaireSchedule schedule;
  if (!a.luminaires.empty()) {
    Status s = ReadLuminaireSchedule(a.luminaires, &schedule);
    if (!s.ok()) return Fail(s);
  }
  // Written beside DB and renamed once complete, as generate does.
  std::string staging;
  std::unique_ptr<BuildingDb> db;
  Status s = CreateStagedDatabase(a.db, ".importing", "import", &staging, &db);
  if (!s.ok()) return Fail(s);
  ImportOptions o;
  o.doors_open = a.doors == "open";
  o.z_up = a.z_up;
  o.rooms = a.rooms;
  o.cell = a.cell;
  o.materials_file = a.materials;
  o.ifc_reader = a.ifc_reader;
  // A schedule replaces the ceiling lights, panels and all: a panel left under a ceiling would
  // also stand between a luminaire and the ceiling in the test of which room holds it.
  o.lights = a.luminaires.empty() ? a.lights : "none";
  o.light_watts = a.light_watts;
  ImportSummary summary;
  s = ImportModel(a.file, o, db.get(), &summary);
  // Placed once the rooms stand (their bounds say which room holds a luminaire), before the grids.
  LuminairePlacement placement;
  if (s.ok() && !schedule.luminaires.empty()) {
    s = PlaceLuminaires(db.get(), schedule, /*keep_existing=*/false, &placement);
  }
  GridBuildSummary grids;
  if (s.ok()) s = BuildGrids(*db, {}, &grids);
  db.reset();
  if (s.ok() && ::rename(staging.c_str(), a.db.c_str()) != 0) {
    s = Status::IOError(a.db + ": cannot move the imported building there from " + staging + ": " +
                        std::strerror(errno));
  }
  if (!s.ok()) {
    RemoveDatabaseFiles(staging);
    return Fail(s);
  }
  // What could not be used, once the building stands (a failure says its one line only).
  for (const std::string& p : summary.problems) std::fprintf(stderr, "import: %s\n", p.c_str());
  for (const std::string& line : summary.found) std::printf("found: %s\n", line.c_str());
  if (!schedule.luminaires.empty()) {
    std::printf("luminaires: %u placed from %s (%s lm in all), replacing the ceiling lights\n",
                placement.luminaires, a.luminaires.c_str(),
                Thousands(uint64_t(placement.lumens + 0.5)).c_str());
    summary.lights = placement.lights;
  }
  char lights[96];
  if (schedule.luminaires.empty()) {
    std::snprintf(lights, sizeof lights, "%u lights of %g W", summary.lights, a.light_watts);
  } else {
    std::snprintf(lights, sizeof lights, "%u lights from the schedule", summary.lights);
  }
  std::printf(
      "imported %s (rooms from %s): %u rooms, %u portals, %u windows, %u outer doors, %u floors, "
      "%s, %s triangles, %llu furniture pieces, %zu problems -> %s\n",
      a.file.c_str(), summary.rooms_from.c_str(), summary.rooms, summary.portals, summary.windows,
      summary.outer_doors, summary.floors, lights, Thousands(summary.triangles).c_str(),
      (unsigned long long)summary.furniture, summary.problems.size(), a.db.c_str());
  return kExitSuccess;
}

}  // namespace cellar
