#include "cli/plan_command.h"

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "schema/building_db.h"
#include "tracer/plan.h"

namespace cellar {
namespace {

using nlohmann::json;

std::string Rooms(uint64_t n) { return Thousands(n) + (n == 1 ? " room" : " rooms"); }

// The effects a room calls for, in the order the renderer adds them.
json RoomEffects(const ScenePlan& plan, const RoomPlan& r) {
  json e = json::array();
  if (r.reached) e.push_back("direct");
  if (r.reached && r.reflects && plan.indirect) e.push_back("indirect");
  if (r.reached && r.mirror_triangles > 0) e.push_back("mirror_paths");
  if (r.may_receive_caustics) e.push_back("caustics");
  return e;
}

}  // namespace

void SetupPlanCommand(CLI::App& app) {
  auto args = std::make_shared<PlanCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "plan",
      "What a trace and a render will simulate, and why: the rooms light can reach through the "
      "portals (the others are never loaded), mirror paths, caustic photon maps, indirect light "
      "(read-only; reads each room once)");
  AddDatabaseArgument(*cmd, &args->db);
  cmd->add_flag("--json", args->json, "Print JSON, with one entry per room");
  cmd->callback([args] { ExitWith(RunPlanCommand(*args)); });
}

int RunPlanCommand(const PlanCommandOptions& args) {
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(args.db, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  ScenePlan plan;
  s = ComputeScenePlan(*db, &plan);
  if (!s.ok()) return Fail(s);
  const uint32_t rooms = uint32_t(plan.rooms.size());
  uint64_t mirror_triangles = 0;
  for (const RoomPlan& r : plan.rooms) mirror_triangles += r.mirror_triangles;

  // After a trace the statistics say what it did: loads per room.
  bool traced = false;
  uint32_t loaded_rooms = 0;
  {
    ReadTransaction rt;
    s = db->env().BeginRead(&rt);
    if (!s.ok()) return Fail(s);
    TraceConfig config;
    s = ReadTraceConfig(rt, db->tables(), &config);
    if (!s.ok() && !s.IsNotFound()) return Fail(s);
    traced = s.ok();
    for (uint32_t r = 0; traced && r < rooms; ++r) {
      RoomStats st;
      s = ReadRoomStats(rt, db->tables(), r, &st);
      if (!s.ok()) return Fail(s);
      loaded_rooms += st.loads > 0 ? 1 : 0;
    }
  }

  if (args.json) {
    json jrooms = json::array();
    for (const RoomPlan& r : plan.rooms) {
      jrooms.push_back({{"id", r.id},
                        {"name", r.name},
                        {"lights", r.lights},
                        {"emitting_lights", r.emitting_lights},
                        {"portals", r.portals},
                        {"reached", r.reached},
                        {"reflects", r.reflects},
                        {"mirror_triangles", r.mirror_triangles},
                        {"specular_source", r.specular_source},
                        {"may_receive_caustics", r.may_receive_caustics},
                        {"effects", RoomEffects(plan, r)}});
    }
    json j = {{"path", args.db},
              {"rooms", rooms},
              {"lights", plan.light_count},
              {"emitting_lights", plan.emitting_light_count},
              {"effects",
               {{"direct", {{"rooms", plan.reached_rooms}}},
                {"unreached", {{"rooms", rooms - plan.reached_rooms}}},
                {"indirect", {{"on", plan.indirect}, {"rooms", plan.reflecting_rooms}}},
                {"mirror_paths",
                 {{"on", plan.mirror_rooms > 0},
                  {"rooms", plan.mirror_rooms},
                  {"triangles", mirror_triangles}}},
                {"caustics",
                 {{"on", plan.specular_source_rooms > 0},
                  {"source_rooms", plan.specular_source_rooms},
                  {"rooms", plan.caustic_rooms}}}}},
              {"read",
               {{"rooms_with_facts", rooms - plan.decoded_rooms},
                {"rooms_decoded", plan.decoded_rooms},
                {"decoded_bytes", plan.decoded_bytes},
                {"stored_bytes", plan.compressed_bytes},
                {"seconds", plan.seconds}}},
              {"per_room", jrooms}};
    if (traced)
      j["trace"] = {{"rooms_loaded", loaded_rooms}, {"rooms_never_loaded", rooms - loaded_rooms}};
    std::printf("%s\n", j.dump(2).c_str());
    return kExitSuccess;
  }

  std::printf("plan of %s (%s): %s, %s lights (%s of non-zero power)\n", args.db.c_str(),
              db->meta().generator.c_str(), Rooms(rooms).c_str(),
              Thousands(plan.light_count).c_str(), Thousands(plan.emitting_light_count).c_str());
  const uint32_t unreached = rooms - plan.reached_rooms;
  std::printf(
      "  direct light    %s reached through the portals by a light of non-zero power; "
      "%s no light reaches (never loaded, no photons, no map)\n",
      Rooms(plan.reached_rooms).c_str(), Rooms(unreached).c_str());
  if (plan.indirect) {
    std::printf(
        "  indirect light  on: %s reached with surfaces that reflect (albedo > 0); gathered "
        "from the photon maps\n",
        Rooms(plan.reflecting_rooms).c_str());
  } else {
    std::printf(
        "  indirect light  off: every albedo that light reaches is zero; photons end at "
        "their first hit and the renderer does no indirect gather\n");
  }
  if (plan.mirror_rooms == 0) {
    std::printf(
        "  mirror paths    off: no room has a mirror (the tracer skips the mirror test "
        "in every room)\n");
  } else {
    std::printf("  mirror paths    on in %s (%s mirror triangles), off in the other %s\n",
                Rooms(plan.mirror_rooms).c_str(), Thousands(mirror_triangles).c_str(),
                Thousands(rooms - plan.mirror_rooms).c_str());
  }
  if (plan.specular_source_rooms == 0) {
    std::printf("  caustic map     off: no light reaches a mirror that reflects\n");
  } else {
    std::printf(
        "  caustic map     on: %s with a mirror that a light reaches; caustic photons "
        "(light, mirrors, then a diffuse surface) may land in %s connected to them, "
        "and get a caustic map where they do\n",
        Rooms(plan.specular_source_rooms).c_str(), Rooms(plan.caustic_rooms).c_str());
  }
  if (traced) {
    std::printf("  after the trace %s loaded, %s never loaded\n", Rooms(loaded_rooms).c_str(),
                Rooms(rooms - loaded_rooms).c_str());
  }
  if (plan.decoded_rooms == 0) {
    std::printf("read the facts records of %s in %.1f ms\n", Rooms(rooms).c_str(),
                plan.seconds * 1e3);
  } else {
    std::printf(
        "read %s in %s: %s without a facts record (generated by an older Cellar) decoded, %s "
        "from %s\n",
        Rooms(rooms).c_str(), Duration(plan.seconds).c_str(), Rooms(plan.decoded_rooms).c_str(),
        Bytes(plan.decoded_bytes).c_str(), Bytes(plan.compressed_bytes).c_str());
  }
  return kExitSuccess;
}

}  // namespace cellar
