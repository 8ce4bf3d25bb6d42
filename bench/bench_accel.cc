// The paper's stored uniform grid against Embree's BVH built at load, per room size.
//
// For rooms of L-Shape of several sizes (the smallest, about a quarter, about half, and the
// largest room by triangle count; /tmp/cellar-bench-lshape is generated on first use, with its
// grids):
//   BM_LoadGrid/<room>    reading the grid record (LZ4 decode, checks) and making the accel:
//                         what `--accel grid` pays at every room load. bytes_on_disk: the record.
//   BM_BuildEmbree/<room> building the Embree BVH: what `--accel embree` pays at every room load.
//                         memory_bytes: what Embree holds.
//   BM_Rays/<accel>/<room> nearest-hit queries of random rays from inside the room
//                         (items_per_second: rays per second, one thread).
//   BM_BuildGrid/<room>   building the grid (done once by generate / reindex).
//   BM_GridDensity/<k>/<room> the grid's density k (cells per axis = k * N^(1/3) for a cube)
//                         against rays per second, cells, triangle references and bytes on disk:
//                         the trade-off behind kGridDensity.
// Every timing is one thread; run with --benchmark_format=json for the tables.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "accel/room_accel_loader.h"
#include "accel/uniform_grid.h"
#include "modeler/generate.h"
#include "schema/building_db.h"
#include "schema/keys.h"
#include "schema/record_format.h"

namespace cellar {
namespace {

constexpr int kRaysPerIteration = 4096;

RayDevice& Device() {
  static std::unique_ptr<RayDevice> device = [] {
    std::unique_ptr<RayDevice> d;
    if (!RayDevice::Create(&d).ok()) std::abort();
    return d;
  }();
  return *device;
}

struct Building {
  std::unique_ptr<BuildingDb> db;
  std::string error;
};

Building& LShape() {
  static Building b = [] {
    Building out;
    const std::string dir = "/tmp/cellar-bench-accel-lshape";
    Status s = BuildingDb::Open(dir, BuildingOpenOptions{.read_only = true}, &out.db);
    if (s.ok()) {
      ReadTransaction rt;
      uint64_t grids = 0;
      if (out.db->env().BeginRead(&rt).ok() && rt.Count(out.db->tables().grids, &grids).ok() &&
          grids == out.db->meta().room_count) {
        return out;
      }
    }
    out.db.reset();
    std::filesystem::remove_all(dir);
    s = BuildingDb::Create(dir, BuildingOpenOptions(), &out.db);
    GenerateOptions g;
    g.preset = "lshape";
    if (s.ok()) s = Generate(g, out.db.get());
    out.db.reset();
    if (s.ok()) s = BuildingDb::Open(dir, BuildingOpenOptions(), &out.db);
    if (s.ok()) s = BuildGrids(*out.db, nullptr);
    out.db.reset();
    if (s.ok()) s = BuildingDb::Open(dir, BuildingOpenOptions{.read_only = true}, &out.db);
    if (!s.ok()) out.error = s.ToString();
    return out;
  }();
  return b;
}

// Rooms by size: "smallest", "quarter", "half", "largest" (by triangle count).
Status PickRoom(const std::string& which, Room* room) {
  Building& b = LShape();
  if (!b.error.empty()) return Status::IOError(b.error);
  static std::vector<std::pair<size_t, uint32_t>> sizes;  // (triangles, room), ascending
  ReadTransaction rt;
  CELLAR_RETURN_IF_ERROR(b.db->env().BeginRead(&rt));
  if (sizes.empty()) {
    for (uint32_t r = 0; r < b.db->meta().room_count; ++r) {
      CELLAR_RETURN_IF_ERROR(ReadRoom(rt, b.db->tables(), r, room));
      sizes.emplace_back(room->triangles.size(), r);
    }
    std::sort(sizes.begin(), sizes.end());
  }
  const size_t largest = sizes.back().first;
  size_t target = which == "smallest"  ? 0
                  : which == "quarter" ? largest / 4
                  : which == "half"    ? largest / 2
                                       : largest;
  uint32_t best = sizes[0].second;
  size_t best_diff = SIZE_MAX;
  for (auto [n, r] : sizes) {
    const size_t diff = n > target ? n - target : target - n;
    if (diff < best_diff) {
      best_diff = diff;
      best = r;
    }
  }
  return ReadRoom(rt, b.db->tables(), best, room);
}

// kRaysPerIteration rays (origin, unit direction), photon-like: from random points inside the
// room's bounds (at least 2% of each extent from their faces) in random directions. The same
// rays for the same room at every call (a fixed seed), so every accel is timed on the same work.
std::vector<std::pair<Vec3f, Vec3f>> RandomRaysInside(const Room& room) {
  Bounds3f b;
  for (const Vec3f& v : room.vertices) b.Extend(v);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.02f, 0.98f);
  std::normal_distribution<float> n(0, 1);
  std::vector<std::pair<Vec3f, Vec3f>> rays(kRaysPerIteration);
  for (auto& [o, d] : rays) {
    o = {b.lo.x + u(rng) * (b.hi.x - b.lo.x), b.lo.y + u(rng) * (b.hi.y - b.lo.y),
         b.lo.z + u(rng) * (b.hi.z - b.lo.z)};
    d = Normalize(Vec3f{n(rng), n(rng), n(rng)});
  }
  return rays;
}

void BM_LoadGrid(benchmark::State& state, std::string which) {
  Room room;
  Status s = PickRoom(which, &room);
  if (!s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  Building& b = LShape();
  uint64_t record_bytes = 0;
  for (auto _ : state) {
    ReadTransaction rt;
    s = b.db->env().BeginRead(&rt);
    std::unique_ptr<RoomAccel> accel;
    if (s.ok()) s = LoadRoomAccel(AccelKind::kGrid, Device(), rt, b.db->tables(), room, &accel);
    if (!s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      return;
    }
    if (record_bytes == 0) {
      MappedBytes v;
      if (rt.Get(b.db->tables().grids, RoomKey(room.id), &v).ok()) record_bytes = v.size();
      state.counters["memory_bytes"] = double(accel->MemoryBytes());
    }
    benchmark::DoNotOptimize(accel.get());
  }
  state.counters["triangles"] = double(room.triangles.size());
  state.counters["bytes_on_disk"] = double(record_bytes);
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(record_bytes));
}

void BM_BuildEmbree(benchmark::State& state, std::string which) {
  Room room;
  Status s = PickRoom(which, &room);
  if (!s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  size_t bytes = 0;
  for (auto _ : state) {
    std::unique_ptr<RoomAccel> accel;
    s = EmbreeRoomAccel::Build(Device(), room, &accel);
    if (!s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      return;
    }
    bytes = accel->MemoryBytes();
    benchmark::DoNotOptimize(accel.get());
  }
  state.counters["triangles"] = double(room.triangles.size());
  state.counters["memory_bytes"] = double(bytes);
  state.counters["bytes_on_disk"] = 0;  // nothing stored: rebuilt at every load
}

void BM_BuildGrid(benchmark::State& state, std::string which) {
  Room room;
  Status s = PickRoom(which, &room);
  if (!s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  RoomGrid grid;
  for (auto _ : state) {
    BuildRoomGrid(room, &grid);
    benchmark::DoNotOptimize(grid.cell_offsets().data());
  }
  state.counters["triangles"] = double(room.triangles.size());
  state.counters["cells"] = double(grid.cell_offsets().size() - 1);
  state.counters["references"] = double(grid.reference_count());
}

void BM_Rays(benchmark::State& state, AccelKind kind, std::string which) {
  Room room;
  Status s = PickRoom(which, &room);
  if (!s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  std::unique_ptr<RoomAccel> accel;
  {
    ReadTransaction rt;
    s = LShape().db->env().BeginRead(&rt);
    if (s.ok()) s = LoadRoomAccel(kind, Device(), rt, LShape().db->tables(), room, &accel);
  }
  if (!s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  const std::vector<std::pair<Vec3f, Vec3f>> rays = RandomRaysInside(room);
  uint64_t hits = 0;
  for (auto _ : state) {
    for (const auto& [o, d] : rays) hits += accel->Intersect(o, d, 0.0f, INFINITY).has_value();
  }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(int64_t(state.iterations()) * kRaysPerIteration);
  state.counters["triangles"] = double(room.triangles.size());
}

void BM_GridDensity(benchmark::State& state, double density, std::string which) {
  Room room;
  Status s = PickRoom(which, &room);
  if (!s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  RoomGrid grid;
  BuildRoomGrid(room, &grid, density);
  std::string payload, framed;
  EncodeRoomGrid(grid, &payload);
  EncodeRecord(uint16_t(kGridFormat.type), kGridFormat.version, kGridFormat.codec, payload,
               &framed);
  const double cells = double(grid.cell_offsets().size() - 1);
  const double references = double(grid.reference_count());
  std::unique_ptr<UniformGridAccel> accel = UniformGridAccel::Create(room, std::move(grid));
  const std::vector<std::pair<Vec3f, Vec3f>> rays = RandomRaysInside(room);
  uint64_t hits = 0;
  for (auto _ : state) {
    for (const auto& [o, d] : rays) hits += accel->Intersect(o, d, 0.0f, INFINITY).has_value();
  }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(int64_t(state.iterations()) * kRaysPerIteration);
  state.counters["triangles"] = double(room.triangles.size());
  state.counters["cells"] = cells;
  state.counters["references"] = references;
  state.counters["bytes_on_disk"] = double(framed.size());
  state.counters["memory_bytes"] = double(accel->MemoryBytes());
}

}  // namespace
}  // namespace cellar

int main(int argc, char** argv) {
  using namespace cellar;
  for (const char* which : {"smallest", "quarter", "half", "largest"}) {
    const std::string w = which;
    benchmark::RegisterBenchmark(("BM_LoadGrid/" + w).c_str(), BM_LoadGrid, w)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_BuildEmbree/" + w).c_str(), BM_BuildEmbree, w)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_BuildGrid/" + w).c_str(), BM_BuildGrid, w)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_Rays/embree/" + w).c_str(), BM_Rays, AccelKind::kEmbree, w)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_Rays/grid/" + w).c_str(), BM_Rays, AccelKind::kGrid, w)
        ->Unit(benchmark::kMillisecond);
  }
  for (const char* which : {"half", "largest"}) {
    for (double k : {0.5, 0.75, 1.0, 1.5, 2.0, 3.0}) {
      char name[64];
      std::snprintf(name, sizeof name, "BM_GridDensity/%.2f/%s", k, which);
      benchmark::RegisterBenchmark(name, BM_GridDensity, k, std::string(which))
          ->Unit(benchmark::kMillisecond);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
