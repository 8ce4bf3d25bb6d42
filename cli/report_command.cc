#include "cli/report_command.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/room_args.h"
#include "engine/output_file.h"
#include "render/false_colour.h"
#include "render/irradiance.h"
#include "render/png_image.h"
#include "schema/building_db.h"

namespace cellar {
namespace {

using nlohmann::json;

const Choices<ReportFormat>& FormatChoices() {
  static const Choices<ReportFormat> choices = {
      {"text", ReportFormat::kText}, {"csv", ReportFormat::kCsv}, {"json", ReportFormat::kJson}};
  return choices;
}

const Choices<bool>& MappingChoices() {
  static const Choices<bool> choices = {{"linear", false}, {"log", true}};
  return choices;
}

// A CSV field: quoted, with its quotes doubled, when it holds a comma, a quote or a line break.
std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// What the figures are, printed above the text table.
std::string Method(const ReportCommandOptions& a) {
  char band[96] = "";
  if (a.plane.wall_band > 0) {
    std::snprintf(band, sizeof band, " and at least %.2f m from its outline", a.plane.wall_band);
  }
  const std::string band_text = band;
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "work plane %.2f m above each room's floor, facing up; grid: each room's floor "
                "box divided evenly into cells of at most %.2f m, a point at each cell centre "
                "over the floor%s; illuminance by the work-plane probe (direct by shadow rays, "
                "indirect gathered, %u rays a point, k %u); lux = 683 * (0.2126 R + 0.7152 G + "
                "0.0722 B) of the irradiance",
                a.plane.height, a.plane.max_spacing, band_text.c_str(), a.probe.gather_rays,
                a.probe.irradiance.k);
  return buf;
}

// Makes `dir` when it does not exist (one level). IOError "--plan-dir DIR: REASON".
Status EnsureDirectory(const std::string& dir) {
  struct stat st;
  if (::stat(dir.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) return Status::OK();
    return Status::IOError("--plan-dir " + dir + ": not a directory");
  }
  if (::mkdir(dir.c_str(), 0777) != 0) {
    return Status::IOError("--plan-dir " + dir + ": mkdir: " + std::strerror(errno));
  }
  return Status::OK();
}

}  // namespace

void SetupReportCommand(CLI::App& app) {
  auto a = std::make_shared<ReportCommandOptions>();
  a->probe.indirect = IndirectMethod::kAuto;
  CLI::App* p = app.add_subcommand(
      "report",
      "Work-plane illuminance per room, the figures EN 12464-1 asks for: floor area, mean, "
      "minimum and maximum illuminance (lux) and the uniformity Emin/Emean, from the work-plane "
      "probe (`cellar probe`, points in free space: direct light by shadow rays, indirect light "
      "gathered through the portals) on a grid per room: the room's floor box divided evenly "
      "into cells of at most --spacing metres, a point at each cell centre that lies over the "
      "floor, --height above it. Points inside furniture are left out and counted. "
      "lux = 683 * (0.2126 R + 0.7152 G + 0.0722 B) of the irradiance. Run `cellar trace` and "
      "`cellar maps` first.");
  AddDatabaseArgument(*p, &a->db);
  p->add_option("--room", a->rooms, "Only this room, by number or name (repeatable)")
      ->type_name("ROOM")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  p->add_option("--height", a->plane.height, "Work-plane height above the floor, metres")
      ->capture_default_str()
      ->check(NumberAbove(0, false, 1000));
  p->add_option("--spacing", a->plane.max_spacing, "Largest grid cell side, metres")
      ->capture_default_str()
      ->check(NumberAbove(0, false, 1e6));
  p->add_option("--wall-band", a->plane.wall_band,
                "Leave out points nearer than this to the floor's outline, metres (EN 12464-1: "
                "0.5 where the task area is not known; 0 keeps the whole floor)")
      ->capture_default_str()
      ->check(NumberAbove(0, true, 1e6));
  AddEstimateOptions(*p, &a->probe.irradiance.k, &a->probe.irradiance.max_radius);
  p->add_option("--gather-rays", a->probe.gather_rays, "Hemisphere gathering: rays per point")
      ->capture_default_str()
      ->check(IntegerBetween(1, kMaxGatherRays));
  p->add_option("--light-samples", a->probe.rect_light_samples,
                "n, for n x n shadow-ray points per rectangular light")
      ->capture_default_str()
      ->check(IntegerBetween(1, 1024));
  AddChoiceOption(*p, "--format", &a->format, FormatChoices(), "Output: a text table, CSV or JSON",
                  "text");
  p->add_option("--plan-dir", a->plan_dir,
                "Also write a false-colour illuminance map per storey, DIR/storey-N.png (made "
                "when missing), with its lux scale");
  p->add_option("--scale", a->scale,
                "MIN:MAX: the plans' lux scale (default: 0 to the largest "
                "value, rounded up; every storey on one scale)");
  AddChoiceOption(*p, "--scale-mapping", &a->log_scale, MappingChoices(),
                  "How lux map onto the plans' colours", "linear");
  p->add_flag("--preview", a->probe.preview,
              "Report on an unfinished trace or rooms without a photon map");
  p->callback([a] { ExitWith(RunReportCommand(*a)); });
}

int RunReportCommand(const ReportCommandOptions& a) {
  FalseColourScale scale;
  scale.log = a.log_scale.value_or(false);
  Status s;
  if (!a.scale.empty()) {
    if (a.plan_dir.empty()) return FailUsage("report", "--scale goes with --plan-dir");
    s = ParseFalseColourScale(a.scale, &scale);
    if (!s.ok()) return FailUsage("report", s.message());
  }
  std::unique_ptr<BuildingDb> db;
  s = BuildingDb::Open(a.db, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  std::vector<uint32_t> rooms;
  if (a.rooms.empty()) {
    for (uint32_t i = 0; i < db->meta().room_count; ++i) rooms.push_back(i);
  } else {
    std::vector<std::string> names;
    s = ReadRoomNames(*db, &names);
    if (!s.ok()) return Fail(s);
    for (const std::string& word : a.rooms) {
      uint32_t room = 0;
      s = ResolveRoomName(word, names, "--room", &room);
      if (!s.ok()) return Fail(s);
      rooms.push_back(room);
    }
  }
  if (!a.plan_dir.empty()) {
    s = EnsureDirectory(a.plan_dir);
    if (!s.ok()) return FailIn("report", s);
  }

  std::vector<RoomIlluminance> results(rooms.size());
  ProgressReporter progress("report", a.progress);
  uint64_t points = 0;
  for (size_t i = 0; i < rooms.size(); ++i) {
    if (progress.Due(false)) {
      progress.Show("room " + std::to_string(i + 1) + " of " + std::to_string(rooms.size()) + ", " +
                        std::to_string(points) + " points probed",
                    false);
    }
    s = ComputeRoomIlluminance(*db, rooms[i], a.plane, a.probe, &results[i]);
    if (!s.ok()) return Fail(s);
    points += results[i].grid.points.size();
  }
  if (progress.Due(true)) {
    progress.Show(
        std::to_string(rooms.size()) + " rooms, " + std::to_string(points) + " points probed",
        true);
  }

  // The plans, all computed before any is committed.
  std::vector<std::string> plan_files;
  if (!a.plan_dir.empty()) {
    std::map<uint32_t, std::vector<const RoomIlluminance*>> storeys;
    std::vector<float> all;
    for (const RoomIlluminance& r : results) {
      if (!r.grid.has_floor) continue;
      storeys[r.storey].push_back(&r);
      for (double v : r.lux) all.push_back(float(v));
    }
    if (storeys.empty()) return FailIn("report", "--plan-dir: no room has a floor to draw");
    if (a.scale.empty()) scale = AutoFalseColourScale(all, scale.log);
    std::vector<std::unique_ptr<OutputFile>> files;
    for (const auto& [storey, list] : storeys) {
      double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
      for (const RoomIlluminance* r : list) {
        x0 = std::min(x0, r->grid.lo.x);
        y0 = std::min(y0, r->grid.lo.y);
        x1 = std::max(x1, r->grid.hi.x);
        y1 = std::max(y1, r->grid.hi.y);
      }
      const double extent = std::max(x1 - x0, y1 - y0);
      Rgb8Image picture;
      DrawIlluminancePlan(list, scale, PlanPixelsPerMetre(extent), &picture);
      const std::string path = a.plan_dir + "/storey-" + std::to_string(storey) + ".png";
      auto out = std::make_unique<OutputFile>();
      s = out->Open(path);
      if (s.ok()) s = WriteSrgb8Png(picture.rgb, picture.width, picture.height, out.get());
      if (!s.ok()) return Fail(s);
      files.push_back(std::move(out));
      plan_files.push_back(path);
    }
    for (auto& f : files) {
      s = f->Commit();
      if (!s.ok()) return Fail(s);
    }
  }

  if (a.format == ReportFormat::kJson) {
    json jr = json::array();
    for (const RoomIlluminance& r : results) {
      json j = {{"room", r.room},
                {"name", r.name},
                {"storey", r.storey},
                {"floor_area_m2", r.grid.floor_area},
                {"has_floor", r.grid.has_floor},
                {"points", r.stats.points},
                {"excluded_points", r.excluded},
                {"grid", {r.grid.nx, r.grid.ny}},
                {"spacing_m", {r.grid.spacing_x, r.grid.spacing_y}},
                {"work_plane_z_m", r.grid.z},
                {"floor_box_m", {{r.grid.lo.x, r.grid.lo.y}, {r.grid.hi.x, r.grid.hi.y}}},
                {"mean_lux", r.stats.mean},
                {"min_lux", r.stats.min},
                {"max_lux", r.stats.max},
                {"uniformity", r.stats.uniformity}};
      jr.push_back(j);
    }
    json j = {{"path", a.db},
              {"work_plane_height_m", a.plane.height},
              {"max_spacing_m", a.plane.max_spacing},
              {"wall_band_m", a.plane.wall_band},
              {"gather_rays", a.probe.gather_rays},
              {"k", a.probe.irradiance.k},
              {"max_radius", a.probe.irradiance.max_radius},
              {"luminous_efficacy_lm_per_w", kLuminousEfficacy},
              {"luminous_weights", {kLuminousWeights.x, kLuminousWeights.y, kLuminousWeights.z}},
              {"plans", plan_files},
              {"rooms", jr}};
    if (!plan_files.empty()) {
      j["plan_scale_lux"] = {scale.min, scale.max};
      j["plan_scale_mapping"] = scale.log ? "log" : "linear";
    }
    std::printf("%s\n", j.dump(2).c_str());
    return kExitSuccess;
  }
  if (a.format == ReportFormat::kCsv) {
    std::printf(
        "room,name,storey,floor_area_m2,points,excluded_points,grid_nx,grid_ny,spacing_x_m,"
        "spacing_y_m,mean_lux,min_lux,max_lux,uniformity\n");
    for (const RoomIlluminance& r : results) {
      std::printf("%u,%s,%u,%.4f,%llu,%llu,%u,%u,%.4f,%.4f,%.6g,%.6g,%.6g,%.4f\n", r.room,
                  CsvField(r.name).c_str(), r.storey, r.grid.floor_area,
                  (unsigned long long)r.stats.points, (unsigned long long)r.excluded, r.grid.nx,
                  r.grid.ny, r.grid.spacing_x, r.grid.spacing_y, r.stats.mean, r.stats.min,
                  r.stats.max, r.stats.uniformity);
    }
    return kExitSuccess;
  }
  std::printf("report of %s: %s\n", a.db.c_str(), Method(a).c_str());
  std::printf("%5s  %-24s %6s %9s %7s %10s %10s %10s %7s\n", "room", "name", "storey", "area m2",
              "points", "Em lux", "Emin lux", "Emax lux", "U0");
  for (const RoomIlluminance& r : results) {
    if (r.stats.points == 0) {
      std::printf("%5u  %-24s %6u %9.2f %7s  -- %s\n", r.room, r.name.c_str(), r.storey,
                  r.grid.floor_area, "0",
                  !r.grid.has_floor ? "no floor (no horizontal surface at its lowest level)"
                                    : "no point probed (all inside furniture)");
      continue;
    }
    std::printf("%5u  %-24s %6u %9.2f %7llu %10.1f %10.1f %10.1f %7.3f\n", r.room, r.name.c_str(),
                r.storey, r.grid.floor_area, (unsigned long long)r.stats.points, r.stats.mean,
                r.stats.min, r.stats.max, r.stats.uniformity);
  }
  uint64_t excluded = 0;
  for (const RoomIlluminance& r : results) excluded += r.excluded;
  if (excluded > 0) {
    std::printf("%llu grid points inside furniture left out\n", (unsigned long long)excluded);
  }
  for (const std::string& f : plan_files) {
    std::printf("plan %s: %s scale %.4g to %.4g lux\n", f.c_str(), scale.log ? "log" : "linear",
                scale.min, scale.max);
  }
  return kExitSuccess;
}

}  // namespace cellar
