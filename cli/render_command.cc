#include "cli/render_command.h"

#include <cmath>
#include <cstdio>
#include <memory>

#include "cli/camera_args.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "cli/render_checks.h"
#include "cli/room_args.h"
#include "engine/output_file.h"
#include "engine/process_memory.h"
#include "render/camera.h"
#include "render/exr_image.h"
#include "render/false_colour.h"
#include "render/png_image.h"
#include "render/storey_plan.h"
#include "schema/building_db.h"

namespace cellar {
namespace {

// CameraFromView, and when there is no such view, NotFound naming the views there are.
Status CameraFromNamedView(BuildingDb& db, const std::string& view, CameraSpec* camera) {
  Status s = CameraFromView(db, view, camera);
  if (!s.IsNotFound()) return s;
  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
  std::vector<std::string> names;
  CELLAR_RETURN_IF_ERROR(ListViews(txn, db.tables(), &names));
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return Status::NotFound("--view " + view + ": no such view; " +
                          (names.empty() ? std::string("the database stores none")
                                         : "the database's views are " + list) +
                          " (or give --camera)");
}

const Choices<ExrPixelType>& ExrTypeChoices() {
  static const Choices<ExrPixelType> choices = {{"float", ExrPixelType::kFloat},
                                                {"half", ExrPixelType::kHalf}};
  return choices;
}

const Choices<PhotometricQuantity>& QuantityChoices() {
  static const Choices<PhotometricQuantity> choices = {
      {"luminance", PhotometricQuantity::kLuminance},
      {"illuminance", PhotometricQuantity::kIlluminance}};
  return choices;
}

const Choices<bool>& MappingChoices() {
  static const Choices<bool> choices = {{"log", true}, {"linear", false}};
  return choices;
}

// The world bounds of a room's vertices.
Status RoomWorldBounds(BuildingDb& db, uint32_t room, Vec3d* lo, Vec3d* hi) {
  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
  Room r;
  CELLAR_RETURN_IF_ERROR(ReadRoom(txn, db.tables(), room, &r));
  Bounds3f b;
  for (const Vec3f& v : r.vertices) b.Extend(v);
  if (b.Empty()) return Status::InvalidArgument("room " + std::to_string(room) + " is empty");
  *lo = r.origin + Vec3d(b.lo);
  *hi = r.origin + Vec3d(b.hi);
  return Status::OK();
}

// Prints the stored views and the plan views (`--list-views`).
Status ListBuildingViews(BuildingDb& db) {
  std::vector<std::string> names;
  {
    ReadTransaction txn;
    CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
    CELLAR_RETURN_IF_ERROR(ListViews(txn, db.tables(), &names));
  }
  std::printf("%zu stored view%s (--view NAME):\n", names.size(), names.size() == 1 ? "" : "s");
  for (const std::string& n : names) {
    CameraSpec c;
    CELLAR_RETURN_IF_ERROR(CameraFromView(db, n, &c));
    std::printf(
        "  %-16s room %u, eye (%.3f, %.3f, %.3f), target (%.3f, %.3f, %.3f), vertical "
        "field of view %g degrees\n",
        n.c_str(), c.room, c.eye.x, c.eye.y, c.eye.z, c.target.x, c.target.y, c.target.z,
        double(c.vertical_fov_degrees));
  }
  const uint32_t rooms = db.meta().room_count;
  std::printf(
      "plan views (--plan ROOM): straight down over any of the %u rooms, by number (0 to "
      "%u) or name; `cellar plan DB --json` names them\n",
      rooms, rooms == 0 ? 0 : rooms - 1);
  const uint32_t storeys = db.meta().floor_count;
  std::printf("storey plans (--plan-storey N): storeys 0 to %u\n", storeys == 0 ? 0 : storeys - 1);
  return Status::OK();
}

// Three finite numbers, not all zero, for --up.
Status ParseUpVector(const std::vector<std::string>& words, Vec3f* up) {
  double v[3];
  for (int i = 0; i < 3; ++i) {
    const std::string& w = words[size_t(i)];
    char* end = nullptr;
    v[i] = std::strtod(w.c_str(), &end);
    if (w.empty() || end != w.c_str() + w.size() || !std::isfinite(v[i])) {
      return Status::InvalidArgument("--up: '" + w + "' is not a finite number");
    }
  }
  const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(len > 0) || !std::isfinite(len)) return Status::InvalidArgument("--up: the vector is zero");
  *up = Vec3f{float(v[0] / len), float(v[1] / len), float(v[2] / len)};
  return Status::OK();
}

}  // namespace

void SetupRenderCommand(CLI::App& app) {
  auto o = std::make_shared<RenderCommandOptions>();
  o->render.progress = true;  // a line rewritten on a terminal, one every 10 s in a log
  CLI::App* cmd = app.add_subcommand("render", "Render an image room by room through the portals");
  AddDatabaseArgument(*cmd, &o->db);
  cmd->add_option("--view", o->view, "Named view stored by the generator")->capture_default_str();
  cmd->add_option("--camera", o->camera,
                  "ROOM X Y Z TX TY TZ: eye in ROOM looking at the target "
                  "(world coordinates, metres)")
      ->expected(7)
      ->excludes("--view");
  cmd->add_option("--plan", o->plan_room,
                  "ROOM (number or name): a plan view, orthographic and straight down from under "
                  "its ceiling, north (+y) up, the whole room in view")
      ->type_name("ROOM")
      ->excludes("--view")
      ->excludes("--camera");
  cmd->add_option("--plan-storey", o->plan_storey,
                  "N: a plan view of storey N, every room of it rendered straight down from "
                  "under its own ceiling (render/storey_plan.h), north up")
      ->check(IntegerBetween(0, UINT32_MAX))
      ->excludes("--view")
      ->excludes("--camera")
      ->excludes("--plan");
  cmd->add_option("--fov", o->fov,
                  "Vertical field of view, degrees (default: the view's; --camera: 60)")
      ->check(NumberAbove(0, false, 179.9));
  cmd->add_option("--up", o->up, "X Y Z: the camera's up direction (default: the view's; +z)")
      ->expected(3);
  cmd->add_option("--ortho", o->ortho_height,
                  "HEIGHT: an orthographic camera whose image is HEIGHT metres high (its rays "
                  "start on the image plane through the eye, which must lie in the room)")
      ->check(NumberAbove(0, false, 1e6));
  cmd->add_flag("--list-views", o->list_views,
                "Print the views the building offers (stored views and plan views) and exit");
  cmd->add_option("--width", o->render.width, "Image width, pixels")
      ->capture_default_str()
      ->check(IntegerBetween(1, 16384));
  cmd->add_option("--height", o->render.height, "Image height, pixels")
      ->capture_default_str()
      ->check(IntegerBetween(1, 16384));
  cmd->add_option("--spp", o->render.spp, "Samples per pixel")
      ->capture_default_str()
      ->check(IntegerBetween(1, 65536));
  AddThreadsOption(*cmd, &o->render.threads, "Threads that trace the rays");
  AddEstimateOptions(*cmd, &o->render.k_nearest, &o->render.max_radius, "--max-radius,--radius");
  cmd->add_option("--caustic-k", o->render.caustic_k_nearest,
                  "Caustic estimate: each caustic photon's disc reaches its k-th nearest "
                  "caustic neighbour")
      ->capture_default_str()
      ->check(IntegerBetween(1, kMaxIrradianceK));
  cmd->add_option("--caustic-radius", o->render.caustic_max_radius,
                  "Caustic estimate: the largest disc radius, metres")
      ->capture_default_str()
      ->check(NumberAbove(0, false, 1e6));
  cmd->add_option("--exposure", o->exposure,
                  "PNG: exposure, a multiplier of the radiance before the tone curve (0: "
                  "automatic, the log-average luminance of the lit pixels maps to 0.18)")
      ->capture_default_str()
      ->check(NumberAbove(0, /*inclusive=*/true));
  cmd->add_option("--ev", o->ev, "PNG: exposure in stops, the multiplier 2^EV")
      ->check(NumberBetween(-64, 64))
      ->excludes("--exposure")
      ->each([o](const std::string&) { o->ev_given = true; });
  AddChoiceOption(*cmd, "--exr-type", &o->exr_type, ExrTypeChoices(),
                  "EXR: channel type, 32-bit float (exact) or 16-bit half", "float");
  AddChoiceOption(*cmd, "--false-colour", &o->false_colour, QuantityChoices(),
                  "luminance: a PNG in false colour of the luminance seen (cd/m^2 = 683 lm/W * "
                  "Rec. 709 Y of the radiance), with its legend; illuminance maps are drawn by "
                  "`cellar report --plan-dir`");
  cmd->add_option("--scale", o->scale,
                  "MIN:MAX: the false-colour scale (default: the image's range, rounded out)");
  AddChoiceOption(*cmd, "--scale-mapping", &o->log_scale, MappingChoices(),
                  "How values map onto the false-colour scale", "log");
  cmd->add_option("--shadow-rays", o->render.shadow_rays_per_hit,
                  "Shadow rays per diffuse hit, to lights drawn by their estimated contribution "
                  "(0: one to every light the room sees)")
      ->capture_default_str()
      ->check(IntegerBetween(0, 1024));
  cmd->add_option("--final-gather", o->render.final_gather_rays,
                  "Final gathering: rays per diffuse hit, shaded by the photon maps where they "
                  "land (Jensen's two-pass method: no blotches); 0 reads the photon map at the hit")
      ->capture_default_str()
      ->check(IntegerBetween(0, kMaxFinalGatherRays));
  cmd->add_flag("--precomputed-irradiance,!--no-precomputed-irradiance",
                o->render.precomputed_irradiance,
                "--final-gather: a gather ray reads the irradiance precomputed at the nearest "
                "photon (default), or with --no-precomputed-irradiance a k-photon estimate of "
                "its own (slower; docs/accuracy.md compares them)");
  cmd->add_flag("--portals,!--no-portals", o->render.through_portals,
                "--no-portals: photon estimates see only their room's photons, not those its "
                "portals show of the rooms behind (the paper's seam at doorways)");
  cmd->add_flag("--no-direct", o->no_direct, "Leave out direct light (shadow rays)");
  cmd->add_flag("--no-indirect", o->no_indirect, "Leave out indirect light (photon maps)");
  cmd->add_flag("--preview", o->render.preview,
                "Render an unfinished trace, or rooms without photon maps (refused without it)");
  cmd->add_option("--out", o->out,
                  "Image to write: FILE.png (tone mapped, 8-bit sRGB) or FILE.exr (OpenEXR, the "
                  "linear radiance in W/m^2/sr, no exposure)");
  AddAccelOptions(*cmd, &o->accel);
  cmd->callback([o] { ExitWith(RunRenderCommand(*o)); });
}

int RunRenderCommand(const RenderCommandOptions& a) {
  if (a.no_direct && a.no_indirect) {
    return FailUsage("render",
                     "--no-direct --no-indirect: with neither light the image is black; leave "
                     "one out");
  }
  RenderOptions options = a.render;
  options.direct = !a.no_direct;
  options.indirect = !a.no_indirect;
  options.accel = a.accel.accel;
  options.cache_bytes = a.accel.cache_bytes();
  Status s;
  if (a.list_views) {
    std::unique_ptr<BuildingDb> db;
    s = BuildingDb::Open(a.db, BuildingOpenOptions{.read_only = true}, &db);
    if (!s.ok()) return Fail(s);
    s = ListBuildingViews(*db);
    return s.ok() ? kExitSuccess : Fail(s);
  }
  if (a.out.empty()) return FailUsage("render", "--out is required (or give --list-views)");
  ImageFormat format = ImageFormat::kPng;
  s = ImageFormatOf(a.out, &format);
  if (!s.ok()) return FailUsage("render", s.message());
  FalseColourScale scale;
  scale.log = a.log_scale.value_or(true);
  if (a.false_colour) {
    if (*a.false_colour == PhotometricQuantity::kIlluminance) {
      return FailUsage("render",
                       "--false-colour illuminance: the renderer sees luminance; illuminance "
                       "maps are drawn by `cellar report DB --plan-dir DIR`");
    }
    if (format != ImageFormat::kPng) {
      return FailUsage("render", "--false-colour draws a PNG: give --out FILE.png");
    }
    if (a.exposure > 0 || a.ev_given) {
      return FailUsage("render",
                       "--false-colour shows luminance on its scale; --exposure and --ev do not "
                       "apply (give --scale MIN:MAX)");
    }
    if (!a.scale.empty()) {
      s = ParseFalseColourScale(a.scale, &scale);
      if (!s.ok()) return FailUsage("render", s.message());
    }
  } else if (!a.scale.empty() || a.log_scale) {
    return FailUsage("render", "--scale and --scale-mapping go with --false-colour");
  }
  if (format == ImageFormat::kExr && (a.exposure > 0 || a.ev_given)) {
    return FailUsage("render",
                     "--exposure and --ev tone map a PNG; an EXR holds the linear radiance");
  }
  // The camera's room word, checked as a number here and resolved as a name once the database
  // is open.
  std::string camera_room;
  if (!a.camera.empty()) {
    std::vector<std::string> words = a.camera;
    camera_room = words[0];
    words[0] = "0";
    s = ParseCameraArgs(words, &options.camera);
    if (!s.ok()) return FailUsage("render", s.message());
  }
  Vec3f up{0, 0, 1};
  if (!a.up.empty()) {
    s = ParseUpVector(a.up, &up);
    if (!s.ok()) return FailUsage("render", s.message());
  }
  // Before the database is opened: an image that cannot be saved is not rendered.
  OutputFile out;
  s = OpenRenderOutput(a.out, &out);
  if (!s.ok()) return FailIn("render", s);
  std::unique_ptr<BuildingDb> db;
  s = BuildingDb::Open(a.db, BuildingOpenOptions(), &db);
  if (!s.ok()) return Fail(s);
  s = db->env().LockForJob("cellar render");
  if (!s.ok()) return Fail(s);
  const uint64_t encoding_bytes =
      format == ImageFormat::kExr ? ExrWriteMemoryBytes(options.width, options.height, a.exr_type)
                                  : PngWriteMemoryBytes(options.width, options.height);
  s = CheckRenderMemory(options, db->meta().largest_room_triangles, encoding_bytes);
  if (!s.ok()) return FailIn("render", s);
  const bool plan = !a.plan_room.empty() || a.plan_storey.has_value();
  if (a.plan_storey) {
    // The rooms' own plan cameras, set by RenderStoreyPlan.
  } else if (!a.plan_room.empty()) {
    uint32_t room = 0;
    s = ResolveRoom(*db, a.plan_room, "--plan", &room);
    if (!s.ok()) return Fail(s);
    Vec3d lo, hi;
    s = RoomWorldBounds(*db, room, &lo, &hi);
    if (!s.ok()) return Fail(s);
    options.camera = PlanCamera(room, lo, hi, options.width, options.height);
  } else if (!a.camera.empty()) {
    s = ResolveRoom(*db, camera_room, "--camera ROOM", &options.camera.room);
    if (!s.ok()) return Fail(s);
  } else {
    s = CameraFromNamedView(*db, a.view, &options.camera);
    if (!s.ok()) return FailIn("render", s);
  }
  if (!plan) {
    if (!a.up.empty()) options.camera.up = up;
    if (a.fov > 0) options.camera.vertical_fov_degrees = a.fov;
    if (a.ortho_height > 0) options.camera.ortho_height = a.ortho_height;
  } else if (!a.up.empty() || a.fov > 0 || a.ortho_height > 0) {
    return FailUsage("render", "--plan sets its own camera: leave out --up, --fov and --ortho");
  }
  if (options.camera.room >= db->meta().room_count) {
    return Fail(RoomNotFound(options.camera.room, db->meta().room_count));
  }
  Image image;
  RenderSummary sum;
  s = a.plan_storey ? RenderStoreyPlan(*db, *a.plan_storey, options, &image, &sum)
                    : RenderImage(*db, options, &image, &sum);
  if (!s.ok()) return Fail(s);
  std::string written;
  if (format == ImageFormat::kExr) {
    s = WriteExr(image, a.exr_type, &out);
    written = std::string("linear radiance, W/m^2/sr, RGB ") + ExrPixelTypeName(a.exr_type) +
              ", no exposure";
  } else if (a.false_colour) {
    const std::vector<float> luminance = LuminanceOf(image, /*black_is_no_data=*/true);
    if (a.scale.empty()) scale = AutoFalseColourScale(luminance, scale.log);
    Rgb8Image picture;
    DrawFalseColour(luminance, image.width, image.height, scale, *a.false_colour, &picture);
    s = WriteSrgb8Png(picture.rgb, picture.width, picture.height, &out);
    char buf[160];
    std::snprintf(buf, sizeof buf, "false-colour luminance, %s scale %.4g to %.4g cd/m^2",
                  scale.log ? "log" : "linear", scale.min, scale.max);
    written = buf;
  } else {
    const bool automatic = !a.ev_given && !(a.exposure > 0);
    const float exposure =
        a.ev_given ? std::exp2(a.ev) : (automatic ? AutoExposure(image) : a.exposure);
    s = WritePng(image, exposure, &out);
    // 0.18 after exposure is the tone curve's mid-grey: the luminance that maps to it.
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "exposure %.4g (EV %+.2f, %s): %.4g cd/m^2 shows as mid-grey (0.18)",
                  double(exposure), std::log2(double(exposure)),
                  automatic ? "auto: the lit pixels' log-average luminance to mid-grey"
                            : (a.ev_given ? "--ev" : "--exposure"),
                  double(kLuminousEfficacy) * 0.18 / double(exposure));
    written = buf;
  }
  if (s.ok()) s = out.Commit();
  if (!s.ok()) return Fail(s);
  ProcessMemory mem = ReadProcessMemory();
  std::printf(
      "rendered %dx%d, %d spp in %s: %s room visits (%s rooms, %s loads from disk), %s rooms "
      "seen by camera rays, %s lights sampled, %s camera rays, %s shadow rays, %s gather rays, "
      "%s through portals, %s neighbour-map queries; peak resident %s -> %s (%s)\n",
      image.width, image.height, options.spp, Duration(sum.seconds).c_str(),
      Thousands(sum.room_visits).c_str(), Thousands(sum.rooms_touched).c_str(),
      Thousands(sum.room_loads).c_str(), Thousands(sum.rooms_seen).c_str(),
      Thousands(sum.lights_sampled).c_str(), Thousands(sum.camera_rays).c_str(),
      Thousands(sum.shadow_rays).c_str(), Thousands(sum.gather_rays).c_str(),
      Thousands(sum.rays_through_portals).c_str(), Thousands(sum.neighbour_queries).c_str(),
      Bytes(mem.peak_rss_bytes).c_str(), a.out.c_str(), written.c_str());
  return kExitSuccess;
}

}  // namespace cellar
