#include "cli/probe_command.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/common_options.h"
#include "cli/errors.h"
#include "cli/probe_args.h"
#include "cli/room_args.h"
#include "schema/building_db.h"

namespace cellar {
namespace {

using nlohmann::json;

const Choices<DirectMethod>& DirectChoices() {
  static const Choices<DirectMethod> choices = {
      {DirectMethodName(DirectMethod::kPhotons), DirectMethod::kPhotons},
      {DirectMethodName(DirectMethod::kRays), DirectMethod::kRays}};
  return choices;
}

const Choices<IndirectMethod>& IndirectChoices() {
  static const Choices<IndirectMethod> choices = {
      {IndirectMethodName(IndirectMethod::kAuto), IndirectMethod::kAuto},
      {IndirectMethodName(IndirectMethod::kPhotons), IndirectMethod::kPhotons},
      {IndirectMethodName(IndirectMethod::kGather), IndirectMethod::kGather}};
  return choices;
}

Status ReadPointsFile(const std::string& path, std::vector<ProbePoint>* points) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Status::IOError("cannot read points file '" + path + "': " + std::strerror(errno));
  }
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::IOError("cannot read points file '" + path + "'");
  return ParseProbePointsText(ss.str(), path, points);
}

json Rgb(Vec3f v) { return json::array({v.x, v.y, v.z}); }

}  // namespace

void SetupProbeCommand(CLI::App& app) {
  auto a = std::make_shared<ProbeCommandOptions>();
  CLI::App* p = app.add_subcommand(
      "probe",
      "Irradiance (W/m^2, RGB) and illuminance (lux) at points of one room (on its surfaces, "
      "or anywhere inside it with --indirect auto or gather), from its photon map (run `cellar "
      "trace` and `cellar maps` first); direct light (photons straight "
      "from a light) and indirect light (reflected at least once) apart.\n"
      "Points are in world coordinates (metres), each with the normal of its surface pointing "
      "to the side the light arrives from:\n"
      "  --point X Y Z NX NY NZ     (repeatable)\n"
      "  --points FILE              one 'X Y Z NX NY NZ' per line (spaces, tabs or commas; '#' "
      "starts a comment)\n"
      "  --plane OX OY OZ UX UY UZ VX VY VZ NU NV\n"
      "                             the rectangle with corner O and edges U, V, probed at the "
      "centres of NU x NV cells; the normal is U x V normalised (swap U and V to flip it). "
      "Example, a 4 x 4 m floor at z = 0 on a 0.5 m grid, facing up: --plane 0 0 0 4 0 0 0 4 0 "
      "8 8\n"
      "Estimate: the k nearest photons within --max-radius whose surface faces the normal, "
      "weighted by --filter over the disc they span (constant: power / (pi r^2), the paper's). "
      "lux = 683 * (0.2126 R + 0.7152 G + 0.0722 B); for white light 683 * E.");
  AddDatabaseArgument(*p, &a->db);
  p->add_option("--room", a->room, "The room the points are in, by number or by name")
      ->required()
      ->type_name("ROOM");
  p->add_option("--point", a->point_words, "X Y Z NX NY NZ: a point and its surface normal")
      ->expected(6)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  p->add_option("--points", a->points_file, "File of points, one 'X Y Z NX NY NZ' per line");
  p->add_option("--plane", a->plane_words,
                "OX OY OZ UX UY UZ VX VY VZ NU NV: NU x NV points on a rectangle")
      ->expected(11);
  IrradianceOptions& io = a->options.irradiance;
  AddEstimateOptions(*p, &io.k, &io.max_radius);
  p->add_option("--caustic-k", a->options.caustic_k_nearest,
                "Caustic estimate (the renderer's): each caustic photon's disc reaches its k-th "
                "nearest caustic neighbour")
      ->capture_default_str()
      ->check(IntegerBetween(1, kMaxIrradianceK));
  p->add_option("--caustic-radius", a->options.caustic_max_radius,
                "Caustic estimate: the largest disc radius, metres")
      ->capture_default_str()
      ->check(NumberAbove(0, false, 1e6));
  AddChoiceOption(*p, "--filter", &io.filter, FilterChoices(),
                  "Kernel: constant (the paper's), cone (Jensen's, k = 1) or epanechnikov",
                  IrradianceFilterName(io.filter));
  p->add_option("--min-normal-cos", io.min_normal_cos,
                "Leave out photons whose surface normal makes a cosine below this with the "
                "point's normal (-1: keep all)")
      ->capture_default_str()
      ->check(NumberBetween(-1, 1));
  AddChoiceOption(*p, "--direct", &a->options.direct, DirectChoices(),
                  "Direct part from: photons (bounce-0 photons of the estimate) or rays (shadow "
                  "rays to the room's lights and those seen through portals; exact for point "
                  "lights, --light-samples^2 points per rectangular light)",
                  DirectMethodName(a->options.direct));
  p->add_option("--light-samples", a->options.rect_light_samples,
                "--direct rays: n, for n x n points per rectangular light")
      ->capture_default_str()
      ->check(IntegerBetween(1, 1024));
  AddAccelOption(*p, &a->options.accel,
                 "--direct rays: ray casting by embree (BVH built at load) or grid (the stored "
                 "uniform grids)");
  AddChoiceOption(*p, "--indirect", &a->options.indirect, IndirectChoices(),
                  "Indirect part from: photons (the density estimate, for points on a surface), "
                  "gather (--gather-rays rays from the point, the photon maps' radiance where "
                  "they land, through portals; direct then by rays) or auto (photons on a "
                  "surface, gather anywhere else: work planes, free space)",
                  IndirectMethodName(a->options.indirect));
  p->add_option("--gather-rays", a->options.gather_rays, "Hemisphere gathering: rays per point")
      ->capture_default_str()
      ->check(IntegerBetween(1, kMaxGatherRays));
  p->add_flag(
      "--portals,!--no-portals", a->options.through_portals,
      "--no-portals: density estimates see only the room's own photons, not those its portals "
      "show of the rooms behind them");
  p->add_flag("--json", a->json, "Print JSON");
  p->add_flag("--preview", a->options.preview,
              "Probe an unfinished trace or a room without a photon map (refused without it)");
  p->callback([a] { ExitWith(RunProbeCommand(*a)); });
}

int RunProbeCommand(const ProbeCommandOptions& a) {
  Status s;
  std::vector<ProbePoint> points;
  if (!a.point_words.empty()) {
    s = ParseProbePointArgs(a.point_words, &points);
    if (!s.ok()) return FailUsage("probe", s.message());
  }
  if (!a.points_file.empty()) {
    s = ReadPointsFile(a.points_file, &points);
    if (!s.ok()) return Fail(s);
  }
  if (!a.plane_words.empty()) {
    s = ParseProbePlaneArgs(a.plane_words, &points);
    if (!s.ok()) return FailUsage("probe", s.message());
  }
  if (points.empty())
    return FailUsage("probe", "no point to probe: give --point, --points or --plane");

  std::unique_ptr<BuildingDb> db;
  s = BuildingDb::Open(a.db, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  uint32_t room = 0;
  s = ResolveRoom(*db, a.room, "--room", &room);
  if (!s.ok()) return Fail(s);
  std::vector<ProbeResult> results;
  ProbeOptions options = a.options;
  // One point is answered or refused; in a grid a bad point is marked and counted.
  options.mark_bad_points = points.size() > 1;
  s = ProbeRoom(*db, room, points, options, &results);
  if (!s.ok()) return Fail(s);
  size_t bad = 0, gathered = 0;
  for (const ProbeResult& r : results) {
    bad += r.problem != PointProblem::kNone;
    gathered += r.gathered;
  }

  const IrradianceOptions& io = a.options.irradiance;
  if (a.json) {
    json jp = json::array();
    for (const ProbeResult& r : results) {
      json j = {{"position", {r.point.position.x, r.point.position.y, r.point.position.z}},
                {"normal", Rgb(r.point.normal)},
                {"direct", Rgb(r.direct)},
                {"indirect", Rgb(r.indirect)},
                {"total", Rgb(r.total)},
                {"lux", Illuminance(r.total)},
                {"direct_lux", Illuminance(r.direct)},
                {"indirect_lux", Illuminance(r.indirect)},
                {"photons", r.photons.photons},
                {"direct_photons", r.photons.direct_photons},
                {"radius", r.photons.radius},
                {"indirect_from", r.gathered ? "gather" : "photons"}};
      if (r.problem != PointProblem::kNone) j["problem"] = PointProblemName(r.problem);
      if (r.gathered) j["gather_segments"] = r.gather_segments;
      if (a.options.direct == DirectMethod::kRays || r.gathered) {
        j["direct_photon_estimate"] = Rgb(r.photons.direct);
        j["shadow_rays"] = r.shadow_rays;
      }
      jp.push_back(j);
    }
    json j = {{"path", a.db},
              {"room", room},
              {"k", io.k},
              {"max_radius", io.max_radius},
              {"filter", IrradianceFilterName(io.filter)},
              {"min_normal_cos", io.min_normal_cos},
              {"direct_from", DirectMethodName(a.options.direct)},
              {"indirect", IndirectMethodName(a.options.indirect)},
              {"gather_rays", a.options.gather_rays},
              {"through_portals", a.options.through_portals},
              {"gathered_points", gathered},
              {"bad_points", bad},
              {"units", {{"irradiance", "W/m^2"}, {"illuminance", "lux"}}},
              {"luminous_weights", Rgb(kLuminousWeights)},
              {"points", jp}};
    std::printf("%s\n", j.dump(2).c_str());
    return kExitSuccess;
  }
  std::printf(
      "probe of room %u: %zu points, k %u, max radius %g m, %s filter, direct from %s; "
      "indirect %s (%zu points gathered, %u rays each); irradiance in W/m^2 (R G B)\n",
      room, results.size(), io.k, double(io.max_radius), IrradianceFilterName(io.filter),
      DirectMethodName(a.options.direct), IndirectMethodName(a.options.indirect), gathered,
      a.options.gather_rays);
  std::printf("%5s %32s  %-26s %-26s %-26s %10s %7s %8s\n", "point", "x y z (m)", "direct",
              "indirect", "total", "lux", "photons", "radius");
  auto rgb = [](Vec3f v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.4g %.4g %.4g", double(v.x), double(v.y), double(v.z));
    return std::string(buf);
  };
  for (size_t i = 0; i < results.size(); ++i) {
    const ProbeResult& r = results[i];
    char pos[80];
    std::snprintf(pos, sizeof pos, "%.3f %.3f %.3f", r.point.position.x, r.point.position.y,
                  r.point.position.z);
    if (r.problem != PointProblem::kNone) {
      std::printf("%5zu %32s  -- %s: not probed\n", i + 1, pos, PointProblemName(r.problem));
      continue;
    }
    if (r.gathered) {
      std::printf("%5zu %32s  %-26s %-26s %-26s %10.1f  gathered\n", i + 1, pos,
                  rgb(r.direct).c_str(), rgb(r.indirect).c_str(), rgb(r.total).c_str(),
                  double(Illuminance(r.total)));
      continue;
    }
    std::printf("%5zu %32s  %-26s %-26s %-26s %10.1f %7u %8.4f\n", i + 1, pos,
                rgb(r.direct).c_str(), rgb(r.indirect).c_str(), rgb(r.total).c_str(),
                double(Illuminance(r.total)), r.photons.photons, double(r.photons.radius));
  }
  if (bad > 0) {
    std::printf("%zu of %zu points not probed (outside room %u or inside a solid)\n", bad,
                results.size(), room);
  }
  return kExitSuccess;
}

}  // namespace cellar
