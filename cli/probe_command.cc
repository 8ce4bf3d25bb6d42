#include "cli/probe_command.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/probe_args.h"
#include "schema/building_db.h"

namespace cellar {
namespace {

using nlohmann::json;

int Fail(const Status& s) {
  std::fprintf(stderr, "cellar: %s\n", s.ToString().c_str());
  return 1;
}

Status ParseWhole(const std::string& option, const std::string& w, double lo, double hi,
                  double* v) {
  if (!probe_args_internal::ParseFinite(w, v) || *v != std::floor(*v) || *v < lo || *v > hi) {
    char range[96];
    std::snprintf(range, sizeof range, "%.0f to %.0f", lo, hi);
    return Status::InvalidArgument(option + " must be a whole number from " + range + ", not '" +
                                   w + "'");
  }
  return Status::OK();
}

Status ParseNumbers(ProbeArgs* a) {
  double v;
  CELLAR_RETURN_IF_ERROR(ParseWhole("--room", a->room_word, 0, 4294967295.0, &v));
  a->room = uint32_t(v);
  CELLAR_RETURN_IF_ERROR(ParseWhole("--k", a->k_word, 1, kMaxIrradianceK, &v));
  a->options.irradiance.k = uint32_t(v);
  if (!probe_args_internal::ParseFinite(a->max_radius_word, &v) || !(v > 0) || v > 1e6) {
    return Status::InvalidArgument("--max-radius must be a positive number of metres, not '" +
                                   a->max_radius_word + "'");
  }
  a->options.irradiance.max_radius = float(v);
  if (!probe_args_internal::ParseFinite(a->min_normal_cos_word, &v) || v > 1) {
    return Status::InvalidArgument("--min-normal-cos must be a number <= 1, not '" +
                                   a->min_normal_cos_word + "'");
  }
  a->options.irradiance.min_normal_cos = float(std::max(v, -2.0));
  CELLAR_RETURN_IF_ERROR(ParseWhole("--light-samples", a->light_samples_word, 1, 1024, &v));
  a->options.rect_light_samples = uint32_t(v);
  return Status::OK();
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

CLI::App* AddProbeCommand(CLI::App* app, ProbeArgs* a) {
  auto* p = app->add_subcommand(
      "probe",
      "Irradiance (W/m^2, RGB) and illuminance (lux) at surface points of one room, from its "
      "photon map (run `cellar trace` and `cellar maps` first); direct light (photons straight "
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
  p->add_option("DB", a->db, "Database directory")->required();
  p->add_option("--room", a->room_word, "The room the points are in")->required();
  p->add_option("--point", a->point_words, "X Y Z NX NY NZ: a point and its surface normal")
      ->expected(6)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  p->add_option("--points", a->points_file, "File of points, one 'X Y Z NX NY NZ' per line");
  p->add_option("--plane", a->plane_words,
                "OX OY OZ UX UY UZ VX VY VZ NU NV: NU x NV points on a rectangle")
      ->expected(11);
  p->add_option("--k", a->k_word, "Photons per estimate, at most")->capture_default_str();
  p->add_option("--max-radius", a->max_radius_word, "Largest search radius, metres")
      ->capture_default_str();
  p->add_option("--filter", a->filter,
                "Kernel: constant (the paper's), cone (Jensen's, k = 1) or epanechnikov")
      ->capture_default_str();
  p->add_option("--min-normal-cos", a->min_normal_cos_word,
                "Leave out photons whose surface normal makes a cosine below this with the "
                "point's normal (-1: keep all)")
      ->capture_default_str();
  p->add_option("--direct", a->direct,
                "Direct part from: photons (bounce-0 photons of the estimate) or rays (shadow "
                "rays to the room's lights and those seen through portals; exact for point "
                "lights, --light-samples^2 points per rectangular light)")
      ->capture_default_str();
  p->add_option("--light-samples", a->light_samples_word,
                "--direct rays: n, for n x n points per rectangular light")
      ->capture_default_str();
  p->add_option("--accel", a->accel,
                "--direct rays: ray casting by embree (BVH built at load) or grid (the stored "
                "uniform grids)")
      ->capture_default_str();
  p->add_flag("--json", a->json, "Print JSON");
  p->add_flag("--preview", a->options.preview,
              "Probe an unfinished trace or a room without a photon map (refused without it)");
  return p;
}

int RunProbe(ProbeArgs& a) {
  Status s = ParseNumbers(&a);
  if (!s.ok()) return Fail(s);
  s = ParseIrradianceFilter(a.filter, &a.options.irradiance.filter);
  if (!s.ok()) return Fail(s);
  s = ParseDirectMethod(a.direct, &a.options.direct);
  if (!s.ok()) return Fail(s);
  s = ParseAccelKind(a.accel, &a.options.accel);
  if (!s.ok()) return Fail(s);

  std::vector<ProbePoint> points;
  if (!a.point_words.empty()) {
    s = ParseProbePointArgs(a.point_words, &points);
    if (!s.ok()) return Fail(s);
  }
  if (!a.points_file.empty()) {
    s = ReadPointsFile(a.points_file, &points);
    if (!s.ok()) return Fail(s);
  }
  if (!a.plane_words.empty()) {
    s = ParseProbePlaneArgs(a.plane_words, &points);
    if (!s.ok()) return Fail(s);
  }
  if (points.empty()) {
    return Fail(Status::InvalidArgument("no point to probe: give --point, --points or --plane"));
  }

  std::unique_ptr<BuildingDb> db;
  s = BuildingDb::Open(a.db, BuildingOpenOptions{.read_only = true}, &db);
  if (!s.ok()) return Fail(s);
  std::vector<ProbeResult> results;
  s = ProbeRoom(*db, a.room, points, a.options, &results);
  if (!s.ok()) return Fail(s);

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
                {"radius", r.photons.radius}};
      if (a.options.direct == DirectMethod::kRays) {
        j["direct_photon_estimate"] = Rgb(r.photons.direct);
        j["shadow_rays"] = r.shadow_rays;
      }
      jp.push_back(j);
    }
    json j = {{"path", a.db},
              {"room", a.room},
              {"k", io.k},
              {"max_radius", io.max_radius},
              {"filter", IrradianceFilterName(io.filter)},
              {"min_normal_cos", io.min_normal_cos},
              {"direct_from", DirectMethodName(a.options.direct)},
              {"units", {{"irradiance", "W/m^2"}, {"illuminance", "lux"}}},
              {"luminous_weights", Rgb(kLuminousWeights)},
              {"points", jp}};
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf(
      "probe of room %u: %zu points, k %u, max radius %g m, %s filter, direct from %s; "
      "irradiance in W/m^2 (R G B)\n",
      a.room, results.size(), io.k, double(io.max_radius), IrradianceFilterName(io.filter),
      DirectMethodName(a.options.direct));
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
    std::printf("%5zu %32s  %-26s %-26s %-26s %10.1f %7u %8.4f\n", i + 1, pos,
                rgb(r.direct).c_str(), rgb(r.indirect).c_str(), rgb(r.total).c_str(),
                double(Illuminance(r.total)), r.photons.photons, double(r.photons.radius));
  }
  return 0;
}

}  // namespace cellar
