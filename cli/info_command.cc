#include "cli/info_command.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "schema/building_db.h"
#include "schema/intensity_table.h"

namespace cellar {

void SetupInfoCommand(CLI::App& app) {
  auto o = std::make_shared<InfoCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "The building's figures (the paper's Tables 1 and 2) and the database file's space: live "
      "bytes (the two meta pages and every table's branch, leaf and overflow pages), free "
      "pages, and file/live");
  AddDatabaseArgument(*cmd, &o->db);
  cmd->add_flag("--json", o->json, "Print JSON");
  cmd->callback([o] { ExitWith(RunInfoCommand(*o)); });
}

int RunInfoCommand(const InfoCommandOptions& a) {
  using nlohmann::json;
  const std::string& path = a.db;
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Open(path, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  const BuildingMeta& m = db->meta();
  const double avg = m.room_count ? double(m.triangle_count) / m.room_count : 0;
  SpaceUsage space;
  s = db->env().MeasureSpace(&space);
  if (!s.ok()) return Fail(s);
  // The photons stored (in impact blocks and in photon maps: `cellar maps` moves them from the
  // first to the second), from the records' headers, and what the tables take per photon and per
  // triangle (their pages, as counted above).
  uint64_t block_photons = 0, map_photons = 0;
  // The lights' luminous flux (schema/intensity_table.h: 683 lm/W of luminance-weighted RGB
  // watts) and their colour temperatures, from the rooms' facts (their geometry is not decoded;
  // a room whose facts predate the light powers is read whole).
  double lumens = 0;
  Vec3f watts{0, 0, 0};
  std::map<long, std::pair<uint32_t, double>> by_cct;  // CCT to 10 K: lights, lumens
  auto add_light = [&](Vec3f power) {
    const double lm = LuminousFlux(power);
    lumens += lm;
    watts += power;
    if (!(lm > 0)) return;
    const long cct = std::lround(CorrelatedColourTemperature(power) / 10) * 10;
    by_cct[cct].first++;
    by_cct[cct].second += lm;
  };
  {
    ReadTransaction txn;
    s = db->env().BeginRead(&txn);
    if (!s.ok()) return Fail(s);
    for (uint32_t r = 0; r < m.room_count && s.ok(); ++r) {
      uint64_t n = 0, in_maps = 0;
      bool has_map = false;
      s = CountRoomImpacts(txn, db->tables(), r, &n);
      if (s.ok()) s = CountMapPhotons(txn, db->tables(), r, &in_maps, &has_map);
      block_photons += n;
      map_photons += in_maps;
      if (!s.ok()) break;
      RoomFacts facts;
      s = ReadRoomFacts(txn, db->tables(), r, &facts);
      if (s.ok() && facts.light_powers.size() == facts.lights) {
        for (Vec3f p : facts.light_powers) add_light(p);
      } else if (s.ok() || s.IsNotFound()) {
        Room room;
        s = ReadRoom(txn, db->tables(), r, &room);
        if (s.ok()) for (const Light& l : room.lights) add_light(l.power);
      }
    }
    if (!s.ok()) return Fail(s);
  }
  auto table_bytes = [&](const char* name) -> uint64_t {
    for (const TableSpace& t : space.tables) {
      if (t.name == name) return t.pages() * space.page_bytes;
    }
    return 0;
  };
  auto per = [](uint64_t bytes, uint64_t n) { return n > 0 ? double(bytes) / double(n) : 0.0; };
  const uint64_t photons = block_photons + map_photons;
  const double impact_bytes_per_photon = per(table_bytes("impacts"), photons);
  const double map_bytes_per_photon = per(table_bytes("maps"), photons);
  const double room_bytes_per_triangle = per(table_bytes("rooms"), m.triangle_count);
  const double grid_bytes_per_triangle = per(table_bytes("grids"), m.triangle_count);
  if (a.json) {
    json tables = json::object();
    for (const TableSpace& t : space.tables) {
      tables[t.name] = {{"entries", t.entries},
                        {"branch_pages", t.branch_pages},
                        {"leaf_pages", t.leaf_pages},
                        {"overflow_pages", t.overflow_pages},
                        {"bytes", t.pages() * space.page_bytes}};
    }
    json ccts = json::array();
    for (const auto& [cct, v] : by_cct) {
      ccts.push_back({{"cct_k", cct}, {"lights", v.first}, {"lumens", v.second}});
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
                {"tables", tables}}},
              {"photons",
               {{"in_impact_blocks", block_photons},
                {"in_maps", map_photons},
                {"impact_bytes_per_photon", impact_bytes_per_photon},
                {"map_bytes_per_photon", map_bytes_per_photon},
                {"bytes_per_photon", impact_bytes_per_photon + map_bytes_per_photon}}},
              {"luminous_flux_lm", lumens},
              {"light_watts", {watts.x, watts.y, watts.z}},
              {"light_colour_temperatures", ccts},
              {"room_bytes_per_triangle", room_bytes_per_triangle},
              {"grid_bytes_per_triangle", grid_bytes_per_triangle},
              {"bytes_per_triangle", room_bytes_per_triangle + grid_bytes_per_triangle}};
    std::printf("%s\n", j.dump(2).c_str());
    return kExitSuccess;
  }
  std::printf("building        %s %s\n", m.generator.c_str(), m.generator_params.c_str());
  std::printf("triangles       %s\n", Thousands(m.triangle_count).c_str());
  std::printf("rooms           %u\n", m.room_count);
  std::printf("lights          %u\n", m.light_count);
  std::string cct_text;
  for (const auto& [cct, v] : by_cct) {
    cct_text += (cct_text.empty() ? "" : ", ") + std::to_string(cct) + " K: " +
                std::to_string(v.first) + (v.first == 1 ? " light " : " lights ") +
                Thousands(uint64_t(std::llround(v.second))) + " lm";
  }
  std::printf("luminous flux   %s lm (RGB %.4g %.4g %.4g W at 683 lm/W)%s%s\n",
              Thousands(uint64_t(std::llround(lumens))).c_str(), double(watts.x), double(watts.y),
              double(watts.z), cct_text.empty() ? "" : "; ", cct_text.c_str());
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
  std::printf(
      "photons         %s stored (%s in impact blocks, %s in maps): %.2f bytes each "
      "(impacts %.2f, maps %.2f)\n",
      Thousands(photons).c_str(), Thousands(block_photons).c_str(), Thousands(map_photons).c_str(),
      impact_bytes_per_photon + map_bytes_per_photon, impact_bytes_per_photon,
      map_bytes_per_photon);
  std::printf("per triangle    %.2f bytes (rooms %.2f, grids %.2f)\n",
              room_bytes_per_triangle + grid_bytes_per_triangle, room_bytes_per_triangle,
              grid_bytes_per_triangle);
  std::printf("bounds          (%.2f, %.2f, %.2f) - (%.2f, %.2f, %.2f) %s\n", m.bounds_lo.x,
              m.bounds_lo.y, m.bounds_lo.z, m.bounds_hi.x, m.bounds_hi.y, m.bounds_hi.z,
              m.units.c_str());
  return kExitSuccess;
}

}  // namespace cellar
