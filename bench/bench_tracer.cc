// How close the tracer's in-room propagation comes to bare Embree ray casting.
//
// BM_RawEmbree/<room>: diffuse photon paths in the room with nothing stored: emission,
// rtcIntersect1, Russian roulette, cosine bounce. BM_TraceRoom/<room>: the tracer's own propagation
// of the same photons (tracer/propagate.h), with its storage: impacts encoded (RGBE, direction,
// normal), portal photons queued, and the impact blocks written to an LMDB write transaction that
// is committed; BM_TraceRoomMirrorTest/<room> the same with the per-hit mirror test forced on (what
// RoomContext::has_mirrors saves in a room without mirrors). All count photon impacts (diffuse
// hits) in items_per_second, on one thread. BM_RawEmbreeLanes/<room>: the same bare paths cast
// kRayLanes at a time through one rtcIntersect8 (RoomAccel::IntersectLanes), as the tracer casts
// them: what Embree's packet traversal alone gives. BM_RawEmbreeFastBuild/<room>: BM_RawEmbree
// through the BVH of Embree's fast builder (BvhBuild::kFastBuild). BM_BuildBvh/<room>/<build>: one
// build of the room's BVH by each builder (items_per_second: triangles per second). Together they
// give the tracer's choice of builder per visit (tracer/trace.cc, ChooseBvhBuild).
// BM_DecodeRoom/<room>: decoding the room's record, the other half of a visit's load.
//
// Rooms (the long-runs issue's): the lit room of one Tower floor closest to 60,000 triangles (a
// typical room of the paper's Tower) and the largest room of Octagon (about 452,000 triangles,
// the method's worst case); L-Shape's largest room as well. Each preset is
// generated once into /tmp/cellar-bench-<preset> (the Tower floor and Octagon take seconds).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "accel/room_accel.h"
#include "modeler/generate.h"
#include "schema/building_db.h"
#include "tracer/plan.h"
#include "tracer/propagate.h"
#include "tracer/random.h"
#include "tracer/sampling.h"

namespace cellar {
namespace {

constexpr uint32_t kPhotonsPerIteration = 8192;

struct BenchRoom {
  Room room;
  StoredRoom stored;                            // its record as read from the map
  std::unique_ptr<RoomAccel> accel;             // BvhBuild::kFastTraversal
  std::unique_ptr<RoomAccel> accel_fast_build;  // BvhBuild::kFastBuild
  std::string error;
};

RayDevice& Device() {
  static std::unique_ptr<RayDevice> device = [] {
    std::unique_ptr<RayDevice> d;
    if (!RayDevice::Create(&d).ok()) std::abort();
    return d;
  }();
  return *device;
}

// Loads (generating the preset on first use) the room of `preset` chosen by `pick`:
// "largest" or "typical" (closest to 60,000 triangles, among rooms with a light).
BenchRoom* LoadRoom(const std::string& preset, const std::string& pick) {
  // The device first: statics are destroyed in reverse order, and the cached rooms' scenes must
  // be released before their device (the other order crashed at exit).
  Device();
  static std::map<std::string, std::unique_ptr<BenchRoom>> cache;
  const std::string key = preset + "/" + pick;
  if (auto it = cache.find(key); it != cache.end()) return it->second.get();
  auto br = std::make_unique<BenchRoom>();
  BenchRoom* out = br.get();
  cache[key] = std::move(br);
  const std::string dir = "/tmp/cellar-bench-" + preset;
  std::unique_ptr<BuildingDb> db;
  if (!BuildingDb::Open(dir, BuildingOpenOptions{.read_only = true}, &db).ok()) {
    std::filesystem::remove_all(dir);
    Status s = BuildingDb::Create(dir, BuildingOpenOptions(), &db);
    GenerateOptions g;
    g.preset = preset;
    if (preset == "tower") g.floors = 1;  // one floor holds every kind of room
    if (s.ok()) s = Generate(g, db.get());
    db.reset();
    if (s.ok()) s = BuildingDb::Open(dir, BuildingOpenOptions{.read_only = true}, &db);
    if (!s.ok()) {
      out->error = s.ToString();
      return out;
    }
  }
  ReadTransaction rt;
  if (!db->env().BeginRead(&rt).ok()) {
    out->error = "cannot read " + dir;
    return out;
  }
  uint32_t best = 0;
  double best_score = -INFINITY;
  for (uint32_t r = 0; r < db->meta().room_count; ++r) {
    Room room;
    if (!ReadRoom(rt, db->tables(), r, &room).ok()) continue;
    if (room.lights.empty()) continue;
    const double tris = double(room.SurfaceTriangleCount());
    const double score = pick == "largest" ? tris : -std::abs(tris - 60000.0);
    if (score > best_score) {
      best_score = score;
      best = r;
    }
  }
  if (!ReadRoom(rt, db->tables(), best, &out->room).ok() ||
      !ReadStoredRoom(rt, db->tables(), best, &out->stored).ok() ||
      !EmbreeRoomAccel::Build(Device(), out->room, &out->accel).ok() ||
      !EmbreeRoomAccel::Build(Device(), out->room, &out->accel_fast_build, BvhBuild::kFastBuild)
           .ok()) {
    out->error = "cannot load room " + std::to_string(best) + " of " + dir;
  }
  return out;
}

// Bare Embree: the same kind of paths as the tracer, nothing recorded but a count.
uint64_t RawPaths(const Room& room, const RoomAccel& accel, uint64_t first_path) {
  uint64_t hits = 0;
  const Light& light = room.lights[0];
  const Vec3f ln = light.kind == LightKind::kRect ? Normalize(Cross(light.edge_u, light.edge_v))
                                                  : Vec3f{0, 0, -1};
  for (uint32_t i = 0; i < kPhotonsPerIteration; ++i) {
    PathRandom rng(1, first_path + i, PathRandom::kEmission);
    float u1 = rng.Uniform(), u2 = rng.Uniform(), u3 = rng.Uniform(), u4 = rng.Uniform();
    Vec3f o = light.kind == LightKind::kRect
                  ? light.position + light.edge_u * u1 + light.edge_v * u2 + ln * 1e-4f
                  : light.position;
    Vec3f d = CosineHemisphere(ln, u3, u4);
    for (uint32_t bounce = 0; bounce < 64; ++bounce) {
      std::optional<RayHit> h = accel.Intersect(o, d, 0.0f, INFINITY);
      if (!h) break;
      const uint16_t m = room.triangle_material[h->triangle];
      if (m == kPortalMaterial) break;
      ++hits;
      const Vec3f n = Dot(h->normal, d) < 0 ? h->normal : -h->normal;
      PathRandom pr(1, first_path + i, bounce);
      if (!(pr.Uniform() < MaxComponent(room.materials[m].albedo))) break;
      float v1 = pr.Uniform(), v2 = pr.Uniform();
      o = o + d * h->t + n * 1e-4f;
      d = CosineHemisphere(n, v1, v2);
    }
  }
  return hits;
}

// RawPaths' paths, kRayLanes in flight: a lane whose path ends takes the next photon.
uint64_t RawPathsLanes(const Room& room, const RoomAccel& accel, uint64_t first_path) {
  uint64_t hits = 0;
  const Light& light = room.lights[0];
  const Vec3f ln = light.kind == LightKind::kRect ? Normalize(Cross(light.edge_u, light.edge_v))
                                                  : Vec3f{0, 0, -1};
  struct Path {
    Vec3f o, d;
    uint64_t id;
    uint32_t bounce;
  };
  Path paths[kRayLanes];
  RayLanes rays;
  std::optional<RayHit> found[kRayLanes];
  uint32_t next = 0;
  int in_flight = 0;
  auto start = [&](int k) {
    if (next == kPhotonsPerIteration) {
      rays.valid[k] = 0;
      return;
    }
    Path& p = paths[k];
    p.id = first_path + next++;
    p.bounce = 0;
    PathRandom rng(1, p.id, PathRandom::kEmission);
    float u1 = rng.Uniform(), u2 = rng.Uniform(), u3 = rng.Uniform(), u4 = rng.Uniform();
    p.o = light.kind == LightKind::kRect
              ? light.position + light.edge_u * u1 + light.edge_v * u2 + ln * 1e-4f
              : light.position;
    p.d = CosineHemisphere(ln, u3, u4);
    rays.valid[k] = -1;
    ++in_flight;
  };
  for (int k = 0; k < kRayLanes; ++k) {
    rays.t_near[k] = 0;
    rays.t_far[k] = INFINITY;
    start(k);
  }
  while (in_flight > 0) {
    for (int k = 0; k < kRayLanes; ++k) {
      rays.org_x[k] = paths[k].o.x, rays.org_y[k] = paths[k].o.y, rays.org_z[k] = paths[k].o.z;
      rays.dir_x[k] = paths[k].d.x, rays.dir_y[k] = paths[k].d.y, rays.dir_z[k] = paths[k].d.z;
    }
    accel.IntersectLanes(rays, found);
    for (int k = 0; k < kRayLanes; ++k) {
      if (!rays.valid[k]) continue;
      Path& p = paths[k];
      const std::optional<RayHit>& h = found[k];
      bool goes_on = false;
      if (h && room.triangle_material[h->triangle] != kPortalMaterial) {
        const uint16_t m = room.triangle_material[h->triangle];
        ++hits;
        const Vec3f n = Dot(h->normal, p.d) < 0 ? h->normal : -h->normal;
        PathRandom pr(1, p.id, p.bounce);
        if (pr.Uniform() < MaxComponent(room.materials[m].albedo)) {
          float v1 = pr.Uniform(), v2 = pr.Uniform();
          p.o = p.o + p.d * h->t + n * 1e-4f;
          p.d = CosineHemisphere(n, v1, v2);
          goes_on = ++p.bounce < 64;
        }
      }
      if (!goes_on) {
        --in_flight;
        start(k);
      }
    }
  }
  return hits;
}

void BM_RawEmbree(benchmark::State& state, const std::string& preset, const std::string& pick,
                  BvhBuild build, bool lanes) {
  BenchRoom* br = LoadRoom(preset, pick);
  if (!br->error.empty()) {
    state.SkipWithError(br->error.c_str());
    return;
  }
  const RoomAccel& accel = build == BvhBuild::kFastBuild ? *br->accel_fast_build : *br->accel;
  uint64_t impacts = 0, path = 0;
  for (auto _ : state) {
    impacts += lanes ? RawPathsLanes(br->room, accel, path) : RawPaths(br->room, accel, path);
    path += kPhotonsPerIteration;
  }
  state.SetItemsProcessed(int64_t(impacts));
  state.counters["triangles"] = double(br->room.SurfaceTriangleCount());
}

void BM_BuildBvh(benchmark::State& state, const std::string& preset, const std::string& pick,
                 BvhBuild build) {
  BenchRoom* br = LoadRoom(preset, pick);
  if (!br->error.empty()) {
    state.SkipWithError(br->error.c_str());
    return;
  }
  for (auto _ : state) {
    std::unique_ptr<RoomAccel> accel;
    if (!EmbreeRoomAccel::Build(Device(), br->room, &accel, build).ok()) {
      state.SkipWithError("the BVH build failed");
      break;
    }
    benchmark::DoNotOptimize(accel.get());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(br->room.triangles.size()));
  state.counters["triangles"] = double(br->room.triangles.size());
}

// What every visit of a room that is not cached costs before its BVH build: checksum, LZ4 and
// validation of the record (DecodeStoredRoom; items_per_second: triangles per second).
void BM_DecodeRoom(benchmark::State& state, const std::string& preset, const std::string& pick) {
  BenchRoom* br = LoadRoom(preset, pick);
  if (!br->error.empty()) {
    state.SkipWithError(br->error.c_str());
    return;
  }
  for (auto _ : state) {
    Room room;
    if (!DecodeStoredRoom(br->stored, &room).ok()) {
      state.SkipWithError("the room does not decode");
      break;
    }
    benchmark::DoNotOptimize(room.triangles.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(br->room.triangles.size()));
  state.counters["triangles"] = double(br->room.triangles.size());
}

// `mirror_test`: true looks at every hit's material kind as if the room had mirrors (the tracer
// before the plan); false sets RoomContext::has_mirrors from the room, as the tracer does now.
void BM_TraceRoom(benchmark::State& state, const std::string& preset, const std::string& pick,
                  bool mirror_test) {
  BenchRoom* br = LoadRoom(preset, pick);
  if (!br->error.empty()) {
    state.SkipWithError(br->error.c_str());
    return;
  }
  char tmpl[] = "/tmp/cellar-bench-trace-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  std::unique_ptr<BuildingDb> db;
  BuildingOpenOptions o;
  o.sync = SyncMode::kNone;
  if (!BuildingDb::Create(dir + "/db", o, &db).ok()) {
    state.SkipWithError("cannot create a scratch database");
    return;
  }
  RoomContext ctx;
  ctx.room = &br->room;
  ctx.accel = br->accel.get();
  ctx.has_mirrors = mirror_test || RoomHasMirrors(br->room);
  ChunkResult result;
  uint64_t impacts = 0, seq = 0;
  uint32_t first = 0;
  for (auto _ : state) {
    result.Clear();
    EmitAndPropagate(ctx, 0, first, kPhotonsPerIteration, 1u << 30, &result);
    first += kPhotonsPerIteration;
    Status s = db->env().Update([&](WriteTransaction& txn) {
      return WriteImpactBlock(txn, db->tables(), 0, seq, result.impacts.data(),
                              result.impacts.size());
    });
    if (!s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      break;
    }
    ++seq;
    impacts += result.counters.impacts;
  }
  state.SetItemsProcessed(int64_t(impacts));
  state.counters["triangles"] = double(br->room.SurfaceTriangleCount());
  state.counters["has_mirrors"] = ctx.has_mirrors ? 1 : 0;
  db.reset();
  std::filesystem::remove_all(dir);
}

void RegisterRoom(const std::string& preset, const std::string& pick) {
  const std::string name = preset + "-" + pick;
  benchmark::RegisterBenchmark(("BM_RawEmbree/" + name).c_str(), BM_RawEmbree, preset, pick,
                               BvhBuild::kFastTraversal, false)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark(("BM_RawEmbreeLanes/" + name).c_str(), BM_RawEmbree, preset, pick,
                               BvhBuild::kFastTraversal, true)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark(("BM_TraceRoom/" + name).c_str(), BM_TraceRoom, preset, pick, false)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark(("BM_TraceRoomMirrorTest/" + name).c_str(), BM_TraceRoom, preset,
                               pick, true)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark(("BM_RawEmbreeFastBuild/" + name).c_str(), BM_RawEmbree, preset,
                               pick, BvhBuild::kFastBuild, false)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark(("BM_DecodeRoom/" + name).c_str(), BM_DecodeRoom, preset, pick)
      ->Unit(benchmark::kMillisecond);
  for (BvhBuild build : {BvhBuild::kFastTraversal, BvhBuild::kFastBuild}) {
    const char* which = build == BvhBuild::kFastBuild ? "/fast-build" : "/fast-traversal";
    benchmark::RegisterBenchmark(("BM_BuildBvh/" + name + which).c_str(), BM_BuildBvh, preset, pick,
                                 build)
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace
}  // namespace cellar

int main(int argc, char** argv) {
  // CELLAR_BENCH_ROOMS="lshape:largest,octagon:largest,tower:typical" selects the rooms.
  const char* env = std::getenv("CELLAR_BENCH_ROOMS");
  std::string rooms = env ? env : "tower:typical,octagon:largest,lshape:largest";
  size_t start = 0;
  while (start < rooms.size()) {
    size_t end = rooms.find(',', start);
    if (end == std::string::npos) end = rooms.size();
    std::string item = rooms.substr(start, end - start);
    size_t colon = item.find(':');
    if (colon != std::string::npos) {
      cellar::RegisterRoom(item.substr(0, colon), item.substr(colon + 1));
    }
    start = end + 1;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
