#include "cli/generate_command.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "modeler/generate.h"
#include "modeler/luminaires.h"
#include "schema/building_db.h"

namespace cellar {
namespace {

// Kept beside modeler/generate.h's preset list ("floors: 0: the preset's default (lshape 2,
// zbuilding 1, octagon 3, tower 100); box and the two-rooms presets ignore it").
const std::vector<std::string>& PresetsWithFloors() {
  static const std::vector<std::string> presets = {"lshape", "zbuilding", "octagon", "tower"};
  return presets;
}

std::string Joined(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : ", ") + w;
  return out;
}

}  // namespace

// `parent/.name.generating` for DB `parent/name`: on the same filesystem, so the final rename is
// atomic.
std::string StagingPathOf(std::string db, const char* suffix) {
  while (db.size() > 1 && db.back() == '/') db.pop_back();
  const size_t slash = db.rfind('/');
  const std::string parent = slash == std::string::npos ? "" : db.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? db : db.substr(slash + 1);
  return parent + "." + name + suffix;
}

// Removes a database directory's LMDB files and the directory, if empty; missing ones are fine.
void RemoveDatabaseFiles(const std::string& dir) {
  std::remove((dir + "/data.mdb").c_str());
  std::remove((dir + "/lock.mdb").c_str());
  ::rmdir(dir.c_str());
}

bool IsEmptyDirectory(const std::string& dir) {
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return false;
  bool empty = true;
  while (const dirent* e = ::readdir(d)) {
    if (std::strcmp(e->d_name, ".") != 0 && std::strcmp(e->d_name, "..") != 0) empty = false;
  }
  ::closedir(d);
  return empty;
}

// Whether a running generate holds the staging database's job lock (Environment::LockForJob:
// flock on its data file).
bool StagingInUse(const std::string& staging) {
  const int fd = ::open((staging + "/data.mdb").c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool busy = ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);
  return busy;
}

bool PresetTakesFloors(const std::string& preset) {
  const std::vector<std::string>& p = PresetsWithFloors();
  return std::find(p.begin(), p.end(), preset) != p.end();
}

void SetupGenerateCommand(CLI::App& app) {
  auto o = std::make_shared<GenerateCommandOptions>();
  CLI::App* cmd =
      app.add_subcommand("generate", "Generate a built-in building into a new database");
  AddDatabaseArgument(*cmd, &o->db, "Database directory to create");
  Choices<std::string> presets;
  for (const std::string& p : PresetNames()) presets.emplace_back(p, p);
  AddChoiceOption(*cmd, "--preset", &o->preset, presets,
                  "Building: lshape, zbuilding, octagon, tower (the paper's buildings), box, "
                  "sphere, two-rooms, two-rooms-merged (test scenes with known answers)")
      ->required();
  cmd->add_option("--seed", o->seed, "Seed of the furniture placement")
      ->capture_default_str()
      ->check(UnsignedInteger());
  cmd->add_option("--floors", o->floors,
                  "Floors, for the presets that stack floors (" + Joined(PresetsWithFloors()) +
                      "; default: the preset's own)")
      ->check(IntegerBetween(1, 10000));
  cmd->add_option("--albedo", o->albedo, "sphere: the wall's albedo, in [0, 0.99] (default 0.5)")
      ->check(FiniteNumber());
  cmd->add_option("--light-offset", o->light_offset,
                  "sphere: the light's distance from the centre along +x, metres, in [0, 0.9] "
                  "(default 0)")
      ->check(FiniteNumber());
  cmd->add_option("--luminaires", o->luminaires,
                  "A luminaire schedule (JSON: position, aim, lumens or an IES LM-63 file, "
                  "colour temperature; docs/luminaires.md) that replaces the preset's lights, "
                  "each luminaire placed in the room containing it");
  cmd->add_flag("--keep-preset-lights", o->keep_preset_lights,
                "With --luminaires: keep the preset's own lights beside the luminaires");
  cmd->callback([o] { ExitWith(RunGenerateCommand(*o)); });
}

Status CreateStagedDatabase(const std::string& db, const char* suffix, const std::string& command,
                            std::string* staging, std::unique_ptr<BuildingDb>* out) {
  struct stat st;
  if (::stat((db + "/data.mdb").c_str(), &st) == 0) {
    return Status::InvalidArgument(db + ": already holds a database (remove it first)");
  }
  if (::stat(db.c_str(), &st) == 0 && (!S_ISDIR(st.st_mode) || !IsEmptyDirectory(db))) {
    return Status::InvalidArgument(db + ": exists and is not an empty directory");
  }
  *staging = StagingPathOf(db, suffix);
  // What an interrupted run left, unless a run is writing it now (its job lock).
  if (::stat((*staging + "/data.mdb").c_str(), &st) == 0) {
    if (StagingInUse(*staging)) {
      return Status::Busy(db + ": another `cellar " + command + "` is writing it (" + *staging +
                          ")");
    }
    RemoveDatabaseFiles(*staging);
  }
  Status s = BuildingDb::Create(*staging, BuildingOpenOptions(), out);
  if (s.ok()) s = (*out)->env().LockForJob("cellar " + command + " of " + db);
  return s;
}

int RunGenerateCommand(const GenerateCommandOptions& a) {
  if (a.floors && !PresetTakesFloors(a.preset)) {
    return FailUsage("generate", "--floors: " + a.preset +
                                     " has one layout; the presets with floors are " +
                                     Joined(PresetsWithFloors()));
  }
  if (a.keep_preset_lights && a.luminaires.empty()) {
    return FailUsage("generate", "--keep-preset-lights needs --luminaires");
  }
  // The schedule (and its IES files) is read before anything is written.
  LuminaireSchedule schedule;
  if (!a.luminaires.empty()) {
    Status s = ReadLuminaireSchedule(a.luminaires, &schedule);
    if (!s.ok()) return Fail(s);
  }
  // The building is written into a staging directory beside DB and renamed to DB once its rooms,
  // grids and meta are all committed: a generate killed at any moment leaves no database at DB
  // (only the staging directory, which the next generate of DB removes), never one that opens
  // with rooms or grids missing.
  std::string staging;
  std::unique_ptr<BuildingDb> db;
  Status s = CreateStagedDatabase(a.db, ".generating", "generate", &staging, &db);
  if (!s.ok()) return Fail(s);
  GenerateOptions o;
  o.preset = a.preset;
  o.seed = a.seed;
  o.floors = a.floors.value_or(0);
  o.albedo = a.albedo;
  o.light_offset = a.light_offset;
  // The uniform grids built after the rooms take about 2 bytes per triangle (measured on the
  // tower: 81.0 MiB of grids for 42.95 M triangles, grid format 3 at density 0.75); the disk
  // check counts them.
  o.extra_bytes_per_triangle = 2;
  const bool tty = isatty(STDERR_FILENO);
  auto t0 = std::chrono::steady_clock::now();
  s = Generate(o, db.get(), [&](uint32_t done, uint32_t total) {
    if (tty) std::fprintf(stderr, "\rgenerate: %u/%u rooms", done, total);
  });
  if (tty) std::fputc('\n', stderr);
  LuminairePlacement placement;
  if (s.ok() && !schedule.luminaires.empty()) {
    s = PlaceLuminaires(db.get(), schedule, a.keep_preset_lights, &placement);
  }
  // The paper's uniform grids are built once, here, for `--accel grid`.
  GridBuildSummary grids;
  if (s.ok()) {
    s = BuildGrids(
        *db,
        [&](uint32_t done, uint32_t total) {
          if (tty) std::fprintf(stderr, "\rgrids: %u/%u rooms", done, total);
        },
        &grids);
    if (tty) std::fputc('\n', stderr);
  }
  db.reset();  // closed and its job lock released before it is renamed
  if (s.ok() && ::rename(staging.c_str(), a.db.c_str()) != 0) {
    s = Status::IOError(a.db + ": cannot move the generated building there from " + staging + ": " +
                        std::strerror(errno));
  }
  if (!s.ok()) {
    // A generation that failed leaves no half-built database behind.
    RemoveDatabaseFiles(staging);
    return Fail(s);
  }
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::unique_ptr<BuildingDb> check;
  s = BuildingDb::Open(a.db, BuildingOpenOptions{.read_only = true}, &check);
  if (!s.ok()) return Fail(s);
  const BuildingMeta& m = check->meta();
  std::printf("generated %s: %u rooms, %u lights, %u floors, %s triangles, grids %s in %s -> %s\n",
              m.generator.c_str(), m.room_count, m.light_count, m.floor_count,
              Thousands(m.triangle_count).c_str(), Bytes(grids.stored_bytes).c_str(),
              Duration(secs).c_str(), a.db.c_str());
  if (placement.luminaires > 0) {
    std::printf("luminaires %u from %s: %s lm in all, %u rooms rewritten\n", placement.luminaires,
                schedule.path.c_str(), Thousands(uint64_t(std::llround(placement.lumens))).c_str(),
                placement.rooms_rewritten);
  }
  return kExitSuccess;
}

}  // namespace cellar
