// `cellar generate --preset NAME [--floors N] [--seed S] [--albedo A] [--light-offset D]
// [--luminaires FILE [--keep-preset-lights]] DB`:
// a built-in building (modeler/generate.h) into a new database, with the uniform grids of its
// rooms.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

struct GenerateCommandOptions {
  std::string db, preset;
  uint64_t seed = 1;
  std::optional<uint32_t> floors;  // unset: the preset's default
  std::optional<float> albedo;
  std::optional<double> light_offset;
  std::string luminaires;          // a luminaire schedule (modeler/luminaires.h), or ""
  bool keep_preset_lights = false;  // with --luminaires: keep the preset's lights too
};

// The presets whose floor count --floors sets (modeler/generate.h: the others have one layout).
bool PresetTakesFloors(const std::string& preset);

// The staging of a new database, shared with `cellar import`: `parent/.name<suffix>` for DB
// `parent/name` (same filesystem, so the final rename is atomic); removing a database directory's
// LMDB files and the directory; whether `dir` is an empty directory; whether a running job holds
// the staging database's job lock.
std::string StagingPathOf(std::string db, const char* suffix = ".generating");
void RemoveDatabaseFiles(const std::string& dir);
bool IsEmptyDirectory(const std::string& dir);
bool StagingInUse(const std::string& staging);
// The new database of `cellar COMMAND ... DB`, created in its staging directory (`suffix`) and
// locked for the job: InvalidArgument when DB already holds a database or is a non-empty
// directory, Busy when another run of COMMAND is writing the staging directory (one left by an
// interrupted run is removed first). *staging receives its path, to rename to DB once complete.
Status CreateStagedDatabase(const std::string& db, const char* suffix, const std::string& command,
                            std::string* staging, std::unique_ptr<BuildingDb>* out);

// Registers `generate` on `app`: its options and the callback that runs it.
void SetupGenerateCommand(CLI::App& app);

// Runs it: the exit code (cli/errors.h), after one line on stderr when it is not 0. The building
// appears at DB only once complete (written beside it and renamed): a generation that fails, or is
// killed, leaves no database at DB.
int RunGenerateCommand(const GenerateCommandOptions& options);

}  // namespace cellar
