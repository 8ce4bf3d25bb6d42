// How close the renderer's shading of a room comes to bare Embree ray casting in that room.
//
// BM_RawEmbreeCamera/<preset>/<view>: the view's pinhole camera rays (width x height, one jittered
// sample per pixel), cast with rtcIntersect1 in the camera's room only, and at every diffuse hit
// the shadow rays the renderer would cast there (the same LightSampler draws, rtcOccluded1),
// nothing shaded or stored: the ray-tracing limit. BM_RawEmbreeCameraLanes: the same camera rays
// kRayLanes at a time through rtcIntersect8 (RoomAccel::IntersectLanes), what Embree's packets
// would give the primary rays. BM_RenderRoom/<preset>/<view>: RenderImage of the same view at the
// same size and one sample per pixel: the camera rays are queued room by room, shaded (shadow
// rays through LightSampler, photon-map estimates, caustics), rays through portals queued in
// `rays` and traced in their rooms. BM_RenderRoomFinalGather/<preset>/<view>: the same with
// final gathering (kFinalGatherRays gather rays per diffuse hit, shaded by the precomputed
// irradiance), the renderer's full shading. Every benchmark counts camera ray segments plus
// shadow ray segments (plus gather ray segments for the renderer) in items_per_second
// (RenderSummary's counts for the renderer); the ratio of the two
// rates is what the renderer's shading, queues and transactions cost per ray. The render's rays
// include those traced in rooms seen through portals, which the raw benchmark leaves out (its
// counters say how many).
//
// The preset is generated, traced (kPhotonsPerLight per light) and mapped once into
// /tmp/cellar-bench-render-<preset>, reused while it opens.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "accel/room_accel.h"
#include "accel/room_accel_loader.h"
#include "base/math.h"
#include "base/mix.h"
#include "modeler/generate.h"
#include "render/light_sampler.h"
#include "render/map_builder.h"
#include "render/renderer.h"
#include "render/room_lights.h"
#include "schema/building_db.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

constexpr int kWidth = 640, kHeight = 360;
constexpr uint32_t kPhotonsPerLight = 20000;
constexpr uint32_t kFinalGatherRays = 16;  // BM_RenderRoomFinalGather, as docs/results.md's corridor

struct Scene {
  std::unique_ptr<BuildingDb> db;
  std::string dir;
  View view;
  std::unique_ptr<RayDevice> device;
  Room room;
  std::unique_ptr<RoomAccel> accel;
  LightSampler lights;
  std::string error;
};

Scene* LoadScene(const std::string& preset, uint32_t floors, const std::string& view_name) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  const std::string key = preset + "/" + view_name;
  if (auto it = cache.find(key); it != cache.end()) return it->second.get();
  auto sc = std::make_unique<Scene>();
  Scene* out = sc.get();
  cache[key] = std::move(sc);
  out->dir = "/tmp/cellar-bench-render-" + preset + "-" + std::to_string(floors);
  Status s = BuildingDb::Open(out->dir, BuildingOpenOptions(), &out->db);
  if (!s.ok()) {
    std::filesystem::remove_all(out->dir);
    std::fprintf(stderr, "generating, tracing and mapping %s into %s\n", preset.c_str(),
                 out->dir.c_str());
    s = BuildingDb::Create(out->dir, BuildingOpenOptions(), &out->db);
    GenerateOptions g;
    g.preset = preset;
    g.floors = floors;
    if (s.ok()) s = Generate(g, out->db.get());
    out->db.reset();  // the meta Generate wrote is read at open
    if (s.ok()) s = BuildingDb::Open(out->dir, BuildingOpenOptions(), &out->db);
    TraceOptions t;
    t.photons_per_light = kPhotonsPerLight;
    TraceSummary ts;
    if (s.ok()) s = TraceBuilding(*out->db, t, &ts);
    MapBuildSummary ms;
    if (s.ok()) s = BuildPhotonMaps(*out->db, MapBuildOptions(), &ms);
  }
  CameraSpec cam;
  if (s.ok()) s = CameraFromView(*out->db, view_name, &cam);
  if (s.ok()) s = RayDevice::Create(&out->device);
  if (s.ok()) {
    ReadTransaction rt;
    s = out->db->env().BeginRead(&rt);
    if (s.ok()) s = ReadRoom(rt, out->db->tables(), cam.room, &out->room);
    if (s.ok()) {
      s = LoadRoomAccel(AccelKind::kEmbree, *out->device, rt, out->db->tables(), out->room,
                        &out->accel);
    }
    std::vector<RoomLight> lights;
    if (s.ok()) s = ReadRoomLights(rt, out->db->tables(), cam.room, out->room, &lights);
    std::vector<ShadingLight> placed;
    for (const RoomLight& l : lights) {
      placed.push_back(PlaceLight(l.light, (l.origin - out->room.origin).ToFloat()));
    }
    Vec3f lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (Vec3f v : out->room.vertices) lo = Min(lo, v), hi = Max(hi, v);
    out->lights.Reset(std::move(placed), lo, hi, RenderOptions().shadow_rays_per_hit);
  }
  out->view.room = cam.room;
  out->view.eye = cam.eye;
  out->view.target = cam.target;
  out->view.up = cam.up;
  out->view.vertical_fov_degrees = cam.vertical_fov_degrees;
  if (!s.ok()) out->error = s.ToString();
  return out;
}

// The camera ray of pixel (x, y), jittered by `bits`, in the room's frame.
struct Camera {
  Vec3f eye, forward, right, up;
  float tan_half, aspect;
  explicit Camera(const Scene& sc) {
    eye = (sc.view.eye - sc.room.origin).ToFloat();
    forward = Normalize((sc.view.target - sc.view.eye).ToFloat());
    right = Normalize(Cross(forward, sc.view.up));
    up = Cross(right, forward);
    tan_half = std::tan(sc.view.vertical_fov_degrees * kPiF / 360.0f);
    aspect = float(kWidth) / kHeight;
  }
  Vec3f Dir(int x, int y, uint64_t bits) const {
    const float jx = float(bits >> 40) * 0x1p-24f, jy = float((bits >> 16) & 0xFFFFFF) * 0x1p-24f;
    const float sx = (2 * (x + jx) / kWidth - 1) * tan_half * aspect;
    const float sy = (1 - 2 * (y + jy) / kHeight) * tan_half;
    return Normalize(forward + right * sx + up * sy);
  }
};

// Shadow rays of a diffuse hit, as the renderer draws them; returns the rays cast.
uint64_t Shadows(const Scene& sc, Vec3f x, Vec3f n, uint64_t key, uint64_t* lit) {
  uint64_t rays = 0;
  sc.lights.Sample(x, n, key, [&](Vec3f wi, float dist, Vec3f, const ShadingLight&) {
    ++rays;
    const float t_max = dist * (1.0f - 1e-4f) - 1e-4f;
    if (t_max > kSurfaceEpsilon && !sc.accel->Occluded(x, wi, kSurfaceEpsilon, t_max)) ++*lit;
  });
  return rays;
}

void Shade(const Scene& sc, Vec3f d, const std::optional<RayHit>& h, const Camera& cam,
           uint64_t key, uint64_t* shadow, uint64_t* lit, uint64_t* portal) {
  if (!h) return;
  if (sc.room.triangle_material[h->triangle] == kPortalMaterial) {
    ++*portal;
    return;
  }
  const Vec3f n = Dot(h->normal, d) < 0 ? h->normal : -h->normal;
  *shadow += Shadows(sc, cam.eye + d * h->t, n, key, lit);
}

void BM_RawEmbreeCamera(benchmark::State& state, const std::string& preset, uint32_t floors,
                        const std::string& view) {
  Scene* sc = LoadScene(preset, floors, view);
  if (!sc->error.empty()) return state.SkipWithError(sc->error.c_str());
  const Camera cam(*sc);
  uint64_t camera = 0, shadow = 0, lit = 0, portal = 0, frame = 0;
  for (auto _ : state) {
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const uint64_t key = SplitMix64Finalize((frame << 32) ^ uint64_t(y * kWidth + x));
        const Vec3f d = cam.Dir(x, y, key);
        ++camera;
        Shade(*sc, d, sc->accel->Intersect(cam.eye, d, 0.0f, INFINITY), cam, key, &shadow, &lit,
              &portal);
      }
    }
    ++frame;
  }
  benchmark::DoNotOptimize(lit);
  state.SetItemsProcessed(int64_t(camera + shadow));
  state.counters["camera_rays"] = double(camera) / double(frame);
  state.counters["shadow_rays"] = double(shadow) / double(frame);
  state.counters["to_portals"] = double(portal) / double(frame);
  state.counters["lights"] = double(sc->lights.lights().size());
}

void BM_RawEmbreeCameraLanes(benchmark::State& state, const std::string& preset, uint32_t floors,
                             const std::string& view) {
  Scene* sc = LoadScene(preset, floors, view);
  if (!sc->error.empty()) return state.SkipWithError(sc->error.c_str());
  const Camera cam(*sc);
  uint64_t camera = 0, shadow = 0, lit = 0, portal = 0, frame = 0;
  RayLanes lanes;
  std::optional<RayHit> hits[kRayLanes];
  uint64_t keys[kRayLanes];
  for (auto _ : state) {
    for (int p0 = 0; p0 < kWidth * kHeight; p0 += kRayLanes) {
      for (int l = 0; l < kRayLanes; ++l) {
        const int p = p0 + l;
        lanes.valid[l] = p < kWidth * kHeight ? -1 : 0;
        if (!lanes.valid[l]) continue;
        keys[l] = SplitMix64Finalize((frame << 32) ^ uint64_t(p));
        const Vec3f d = cam.Dir(p % kWidth, p / kWidth, keys[l]);
        lanes.org_x[l] = cam.eye.x, lanes.org_y[l] = cam.eye.y, lanes.org_z[l] = cam.eye.z;
        lanes.dir_x[l] = d.x, lanes.dir_y[l] = d.y, lanes.dir_z[l] = d.z;
        lanes.t_near[l] = 0, lanes.t_far[l] = INFINITY;
      }
      sc->accel->IntersectLanes(lanes, hits);
      for (int l = 0; l < kRayLanes; ++l) {
        if (!lanes.valid[l]) continue;
        ++camera;
        Shade(*sc, {lanes.dir_x[l], lanes.dir_y[l], lanes.dir_z[l]}, hits[l], cam, keys[l], &shadow, &lit,
              &portal);
      }
    }
    ++frame;
  }
  benchmark::DoNotOptimize(lit);
  state.SetItemsProcessed(int64_t(camera + shadow));
  state.counters["camera_rays"] = double(camera) / double(frame);
  state.counters["shadow_rays"] = double(shadow) / double(frame);
}

void BM_RenderRoom(benchmark::State& state, const std::string& preset, uint32_t floors,
                   const std::string& view, uint32_t shadow_rays_per_hit, bool indirect,
                   uint32_t final_gather_rays) {
  Scene* sc = LoadScene(preset, floors, view);
  if (!sc->error.empty()) return state.SkipWithError(sc->error.c_str());
  RenderOptions o;
  o.width = kWidth;
  o.height = kHeight;
  o.spp = 1;
  o.shadow_rays_per_hit = shadow_rays_per_hit;
  o.indirect = indirect;
  o.final_gather_rays = final_gather_rays;
  o.threads = 1;  // one thread, as the raw benchmarks
  Status s = CameraFromView(*sc->db, view, &o.camera);
  if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
  uint64_t rays = 0, camera = 0, shadow = 0, gather = 0, rooms = 0, frames = 0;
  for (auto _ : state) {
    Image image;
    RenderSummary sum;
    o.seed = frames + 1;
    s = RenderImage(*sc->db, o, &image, &sum);
    if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
    rays += sum.camera_rays + sum.shadow_rays + sum.gather_rays;
    camera += sum.camera_rays;
    shadow += sum.shadow_rays;
    gather += sum.gather_rays;
    rooms += sum.rooms_touched;
    ++frames;
  }
  state.SetItemsProcessed(int64_t(rays));
  state.counters["camera_rays"] = double(camera) / double(frames);
  state.counters["shadow_rays"] = double(shadow) / double(frames);
  state.counters["gather_rays"] = double(gather) / double(frames);
  state.counters["rooms"] = double(rooms) / double(frames);
}

// The presets' default views: lshape's, and the tower's (an office seen from its back, through
// its door and corridor B into the office opposite), on one floor.
struct Case {
  const char* preset;
  uint32_t floors;
  const char* view;
};
const Case kCases[] = {{"lshape", 2, "default"}, {"tower", 1, "default"}};

int Register() {
  for (const Case& c : kCases) {
    const std::string name = std::string(c.preset) + "/" + c.view;
    const std::string preset = c.preset, view = c.view;
    const uint32_t floors = c.floors;
    benchmark::RegisterBenchmark(("BM_RawEmbreeCamera/" + name).c_str(),
                                 [=](benchmark::State& st) {
                                   BM_RawEmbreeCamera(st, preset, floors, view);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_RawEmbreeCameraLanes/" + name).c_str(),
                                 [=](benchmark::State& st) {
                                   BM_RawEmbreeCameraLanes(st, preset, floors, view);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    const uint32_t rays = RenderOptions().shadow_rays_per_hit;
    const struct {
      const char* name;
      uint32_t shadow_rays;
      bool indirect;
      uint32_t final_gather_rays;
    } renders[] = {{"BM_RenderRoom/", rays, true, 0},
                   {"BM_RenderRoomFinalGather/", rays, true, kFinalGatherRays},
                   {"BM_RenderRoomEveryLight/", 0, true, 0},
                   {"BM_RenderRoomDirectOnly/", rays, false, 0}};
    for (const auto& r : renders) {
      const uint32_t shadow_rays = r.shadow_rays, gather_rays = r.final_gather_rays;
      const bool indirect = r.indirect;
      benchmark::RegisterBenchmark((r.name + name).c_str(),
                                   [=](benchmark::State& st) {
                                     BM_RenderRoom(st, preset, floors, view, shadow_rays, indirect,
                                                   gather_rays);
                                   })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  return 0;
}
const int kRegistered = Register();

}  // namespace
}  // namespace cellar

BENCHMARK_MAIN();
