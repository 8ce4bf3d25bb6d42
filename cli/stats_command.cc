#include "cli/stats_command.h"

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "cli/room_args.h"
#include "schema/building_db.h"
#include "schema/room_work.h"

namespace cellar {
namespace {

// What the columns of the table count (schema/room_stats.h, RoomStats), printed under the table and
// in `cellar stats --help`. A path ends in one room: absorbed, escaped or capped there.
constexpr const char* kColumnLegend =
    "room      the room's id ('all': every room)\n"
    "loads     visits of the tracer to the room\n"
    "disk      of those, visits that read the room from disk (the others found it in the "
    "--cache-mb cache)\n"
    "emitted   photon paths started by the room's lights\n"
    "in, out   photons that entered, and left, the room through its portals\n"
    "impacts   photon impacts stored in the room (what its photon map is built from)\n"
    "absorbed  paths ended in the room by Russian roulette\n"
    "escaped   paths that left the geometry from the room (hit nothing)\n"
    "capped    paths ended in the room by the reflection limit (trace --max-bounces)\n"
    "exited    (in the ledger and --json) paths that left the building through a window\n"
    "waiting   photons that came through a portal and wait to be traced in the room (0 once "
    "the trace is finished)";

// kColumnLegend with every line indented by `indent`.
std::string Indented(const std::string& indent) {
  std::string out = indent;
  for (const char* c = kColumnLegend; *c; ++c) {
    out.push_back(*c);
    if (*c == '\n') out += indent;
  }
  return out;
}

}  // namespace

void SetupStatsCommand(CLI::App& app) {
  auto o = std::make_shared<StatsCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "stats",
      "Per-room photon statistics and the path ledger, emitted = absorbed + escaped + capped + "
      "waiting (works while a trace runs)");
  cmd->footer("The columns:\n" + Indented("  ") + "\n\n" + cmd->get_footer());
  AddDatabaseArgument(*cmd, &o->db);
  cmd->add_option("--room", o->room_word, "Only this room (number or name), with its neighbours")
      ->type_name("ROOM");
  cmd->add_flag("--json", o->json, "Print JSON");
  cmd->callback([o] { ExitWith(RunStatsCommand(*o)); });
}

int RunStatsCommand(const StatsCommandOptions& a) {
  using nlohmann::json;
  const std::string& path = a.db;
  std::optional<uint32_t> only_room = a.room;
  // Read-only: works beside a running trace, on its last commit.
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(path, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  if (!a.room_word.empty()) {
    uint32_t room = 0;
    s = ResolveRoom(*db, a.room_word, "--room", &room);
    if (!s.ok()) return Fail(s);
    only_room = room;
  }
  const uint32_t rooms = db->meta().room_count;
  if (only_room && *only_room >= rooms) return Fail(RoomNotFound(*only_room, rooms));
  ReadTransaction rt;
  s = db->env().BeginRead(&rt);
  if (!s.ok()) return Fail(s);
  TraceConfig config;
  s = ReadTraceConfig(rt, db->tables(), &config);
  const bool traced = s.ok();
  if (!s.ok() && !s.IsNotFound()) return Fail(s);

  // Photons still waiting in pending blocks, per room, counted as the tracer counts them.
  std::vector<RoomWork> work;
  s = ScanRoomWork(rt, db->tables(), traced ? config : TraceConfig(), rooms, &work,
                   RoomWorkScope::kPhotonsLeft);
  if (!s.ok()) return Fail(s);
  std::vector<uint64_t> waiting(rooms, 0);
  for (uint32_t r = 0; r < rooms; ++r) waiting[r] = work[r].pending_photons;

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
  const uint64_t ended =
      total.absorbed_paths + total.escaped_paths + total.capped_paths + total.exited_paths;
  if (a.json) {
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
           {"exited_paths", st.exited_paths},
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
                {"exited_paths", total.exited_paths},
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
    return kExitSuccess;
  }
  if (!traced) {
    std::printf("%s has not been traced yet (run `cellar trace %s`)\n", path.c_str(), path.c_str());
    return kExitSuccess;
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
  // Paths out through windows (imported buildings) appear only where there are some.
  const std::string exited =
      total.exited_paths ? " + " + Thousands(total.exited_paths) + " exited" : std::string();
  std::printf("ledger: %s emitted = %s absorbed + %s escaped + %s capped%s + %s in flight: %s\n",
              Thousands(total.emitted_paths).c_str(), Thousands(total.absorbed_paths).c_str(),
              Thousands(total.escaped_paths).c_str(), Thousands(total.capped_paths).c_str(),
              exited.c_str(), Thousands(total_waiting).c_str(),
              total.emitted_paths == ended + total_waiting ? "balanced" : "NOT BALANCED");
  std::printf("\n%s\n", kColumnLegend);
  return kExitSuccess;
}

}  // namespace cellar
