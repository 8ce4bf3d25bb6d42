#include "bench/storage/storage_fixture.h"

#include <sys/stat.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <system_error>

#include "modeler/generate.h"
#include "schema/block_scan.h"
#include "schema/impact_layouts.h"
#include "tracer/trace.h"

namespace cellar::bench {

std::string StoragePreset() {
  const char* env = std::getenv("CELLAR_BENCH_STORAGE_PRESET");
  return env && *env ? env : "lshape";
}

uint32_t StoragePhotonsPerLight() {
  const char* env = std::getenv("CELLAR_BENCH_STORAGE_PHOTONS");
  const long n = env ? std::atol(env) : 0;
  return n > 0 ? uint32_t(n) : 20000;
}

Status CopyDatabase(const std::string& from, const std::string& to) {
  std::error_code ec;
  std::filesystem::remove_all(to, ec);
  std::filesystem::create_directories(to, ec);
  if (ec) return Status::IOError(to + ": " + ec.message());
  // data.mdb only: lock.mdb is per environment and recreated on open.
  std::filesystem::copy_file(from + "/data.mdb", to + "/data.mdb", ec);
  if (ec) return Status::IOError("copy " + from + " to " + to + ": " + ec.message());
  return Status::OK();
}

uint64_t DatabaseFileBytes(const std::string& dir) {
  struct stat st;
  if (::stat((dir + "/data.mdb").c_str(), &st) != 0) return 0;
  return uint64_t(st.st_size);
}

std::string ScratchDir(const std::string& name) {
  const std::string dir = "/tmp/cellar-bench-storage-scratch/" + name;
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::filesystem::create_directories(dir, ec);
  return dir;
}

Status GeneratedBuilding(const std::string& preset, std::string* dir) {
  *dir = "/tmp/cellar-bench-storage-" + preset;
  std::unique_ptr<BuildingDb> db;
  if (BuildingDb::Open(*dir, BuildingOpenOptions{.read_only = true}, &db).ok()) {
    return Status::OK();
  }
  std::error_code ec;
  std::filesystem::remove_all(*dir, ec);
  CELLAR_RETURN_IF_ERROR(
      BuildingDb::Create(*dir, BuildingOpenOptions{.sync = SyncMode::kNone}, &db));
  GenerateOptions g;
  g.preset = preset;
  Status s = Generate(g, db.get());
  if (!s.ok()) std::filesystem::remove_all(*dir, ec);
  return s;
}

Status TracedBuilding(const std::string& preset, uint32_t photons_per_light, std::string* dir) {
  std::string generated;
  CELLAR_RETURN_IF_ERROR(GeneratedBuilding(preset, &generated));
  *dir = generated + "-traced-" + std::to_string(photons_per_light);
  std::unique_ptr<BuildingDb> db;
  if (!BuildingDb::Open(*dir, BuildingOpenOptions{.sync = SyncMode::kNone}, &db).ok()) {
    CELLAR_RETURN_IF_ERROR(CopyDatabase(generated, *dir));
    CELLAR_RETURN_IF_ERROR(
        BuildingDb::Open(*dir, BuildingOpenOptions{.sync = SyncMode::kNone}, &db));
  }
  // Resumes an interrupted set-up; returns at once when the trace is complete.
  TraceOptions o;
  o.photons_per_light = photons_per_light;
  o.impact_blocks = kDefaultImpactBlockCoding;
  TraceSummary summary;
  return TraceBuilding(*db, o, &summary);
}

Status ReadImpactBlocks(const std::string& dir, std::vector<std::vector<PhotonImpact>>* blocks) {
  blocks->clear();
  std::unique_ptr<BuildingDb> db;
  CELLAR_RETURN_IF_ERROR(BuildingDb::Open(dir, BuildingOpenOptions{.read_only = true}, &db));
  ReadTransaction rt;
  CELLAR_RETURN_IF_ERROR(db->env().BeginRead(&rt));
  ImpactBlockScratch scratch;
  for (uint32_t r = 0; r < db->meta().room_count; ++r) {
    CELLAR_RETURN_IF_ERROR(ForEachRoomBlock(
        rt, db->tables().impacts, r, [&](uint64_t, ByteView value, const std::string& where) {
          MappedArray<PhotonImpact> view;
          CELLAR_RETURN_IF_ERROR(DecodeImpactBlock(value, where, &scratch, &view));
          blocks->emplace_back(view.begin(), view.end());
          return Status::OK();
        }));
  }
  return Status::OK();
}

}  // namespace cellar::bench
