// The `cellar` command: generate a building, trace its photons room by room, build the photon
// maps, render, and query statistics. Every failure prints one line, "cellar: <what went wrong>"
// ("cellar COMMAND: ..." where the command is named), and exits non-zero; nothing half-done is left
// in the database.
#include <sys/stat.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "accel/room_accel_loader.h"
#include "cli/camera_args.h"
#include "cli/format.h"
#include "cli/plan_command.h"
#include "cli/probe_command.h"
#include "cli/render_checks.h"
#include "engine/output_file.h"
#include "engine/process_memory.h"
#include "modeler/generate.h"
#include "modeler/obj_export.h"
#include "render/map_builder.h"
#include "render/png_image.h"
#include "render/renderer.h"
#include "schema/building_db.h"
#include "schema/digest.h"
#include "schema/verify.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

using nlohmann::json;

int Fail(const Status& s) {
  std::fprintf(stderr, "cellar: %s\n", s.ToString().c_str());
  return 1;
}

// A refusal that names its command: "cellar render: MESSAGE".
int FailIn(const char* command, const Status& s) {
  std::fprintf(stderr, "cellar %s: %s\n", command, s.message().c_str());
  return 1;
}

// CLI11's PositiveNumber and NonNegativeNumber name the whole range of a double in their message
// (0 to 1.8e308 written out in full); these say what is wrong in a few words.
CLI::Validator SignCheck(bool zero_allowed, const char* name) {
  return CLI::Validator(
      [zero_allowed](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const bool number = end != text.c_str() && *end == '\0';
        if (number && (zero_allowed ? v >= 0 : v > 0)) return {};
        return std::string(zero_allowed ? "must be 0 or more" : "must be more than 0") + ", not " +
               text;
      },
      name);
}
const CLI::Validator kPositive = SignCheck(false, "POSITIVE");
const CLI::Validator kNonNegative = SignCheck(true, "NONNEGATIVE");

std::string MemoryLine(uint64_t anon, uint64_t file) {
  return "peak memory " + Bytes(anon) + " allocated (RssAnon), " + Bytes(file) +
         " mapped database pages (RssFile)";
}

// Options of every command that writes to a database.
struct StorageArgs {
  std::string sync = "ordered";
  double max_db_gb = 0;  // 0: no limit but the disk
  bool write_map = false;
  Status ToOptions(BuildingOpenOptions* o) const {
    o->write_map = write_map;
    if (sync == "full") {
      o->sync = SyncMode::kFull;
    } else if (sync == "ordered") {
      o->sync = SyncMode::kOrdered;
    } else if (sync == "periodic") {
      o->sync = SyncMode::kPeriodic;
    } else if (sync == "none") {
      o->sync = SyncMode::kNone;
    } else {
      return Status::InvalidArgument("--sync takes full, ordered, periodic or none, not '" + sync +
                                     "'");
    }
    if (max_db_gb < 0) return Status::InvalidArgument("--max-db-gb must be positive");
    if (max_db_gb > 0) {
      o->max_map_bytes = uint64_t(max_db_gb * double(uint64_t(1) << 30));
      o->initial_map_bytes = std::min(o->initial_map_bytes, o->max_map_bytes);
    }
    return Status::OK();
  }
};

void AddStorageOptions(CLI::App* cmd, StorageArgs* a) {
  cmd->add_option("--sync", a->sync,
                  "What a power loss can undo (a killed process loses nothing in any mode). "
                  "full: nothing, every commit is on disk when it returns; ordered: the last "
                  "commit at most (its pages are on disk when it returns, the page that makes it "
                  "current goes with the next commit); periodic: the last 5 s; none: the OS "
                  "decides (with periodic and none, a filesystem that reorders writes can also be "
                  "left with a damaged database)")
      ->capture_default_str();
  cmd->add_option("--max-db-gb", a->max_db_gb,
                  "Stop with an error, the database intact, before it grows past this size (GiB)");
  cmd->add_flag("--writemap", a->write_map,
                "LMDB's MDB_WRITEMAP: write pages straight into the memory map. The whole map is "
                "reserved on disk first (posix_fallocate), so a full disk is an error, not a "
                "crash; the file is cut back to its pages at the end");
}

// --- generate ------------------------------------------------------------------------------------

struct GenerateArgs {
  std::string db, preset;
  uint64_t seed = 1;
  uint32_t floors = 0;
  std::optional<float> albedo;
  std::optional<double> light_offset;
};

int RunGenerate(const GenerateArgs& a) {
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Create(a.db, BuildingOpenOptions(), &db);
  if (!s.ok()) return Fail(s);
  GenerateOptions o;
  o.preset = a.preset;
  o.seed = a.seed;
  o.floors = a.floors;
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
  if (!s.ok()) {
    db.reset();
    // A generation that failed leaves no half-built database behind.
    std::remove((a.db + "/data.mdb").c_str());
    std::remove((a.db + "/lock.mdb").c_str());
    ::rmdir(a.db.c_str());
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
  return 0;
}

// --- reindex -------------------------------------------------------------------------------------

int RunReindex(const std::string& path) {
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(path, BuildingOpenOptions(), &db);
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
  return 0;
}

// --- info ----------------------------------------------------------------------------------------

int RunInfo(const std::string& path, bool as_json) {
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(path, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  const BuildingMeta& m = db->meta();
  const double avg = m.room_count ? double(m.triangle_count) / m.room_count : 0;
  SpaceUsage space;
  s = db->env().MeasureSpace(&space);
  if (!s.ok()) return Fail(s);
  if (as_json) {
    json tables = json::object();
    for (const TableSpace& t : space.tables) {
      tables[t.name] = {{"entries", t.entries},
                        {"branch_pages", t.branch_pages},
                        {"leaf_pages", t.leaf_pages},
                        {"overflow_pages", t.overflow_pages},
                        {"bytes", t.pages() * space.page_bytes}};
    }
    json j = {{"path", path},
              {"generator", m.generator},
              {"generator_params", json::parse(m.generator_params, nullptr, false)},
              {"format_version", m.format_version},
              {"units", m.units},
              {"rooms", m.room_count},
              {"lights", m.light_count},
              {"floors", m.floor_count},
              {"triangles", m.triangle_count},
              {"average_room_triangles", avg},
              {"largest_room_triangles", m.largest_room_triangles},
              {"largest_room", m.largest_room},
              {"bounds",
               {{"min", {m.bounds_lo.x, m.bounds_lo.y, m.bounds_lo.z}},
                {"max", {m.bounds_hi.x, m.bounds_hi.y, m.bounds_hi.z}}}},
              {"uncompressed_room_bytes", m.uncompressed_room_bytes},
              {"compressed_room_bytes", m.compressed_room_bytes},
              {"database_file_bytes", space.file_bytes},
              {"storage",
               {{"file_bytes", space.file_bytes},
                {"live_bytes", space.live_bytes},
                {"free_page_bytes", space.free_bytes},
                {"freelist_bytes", space.freelist_bytes},
                {"tail_bytes", space.tail_bytes},
                {"page_bytes", space.page_bytes},
                {"file_to_live_ratio", space.ratio()},
                {"tables", tables}}}};
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("building        %s %s\n", m.generator.c_str(), m.generator_params.c_str());
  std::printf("triangles       %s\n", Thousands(m.triangle_count).c_str());
  std::printf("rooms           %u\n", m.room_count);
  std::printf("lights          %u\n", m.light_count);
  std::printf("floors          %u\n", m.floor_count);
  std::printf("avg per room    %s triangles\n", Thousands(uint64_t(std::llround(avg))).c_str());
  std::printf("largest room    %s triangles (room %u)\n",
              Thousands(m.largest_room_triangles).c_str(), m.largest_room);
  std::printf("rooms on disk   %s uncompressed, %s with LZ4\n",
              Bytes(m.uncompressed_room_bytes).c_str(), Bytes(m.compressed_room_bytes).c_str());
  std::printf(
      "database file   %s: %s live, %s free pages, %s freelist, %s past the last page; "
      "file/live %.3f\n",
      Bytes(space.file_bytes).c_str(), Bytes(space.live_bytes).c_str(),
      Bytes(space.free_bytes).c_str(), Bytes(space.freelist_bytes).c_str(),
      Bytes(space.tail_bytes).c_str(), space.ratio());
  std::printf("bounds          (%.2f, %.2f, %.2f) - (%.2f, %.2f, %.2f) %s\n", m.bounds_lo.x,
              m.bounds_lo.y, m.bounds_lo.z, m.bounds_hi.x, m.bounds_hi.y, m.bounds_hi.z,
              m.units.c_str());
  return 0;
}

// --- export --------------------------------------------------------------------------------------

int RunExport(const std::string& path, const std::string& obj, std::optional<uint32_t> room) {
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(path, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  if (room && *room >= db->meta().room_count) {
    return Fail(Status::NotFound("room " + std::to_string(*room) +
                                 " does not exist (the building has " +
                                 std::to_string(db->meta().room_count) + " rooms)"));
  }
  ObjExportSummary sum;
  s = ExportObj(*db, obj, room, &sum);
  if (!s.ok()) return Fail(s);
  std::printf("exported %s rooms, %s triangles, %s portal triangles, %s lights -> %s\n",
              Thousands(sum.rooms).c_str(), Thousands(sum.triangles).c_str(),
              Thousands(sum.portal_triangles).c_str(), Thousands(sum.lights).c_str(), obj.c_str());
  return 0;
}

// --- trace ---------------------------------------------------------------------------------------

// Opens `path` for a long job that writes (trace, maps) and takes the job lock.
Status OpenForJob(const std::string& path, const StorageArgs& storage, const std::string& job,
                  std::unique_ptr<BuildingDb>* db) {
  BuildingOpenOptions open;
  CELLAR_RETURN_IF_ERROR(storage.ToOptions(&open));
  CELLAR_RETURN_IF_ERROR(BuildingDb::Open(path, open, db));
  return (*db)->env().LockForJob(job);
}

int RunTrace(const std::string& path, const TraceOptions& options, const StorageArgs& storage) {
  std::unique_ptr<BuildingDb> db;
  Status s = OpenForJob(path, storage, "cellar trace", &db);
  if (!s.ok()) return Fail(s);
  TraceSummary sum;
  s = TraceBuilding(*db, options, &sum);
  if (s.IsNoSpace()) {
    return Fail(
        s.WithContext("trace stopped; the database is intact at its last room commit, "
                      "run `cellar trace` again once there is room"));
  }
  if (!s.ok()) return Fail(s);
  if (sum.already_complete) {
    std::printf("trace of %s is already complete (use --restart to trace again)\n", path.c_str());
    return 0;
  }
  std::printf(
      "traced %s paths in %s room visits (%s loads from disk): %s impacts, %s portal crossings, "
      "%s, %s impacts/s; %s\n",
      Thousands(sum.emitted_paths).c_str(), Thousands(sum.room_visits).c_str(),
      Thousands(sum.room_loads).c_str(), Thousands(sum.impacts).c_str(),
      Thousands(sum.portal_crossings).c_str(), Duration(sum.seconds).c_str(),
      Thousands(uint64_t(sum.seconds > 0 ? double(sum.impacts) / sum.seconds : 0)).c_str(),
      MemoryLine(sum.peak_anon_bytes, sum.peak_file_bytes).c_str());
  std::printf("caustic photons (light, mirrors only, then a diffuse surface): %s of the impacts\n",
              Thousands(sum.caustic_impacts).c_str());
  std::printf(
      "time: %.2f s loading rooms, %.2f s building acceleration structures, %.2f s "
      "propagating, %.2f s committing (%s transactions); %s loads built ahead, %s guesses "
      "dropped; %s visits read the room's stored grid; %s small visits traced in %s batches\n",
      sum.load_seconds, sum.accel_seconds, sum.propagate_seconds, sum.commit_seconds,
      Thousands(sum.commits).c_str(), Thousands(sum.prefetched_loads).c_str(),
      Thousands(sum.dropped_prefetches).c_str(), Thousands(sum.grid_loads).c_str(),
      Thousands(sum.batched_visits).c_str(), Thousands(sum.batches).c_str());
  return 0;
}

// --- maps ----------------------------------------------------------------------------------------

int RunMaps(const std::string& path, const MapBuildOptions& options, const StorageArgs& storage) {
  std::unique_ptr<BuildingDb> db;
  Status s = OpenForJob(path, storage, "cellar maps", &db);
  if (!s.ok()) return Fail(s);
  MapBuildSummary sum;
  s = BuildPhotonMaps(*db, options, &sum);
  if (s.IsNoSpace()) {
    return Fail(
        s.WithContext("maps stopped; the maps committed so far are kept, run `cellar maps` "
                      "again once there is room (it builds the rooms still without one)"));
  }
  if (!s.ok()) return Fail(s);
  ProcessMemory mem = ReadProcessMemory();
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
  return 0;
}

// --- render --------------------------------------------------------------------------------------

struct RenderArgs {
  std::string db, view = "default", out;
  std::vector<std::string> camera;  // ROOM X Y Z TX TY TZ, checked by ParseCameraArgs
  float exposure = 0;
  RenderOptions options;
};

int RunRender(RenderArgs& a) {
  // Before the database is opened: an image that cannot be saved is not rendered.
  OutputFile out;
  Status s = OpenRenderOutput(a.out, &out);
  if (!s.ok()) return FailIn("render", s);
  std::unique_ptr<BuildingDb> db;
  s = BuildingDb::Open(a.db, BuildingOpenOptions(), &db);
  if (!s.ok()) return Fail(s);
  s = db->env().LockForJob("cellar render");
  if (!s.ok()) return Fail(s);
  s = CheckRenderMemory(a.options, db->meta().largest_room_triangles);
  if (!s.ok()) return FailIn("render", s);
  if (!a.camera.empty()) {
    s = ParseCameraArgs(a.camera, &a.options.camera);
    if (!s.ok()) return Fail(s);
  } else {
    s = CameraFromView(*db, a.view, &a.options.camera);
    if (!s.ok()) return Fail(s);
  }
  if (a.options.camera.room >= db->meta().room_count) {
    return Fail(Status::NotFound("room " + std::to_string(a.options.camera.room) +
                                 " does not exist (the building has " +
                                 std::to_string(db->meta().room_count) + " rooms)"));
  }
  Image image;
  RenderSummary sum;
  s = RenderImage(*db, a.options, &image, &sum);
  if (!s.ok()) return Fail(s);
  s = WritePng(image, a.exposure, &out);
  if (s.ok()) s = out.Commit();
  if (!s.ok()) return Fail(s);
  ProcessMemory mem = ReadProcessMemory();
  std::printf(
      "rendered %dx%d, %d spp in %s: %s room visits (%s rooms, %s loads from disk), %s camera "
      "rays, %s shadow rays, %s through portals; peak resident %s -> %s\n",
      image.width, image.height, a.options.spp, Duration(sum.seconds).c_str(),
      Thousands(sum.room_visits).c_str(), Thousands(sum.rooms_touched).c_str(),
      Thousands(sum.room_loads).c_str(), Thousands(sum.camera_rays).c_str(),
      Thousands(sum.shadow_rays).c_str(), Thousands(sum.rays_through_portals).c_str(),
      Bytes(mem.peak_rss_bytes).c_str(), a.out.c_str());
  return 0;
}

// --- digest --------------------------------------------------------------------------------------

int RunDigest(const std::string& path, bool as_json) {
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(path, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  BuildingDigest d;
  s = ComputeDigest(*db, &d);
  if (!s.ok()) return Fail(s);
  if (as_json) {
    char impacts[20], maps[20];
    std::snprintf(impacts, sizeof impacts, "%016llx", (unsigned long long)d.impacts);
    std::snprintf(maps, sizeof maps, "%016llx", (unsigned long long)d.maps);
    json j = {{"digest", d.ToString()},
              {"impacts", impacts},
              {"maps", maps},
              {"impact_count", d.impact_count},
              {"map_count", d.map_count}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s  %s impacts, %s photon maps\n", d.ToString().c_str(),
                Thousands(d.impact_count).c_str(), Thousands(d.map_count).c_str());
  }
  return 0;
}

// --- stats ---------------------------------------------------------------------------------------

int RunStats(const std::string& path, std::optional<uint32_t> only_room, bool as_json) {
  // Read-only: works beside a running trace, on its last commit.
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(path, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  const uint32_t rooms = db->meta().room_count;
  if (only_room && *only_room >= rooms) {
    return Fail(Status::NotFound("room " + std::to_string(*only_room) +
                                 " does not exist (the building has " + std::to_string(rooms) +
                                 " rooms)"));
  }
  ReadTransaction rt;
  s = db->env().BeginRead(&rt);
  if (!s.ok()) return Fail(s);
  TraceConfig config;
  s = ReadTraceConfig(rt, db->tables(), &config);
  const bool traced = s.ok();
  if (!s.ok() && !s.IsNotFound()) return Fail(s);

  // Photons still waiting in pending blocks, per room.
  std::vector<uint64_t> waiting(rooms, 0);
  s = rt.ForEachWithPrefix(
      db->tables().pending, ByteView(), [&](ByteView key, MappedBytes value, bool*) {
        uint32_t room;
        uint64_t seq;
        if (!ParseRoomSeqKey(key, &room, &seq) || room >= rooms) return Status::OK();
        waiting[room] += value.size() > kRecordHeaderSize
                             ? (value.size() - kRecordHeaderSize) / sizeof(PendingPhoton)
                             : 0;
        return Status::OK();
      });
  if (!s.ok()) return Fail(s);

  RoomStats total;
  uint64_t total_waiting = 0;
  json jrooms = json::array();
  std::vector<std::pair<uint32_t, RoomStats>> shown;
  for (uint32_t r = 0; r < rooms; ++r) {
    RoomStats st;
    s = ReadRoomStats(rt, db->tables(), r, &st);
    if (!s.ok()) return Fail(s);
    total.Add(st);
    total_waiting += waiting[r];
    if (only_room && r != *only_room) continue;
    shown.emplace_back(r, st);
  }
  const uint64_t ended = total.absorbed_paths + total.escaped_paths + total.capped_paths;
  if (as_json) {
    for (const auto& [r, st] : shown) {
      json neighbours = json::array();
      for (const NeighbourFlow& f : st.neighbours) {
        neighbours.push_back(
            {{"room", f.room}, {"photons_in", f.photons_in}, {"photons_out", f.photons_out}});
      }
      jrooms.push_back(
          {{"id", r},
           {"loads", st.loads},
           {"disk_loads", st.disk_loads},
           {"emitted_paths", st.emitted_paths},
           {"impacts", st.impacts},
           {"photons_in", st.photons_in},
           {"photons_out", st.photons_out},
           {"photons_waiting", waiting[r]},
           {"absorbed_paths", st.absorbed_paths},
           {"escaped_paths", st.escaped_paths},
           {"capped_paths", st.capped_paths},
           {"stored_power_watts", {st.stored_power[0], st.stored_power[1], st.stored_power[2]}},
           {"bounce_histogram", st.bounce_histogram},
           {"path_hits_histogram", st.path_hits_histogram},
           {"neighbours", neighbours}});
    }
    json j = {{"path", path},
              {"traced", traced},
              {"rooms", jrooms},
              {"totals",
               {{"loads", total.loads},
                {"disk_loads", total.disk_loads},
                {"emitted_paths", total.emitted_paths},
                {"absorbed_paths", total.absorbed_paths},
                {"escaped_paths", total.escaped_paths},
                {"capped_paths", total.capped_paths},
                {"paths_in_flight", total_waiting},
                {"impacts", total.impacts},
                {"photons_in", total.photons_in},
                {"photons_out", total.photons_out},
                {"stored_power_watts",
                 {total.stored_power[0], total.stored_power[1], total.stored_power[2]}},
                {"ledger_balanced", total.emitted_paths == ended + total_waiting}}}};
    if (traced) {
      j["config"] = {{"photons_per_light", config.photons_per_light},
                     {"seed", config.seed},
                     {"max_bounces", config.max_bounces}};
    }
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  if (!traced) {
    std::printf("%s has not been traced yet (run `cellar trace %s`)\n", path.c_str(), path.c_str());
    return 0;
  }
  std::printf("%5s %6s %6s %10s %10s %10s %11s %10s %8s %8s %8s\n", "room", "loads", "disk",
              "emitted", "in", "out", "impacts", "absorbed", "escaped", "capped", "waiting");
  for (const auto& [r, st] : shown) {
    std::printf("%5u %6llu %6llu %10llu %10llu %10llu %11llu %10llu %8llu %8llu %8llu\n", r,
                (unsigned long long)st.loads, (unsigned long long)st.disk_loads,
                (unsigned long long)st.emitted_paths, (unsigned long long)st.photons_in,
                (unsigned long long)st.photons_out, (unsigned long long)st.impacts,
                (unsigned long long)st.absorbed_paths, (unsigned long long)st.escaped_paths,
                (unsigned long long)st.capped_paths, (unsigned long long)waiting[r]);
    if (only_room) {
      for (const NeighbourFlow& f : st.neighbours) {
        std::printf("      neighbour %u: %llu in, %llu out\n", f.room,
                    (unsigned long long)f.photons_in, (unsigned long long)f.photons_out);
      }
    }
  }
  std::printf("%5s %6llu %6llu %10llu %10llu %10llu %11llu %10llu %8llu %8llu %8llu\n", "all",
              (unsigned long long)total.loads, (unsigned long long)total.disk_loads,
              (unsigned long long)total.emitted_paths, (unsigned long long)total.photons_in,
              (unsigned long long)total.photons_out, (unsigned long long)total.impacts,
              (unsigned long long)total.absorbed_paths, (unsigned long long)total.escaped_paths,
              (unsigned long long)total.capped_paths, (unsigned long long)total_waiting);
  std::printf("ledger: %s emitted = %s absorbed + %s escaped + %s capped + %s in flight: %s\n",
              Thousands(total.emitted_paths).c_str(), Thousands(total.absorbed_paths).c_str(),
              Thousands(total.escaped_paths).c_str(), Thousands(total.capped_paths).c_str(),
              Thousands(total_waiting).c_str(),
              total.emitted_paths == ended + total_waiting ? "balanced" : "NOT BALANCED");
  return 0;
}

// --- verify --------------------------------------------------------------------------------------

int RunVerify(const std::string& path, bool as_json) {
  // Read-only: one snapshot, so it works beside a running trace.
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(path, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  VerifyReport report;
  s = VerifyBuilding(*db, &report);
  if (!s.ok()) return Fail(s);
  if (as_json) {
    json problems = json::array();
    for (const VerifyProblem& p : report.problems) {
      problems.push_back({{"table", p.table}, {"where", p.where}, {"problem", p.what}});
    }
    json j = {{"path", path},
              {"ok", report.ok()},
              {"records", report.records},
              {"rooms", report.rooms},
              {"impacts", report.impacts},
              {"pending_photons", report.pending_photons},
              {"maps", report.maps},
              {"map_photons", report.map_photons},
              {"traced", report.traced},
              {"problems", problems}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    for (const VerifyProblem& p : report.problems) std::printf("%s\n", p.ToString().c_str());
    std::printf(
        "verify %s: %s records, %s rooms, %s impacts, %s photons waiting, %s maps: %s\n",
        path.c_str(), Thousands(report.records).c_str(), Thousands(report.rooms).c_str(),
        Thousands(report.impacts).c_str(), Thousands(report.pending_photons).c_str(),
        Thousands(report.maps).c_str(),
        report.ok() ? "no problems" : (Thousands(report.problems.size()) + " problems").c_str());
  }
  return report.ok() ? 0 : 1;
}

}  // namespace
}  // namespace cellar

// The command line's work, called by main(), which turns what it throws into one line. *command
// receives the subcommand's name once the command line is parsed.
static int RunCommandLine(int argc, char** argv, std::string* command) {
  using namespace cellar;
  // Room visits and map builds allocate and free buffers of many megabytes over and over: keep
  // them in one heap, faulted in as huge pages (engine/process_memory.h). 256 MiB covers what
  // `cellar trace` allocates on every preset (at most 199.2 MiB, Tower_040, docs/results.md).
  PrepareProcessHeap(size_t(256) << 20);
  const bool tty = isatty(STDERR_FILENO);
  CLI::App app{
      "cellar: out-of-core photon mapping for large buildings.\n"
      "A building is one database directory. Typical session:\n"
      "  cellar generate --preset lshape DB\n"
      "  cellar trace DB && cellar maps DB\n"
      "  cellar render DB --out image.png\n"
      "  cellar stats DB"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print help for every command");

  std::string presets;
  for (const std::string& p : PresetNames()) presets += (presets.empty() ? "" : ", ") + p;

  GenerateArgs gen;
  auto* g = app.add_subcommand("generate", "Generate a built-in building into a new database");
  g->add_option("DB", gen.db, "Database directory to create")->required();
  g->add_option("--preset", gen.preset, "Building: " + presets)->required();
  g->add_option("--seed", gen.seed, "Seed of the furniture placement")->capture_default_str();
  g->add_option("--floors", gen.floors,
                "Floors, for presets that stack floors (0: preset default)");
  g->add_option("--albedo", gen.albedo, "sphere: the wall's albedo, in [0, 0.99] (default 0.5)");
  g->add_option("--light-offset", gen.light_offset,
                "sphere: the light's distance from the centre along +x, metres, in [0, 0.9] "
                "(default 0)");

  std::string db_path;
  bool as_json = false;
  auto* info = app.add_subcommand(
      "info",
      "The building's figures (the paper's Tables 1 and 2) and the database file's space: live "
      "bytes (the two meta pages and every table's branch, leaf and overflow pages), free "
      "pages, and file/live");
  info->add_option("DB", db_path, "Database directory")->required();
  info->add_flag("--json", as_json, "Print JSON");

  std::string obj;
  std::optional<uint32_t> room;
  auto* ex =
      app.add_subcommand("export", "Write the geometry as Wavefront OBJ + MTL (world coordinates)");
  ex->add_option("DB", db_path, "Database directory")->required();
  ex->add_option("--obj", obj, "OBJ file to write (the .mtl goes beside it)")->required();
  ex->add_option("--room", room, "Only this room");

  TraceOptions topt;
  topt.progress = true;
  auto* tr = app.add_subcommand(
      "trace", "Trace photons room by room (resumes an interrupted trace where it stopped)");
  tr->add_option("DB", db_path, "Database directory")->required();
  tr->add_option("--photons-per-light", topt.photons_per_light, "Photons emitted by each light")
      ->capture_default_str()
      ->check(kPositive);
  tr->add_option("--threads", topt.threads,
                 "Threads that trace photons and build the rooms ahead (0: every core); the "
                 "commits run on a writer thread of their own")
      ->capture_default_str()
      ->check(kNonNegative);
  tr->add_option("--max-bounces", topt.max_bounces, "Reflections after which a path stops")
      ->capture_default_str();
  tr->add_option("--seed", topt.seed, "Seed of the photons' random numbers")->capture_default_str();
  tr->add_option("--block-photons", topt.pending_block_photons,
                 "Photons per pending block (the paper's MAX_TMP_PHOTONS)")
      ->capture_default_str()
      ->check(kPositive);
  tr->add_option("--portal-rows", topt.portal_rows, "Rows of the write-combining portal table")
      ->capture_default_str()
      ->check(kPositive);
  std::string impact_layout, impact_codec;
  tr->add_option("--impact-layout", impact_layout,
                 std::string("Impact record layout: cellar24 (24 bytes, read in place), jensen20 "
                             "(20 bytes, no normal), quantized16 (16 bytes, 16-bit positions over "
                             "the block's bounds); default ") +
                     ImpactLayoutName(kDefaultImpactBlockCoding.layout) +
                     " for a new trace, a resumed one keeps its own")
      ->check(CLI::IsMember({"cellar24", "jensen20", "quantized16"}));
  tr->add_option("--impact-blocks", impact_codec,
                 std::string("Impact blocks stored raw or LZ4-compressed; default ") +
                     ImpactCodecName(kDefaultImpactBlockCoding.codec))
      ->check(CLI::IsMember({"raw", "lz4"}));
  tr->add_flag("--restart", topt.restart, "Discard an earlier trace and start over");
  std::string trace_accel = "embree", render_accel = "embree";
  double trace_cache_mb = 0, render_cache_mb = 0;
  auto add_accel_options = [](CLI::App* cmd, std::string* accel, double* cache_mb) {
    cmd->add_option("--accel", *accel,
                    "Ray casting in a room: embree (BVH built at each load; in a trace, a visit "
                    "of a few photons reads the room's stored grid instead) or grid (the paper's "
                    "uniform grid, stored by generate/reindex, for every visit)")
        ->capture_default_str()
        ->check(CLI::IsMember({"embree", "grid"}));
    cmd->add_option("--cache-mb", *cache_mb,
                    "Keep loaded rooms in memory up to this many MiB, least recently used "
                    "evicted (0: load the room at every visit, as the paper)")
        ->capture_default_str()
        ->check(kNonNegative);
  };
  add_accel_options(tr, &trace_accel, &trace_cache_mb);
  StorageArgs storage;
  AddStorageOptions(tr, &storage);

  MapBuildOptions mopt;
  mopt.progress = tty;
  auto* mp = app.add_subcommand("maps", "Build one kd-tree photon map per room (resumable)");
  mp->add_option("DB", db_path, "Database directory")->required();
  mp->add_option("--threads", mopt.threads, "Threads (0: every core)")->capture_default_str();
  mp->add_flag("--rebuild", mopt.rebuild, "Rebuild maps that already exist");
  mp->add_flag("--preview", mopt.preview,
               "Build maps from an unfinished trace (refused without it): preview maps, which a "
               "resumed trace deletes room by room, and which render and probe read only with "
               "--preview");
  bool no_caustic_map = false;
  mp->add_flag("--no-caustic-map", no_caustic_map,
               "Keep caustic photons (light, mirrors, diffuse surface) in the global map instead "
               "of a caustic map of their own");
  AddStorageOptions(mp, &storage);

  auto* dg = app.add_subcommand(
      "digest",
      "One hash of the impacts and photon maps in canonical order: equal for equal "
      "results, however the trace was run or interrupted");
  dg->add_option("DB", db_path, "Database directory")->required();
  dg->add_flag("--json", as_json, "Print JSON");

  RenderArgs ra;
  ra.options.progress = tty;
  bool no_direct = false, no_indirect = false;
  auto* rd = app.add_subcommand("render", "Render an image room by room through the portals");
  rd->add_option("DB", ra.db, "Database directory")->required();
  rd->add_option("--view", ra.view, "Named view stored by the generator")->capture_default_str();
  rd->add_option("--camera", ra.camera,
                 "ROOM X Y Z TX TY TZ: eye in ROOM looking at the target "
                 "(world coordinates, metres)")
      ->expected(7)
      ->excludes("--view");
  rd->add_option("--width", ra.options.width, "Image width")
      ->capture_default_str()
      ->check(CLI::Range(1, 16384));
  rd->add_option("--height", ra.options.height, "Image height")
      ->capture_default_str()
      ->check(CLI::Range(1, 16384));
  rd->add_option("--spp", ra.options.spp, "Samples per pixel")
      ->capture_default_str()
      ->check(CLI::Range(1, 65536));
  rd->add_option("--threads", ra.options.threads, "Threads (0: every core)")->capture_default_str();
  rd->add_option("--k", ra.options.k_nearest, "Photons per radiance estimate")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  rd->add_option("--radius", ra.options.max_radius, "Largest search radius of an estimate, metres")
      ->capture_default_str()
      ->check(kPositive);
  rd->add_option("--caustic-k", ra.options.caustic_k_nearest,
                 "Photons per estimate in a room's caustic map")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  rd->add_option("--caustic-radius", ra.options.caustic_max_radius,
                 "Largest search radius of a caustic estimate, metres")
      ->capture_default_str()
      ->check(kPositive);
  rd->add_option("--exposure", ra.exposure, "Exposure multiplier (0: automatic)")
      ->capture_default_str();
  rd->add_flag("--no-direct", no_direct, "Leave out direct light (shadow rays)");
  rd->add_flag("--no-indirect", no_indirect, "Leave out indirect light (photon maps)");
  rd->add_flag("--preview", ra.options.preview,
               "Render an unfinished trace, or rooms without photon maps (refused without it)");
  rd->add_option("--out", ra.out, "PNG file to write")->required();
  add_accel_options(rd, &render_accel, &render_cache_mb);

  auto* ri = app.add_subcommand(
      "reindex",
      "Rebuild every room's uniform grid (for --accel grid), e.g. after a grid was refused");
  ri->add_option("DB", db_path, "Database directory")->required();

  auto* st = app.add_subcommand("stats", "Per-room photon statistics (works while a trace runs)");
  st->add_option("DB", db_path, "Database directory")->required();
  st->add_option("--room", room, "Only this room, with its neighbours");
  st->add_flag("--json", as_json, "Print JSON");

  PlanCommandArgs plan_args;
  CLI::App* pl = AddPlanCommand(&app, &plan_args);

  auto* vf = app.add_subcommand(
      "verify",
      "Check every record: checksums, decoding, NaN, bounds, kd-trees, portals and the path "
      "ledger (read-only; works while a trace runs). Exit code 1 when a problem is found");
  vf->add_option("DB", db_path, "Database directory")->required();
  vf->add_flag("--json", as_json, "Print JSON");

  ProbeArgs probe;
  CLI::App* pr = AddProbeCommand(&app, &probe);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are ParseErrors that succeed: CLI11 prints them. Everything else is a
    // usage error, reported like every other error: one line on stderr, a non-zero exit.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::fprintf(stderr, "cellar: %s (see cellar --help)\n", e.what());
    return e.get_exit_code();
  }
  *command = app.get_subcommands().front()->get_name();
  if (*g) return RunGenerate(gen);
  if (*info) return RunInfo(db_path, as_json);
  if (*ex) return RunExport(db_path, obj, room);
  if (*tr) {
    Status s = ParseAccelKind(trace_accel, &topt.accel);
    if (!s.ok()) return Fail(s);
    topt.cache_bytes = uint64_t(trace_cache_mb * double(1 << 20));
    if (!impact_layout.empty() || !impact_codec.empty()) {
      ImpactBlockCoding coding = kDefaultImpactBlockCoding;
      if (!impact_layout.empty()) ParseImpactLayout(impact_layout, &coding.layout);
      if (!impact_codec.empty()) ParseImpactCodec(impact_codec, &coding.codec);
      topt.impact_blocks = coding;
    }
    return RunTrace(db_path, topt, storage);
  }
  if (*ri) return RunReindex(db_path);
  if (*mp) {
    mopt.caustic_map = !no_caustic_map;
    return RunMaps(db_path, mopt, storage);
  }
  if (*dg) return RunDigest(db_path, as_json);
  if (*rd) {
    ra.options.direct = !no_direct;
    ra.options.indirect = !no_indirect;
    Status s = ParseAccelKind(render_accel, &ra.options.accel);
    if (!s.ok()) return Fail(s);
    ra.options.cache_bytes = uint64_t(render_cache_mb * double(1 << 20));
    return RunRender(ra);
  }
  if (*st) return RunStats(db_path, room, as_json);
  if (*vf) return RunVerify(db_path, as_json);
  if (*pr) return RunProbe(probe);
  if (*pl) return RunPlanCommand(plan_args);
  return 2;
}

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
    return RunCommandLine(argc, argv, &command);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "cellar%s%s: out of memory (std::bad_alloc)\n", command.empty() ? "" : " ",
                 command.c_str());
  } catch (const std::exception& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    std::fprintf(stderr, "cellar%s%s: internal error, an uncaught exception: %s\n",
                 command.empty() ? "" : " ", command.c_str(), what.c_str());
  } catch (...) {
    std::fprintf(stderr, "cellar%s%s: internal error, an uncaught exception of unknown type\n",
                 command.empty() ? "" : " ", command.c_str());
  }
  return 1;
}
