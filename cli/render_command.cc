#include "cli/render_command.h"

#include <cstdio>
#include <memory>

#include "cli/camera_args.h"
#include "cli/errors.h"
#include "cli/format.h"
#include "cli/render_checks.h"
#include "engine/output_file.h"
#include "engine/process_memory.h"
#include "render/png_image.h"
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
  cmd->add_option("--exposure", o->exposure, "Exposure multiplier (0: automatic)")
      ->capture_default_str()
      ->check(NumberAbove(0, /*inclusive=*/true));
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
  cmd->add_option("--out", o->out, "PNG file to write")->required();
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
  if (!a.camera.empty()) {
    Status s = ParseCameraArgs(a.camera, &options.camera);
    if (!s.ok()) return FailUsage("render", s.message());
  }
  // Before the database is opened: an image that cannot be saved is not rendered.
  OutputFile out;
  Status s = OpenRenderOutput(a.out, &out);
  if (!s.ok()) return FailIn("render", s);
  std::unique_ptr<BuildingDb> db;
  s = BuildingDb::Open(a.db, BuildingOpenOptions(), &db);
  if (!s.ok()) return Fail(s);
  s = db->env().LockForJob("cellar render");
  if (!s.ok()) return Fail(s);
  s = CheckRenderMemory(options, db->meta().largest_room_triangles);
  if (!s.ok()) return FailIn("render", s);
  if (a.camera.empty()) {
    s = CameraFromNamedView(*db, a.view, &options.camera);
    if (!s.ok()) return FailIn("render", s);
  }
  if (options.camera.room >= db->meta().room_count) {
    return Fail(RoomNotFound(options.camera.room, db->meta().room_count));
  }
  Image image;
  RenderSummary sum;
  s = RenderImage(*db, options, &image, &sum);
  if (!s.ok()) return Fail(s);
  s = WritePng(image, a.exposure, &out);
  if (s.ok()) s = out.Commit();
  if (!s.ok()) return Fail(s);
  ProcessMemory mem = ReadProcessMemory();
  std::printf(
      "rendered %dx%d, %d spp in %s: %s room visits (%s rooms, %s loads from disk), %s rooms "
      "seen by camera rays, %s lights sampled, %s camera rays, %s shadow rays, %s gather rays, "
      "%s through portals, %s neighbour-map queries; peak resident %s -> %s\n",
      image.width, image.height, options.spp, Duration(sum.seconds).c_str(),
      Thousands(sum.room_visits).c_str(), Thousands(sum.rooms_touched).c_str(),
      Thousands(sum.room_loads).c_str(), Thousands(sum.rooms_seen).c_str(),
      Thousands(sum.lights_sampled).c_str(), Thousands(sum.camera_rays).c_str(),
      Thousands(sum.shadow_rays).c_str(), Thousands(sum.gather_rays).c_str(),
      Thousands(sum.rays_through_portals).c_str(), Thousands(sum.neighbour_queries).c_str(),
      Bytes(mem.peak_rss_bytes).c_str(), a.out.c_str());
  return kExitSuccess;
}

}  // namespace cellar
