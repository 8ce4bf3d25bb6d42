// `cellar import FILE DB [--doors open|closed] [--materials FILE] [--lights ceiling|none]
// [--light-watts W] [--rooms auto|find] [--cell M] [--ifc-reader auto|ifcplusplus]
// [--z-up]`: a building from a model file (modeler/import_model.h: IFC spaces, `room:` groups of
// OBJ/glTF, or rooms found in the geometry) into a new database, with the uniform grids of its
// rooms.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace cellar {

struct ImportCommandOptions {
  std::string file, db, doors = "open", materials, lights = "ceiling", luminaires, rooms = "auto",
                        ifc_reader = "auto";
  double light_watts = 5, cell = 0.05;
  bool z_up = false;
};

// Registers `import` on `app`.
void SetupImportCommand(CLI::App& app);

// Runs it: the exit code (cli/errors.h). Like generate, the database appears at DB only once
// complete: an import that fails leaves nothing at DB. What could not be used is printed one line
// each on stderr ("import: room A101: ..."), the import going on with the rest.
int RunImportCommand(const ImportCommandOptions& options);

}  // namespace cellar
