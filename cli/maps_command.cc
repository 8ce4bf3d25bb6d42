#include "cli/maps_command.h"

#include <cstdio>
#include <memory>

#include "cli/errors.h"
#include "cli/format.h"
#include "engine/process_memory.h"

namespace cellar {

void SetupMapsCommand(CLI::App& app) {
  auto o = std::make_shared<MapsCommandOptions>();
  o->build.progress = true;  // a line rewritten on a terminal, one every 10 s in a log
  CLI::App* cmd = app.add_subcommand("maps", "Build one kd-tree photon map per room (resumable)");
  AddDatabaseArgument(*cmd, &o->db);
  AddThreadsOption(*cmd, &o->build.threads, "Threads that build the maps");
  cmd->add_flag("--rebuild", o->build.rebuild, "Rebuild maps that already exist");
  cmd->add_flag("--preview", o->build.preview,
                "Build maps from an unfinished trace (refused without it): preview maps, which a "
                "resumed trace deletes room by room, and which render and probe read only with "
                "--preview");
  cmd->add_flag("--no-caustic-map", o->no_caustic_map,
                "Keep caustic photons (light, mirrors, diffuse surface) in the global map instead "
                "of a caustic map of their own");
  cmd->add_option("--in-place-from", o->build.in_place_photons,
                  "Build the maps of rooms with at least this many impacts in place, in the "
                  "database (smaller rooms are built in memory, several at once; both give the "
                  "same bytes)")
      ->capture_default_str();
  AddStorageOptions(*cmd, &o->storage);
  cmd->callback([o] { ExitWith(RunMapsCommand(*o)); });
}

int RunMapsCommand(const MapsCommandOptions& a) {
  MapBuildOptions options = a.build;
  options.caustic_map = !a.no_caustic_map;
  // The map builder asks for the impact blocks it reads ahead of reading them
  // (render/map_builder.cc, kReadAheadBytes): without readahead, the page faults of cursors and
  // commits read one page each.
  StorageOptions storage = a.storage;
  storage.no_readahead = true;
  std::unique_ptr<BuildingDb> db;
  Status s = OpenForJob(a.db, storage, "cellar maps", &db);
  if (!s.ok()) return Fail(s);
  if (!storage.write_map) {
    // A room built in place without MDB_WRITEMAP takes its map's size in allocated pages: past
    // kWriteMapRecordBytes the database is opened again with it (render/map_builder.h).
    uint64_t largest = 0;
    s = LargestMapToBuild(*db, options, &largest);
    if (!s.ok()) return Fail(s);
    if (PhotonMapRecordBytes(largest) >= kWriteMapRecordBytes) {
      std::fprintf(stderr,
                   "maps: a room of %s photons: its map is built in place through the memory map "
                   "(--writemap)\n",
                   Thousands(largest).c_str());
      db.reset();
      storage.write_map = true;
      s = OpenForJob(a.db, storage, "cellar maps", &db);
      if (!s.ok()) return Fail(s);
    }
  }
  MapBuildSummary sum;
  s = BuildPhotonMaps(*db, options, &sum);
  if (s.IsNoSpace()) {
    return Fail(
        s.WithContext("maps stopped; the maps committed so far are kept, run `cellar maps` "
                      "again once there is room (it builds the rooms still without one)"));
  }
  if (!s.ok()) return Fail(s);
  ProcessMemory mem = ReadProcessMemory();
  const std::string& path = a.db;
  if (sum.preview) {
    std::printf(
        "preview maps, from an unfinished trace: `cellar trace %s` finishes it, then "
        "`cellar maps %s` replaces the maps of the rooms it adds photons to\n",
        path.c_str(), path.c_str());
  }
  if (sum.rooms_replaced > 0) {
    std::printf("%s rooms had maps built from other impacts: built again\n",
                Thousands(sum.rooms_replaced).c_str());
  }
  std::printf(
      "built %s photon maps (%s skipped, already built): %s photons in %s, %s photons/s; %s\n",
      Thousands(sum.rooms_built).c_str(), Thousands(sum.rooms_skipped).c_str(),
      Thousands(sum.photons).c_str(), Duration(sum.seconds).c_str(),
      Thousands(uint64_t(sum.seconds > 0 ? double(sum.photons) / sum.seconds : 0)).c_str(),
      ("peak resident " + Bytes(mem.peak_rss_bytes)).c_str());
  std::printf(
      "%s caustic maps (%s caustic photons); %s rooms without impacts (no kd-tree); %s "
      "transactions\n",
      Thousands(sum.caustic_maps).c_str(), Thousands(sum.caustic_photons).c_str(),
      Thousands(sum.rooms_without_impacts).c_str(), Thousands(sum.commits).c_str());
  return kExitSuccess;
}

}  // namespace cellar
