// Benchmarks of the photon map: kd-tree build, k-nearest queries, and the whole `cellar maps`
// job on a synthetic building database.
//
//   build/bench/bench_kdtree --benchmark_filter=BuildKdTree
#include <benchmark/benchmark.h>
#include <stdlib.h>

#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <system_error>
#include <vector>

#include "render/map_builder.h"
#include "render/photon_map.h"
#include "schema/building_db.h"
#include "schema/keys.h"

namespace cellar {
namespace {

// Impacts as a tracer leaves them in an 8 x 6 x 3 m room: most on the floor and walls, some on
// the ceiling and a table top, so many photons share one coordinate exactly.
std::vector<PhotonImpact> MakeRoomImpacts(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<PhotonImpact> out(n);
  for (PhotonImpact& p : out) {
    Vec3f pos, normal;
    const float s = u(rng), a = u(rng), b = u(rng);
    if (s < 0.4f) {
      pos = {8 * a, 6 * b, 0}, normal = {0, 0, 1};
    } else if (s < 0.5f) {
      pos = {8 * a, 6 * b, 3}, normal = {0, 0, -1};
    } else if (s < 0.6f) {
      pos = {2 + 2 * a, 2 + b, 0.75f}, normal = {0, 0, 1};
    } else if (s < 0.7f) {
      pos = {0, 6 * a, 3 * b}, normal = {1, 0, 0};
    } else if (s < 0.8f) {
      pos = {8, 6 * a, 3 * b}, normal = {-1, 0, 0};
    } else if (s < 0.9f) {
      pos = {8 * a, 0, 3 * b}, normal = {0, 1, 0};
    } else {
      pos = {8 * a, 6, 3 * b}, normal = {0, -1, 0};
    }
    p.position[0] = pos.x;
    p.position[1] = pos.y;
    p.position[2] = pos.z;
    EncodeRgbe({u(rng), u(rng), u(rng)}, p.power);
    p.theta = uint8_t(rng());
    p.phi = uint8_t(rng());
    p.kd_axis = 0;
    p.bounce = uint8_t(rng() % 5);
    EncodeOctahedral(normal, p.normal);
  }
  return out;
}

void BM_BuildKdTree(benchmark::State& state) {
  const size_t n = size_t(state.range(0));
  const std::vector<PhotonImpact> photons = MakeRoomImpacts(n, 1);
  std::vector<PhotonNode> tree(n);
  PhotonMapHeader header;
  HugePageBuffer scratch;  // reused, as the map builder does: no page faults in the loop
  for (auto _ : state) {
    BuildLeftBalancedKdTree(photons.data(), n, tree.data(), &header, KdTreeBuild::kSerial,
                            state.range(1) ? &scratch : nullptr);
    benchmark::DoNotOptimize(tree.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(n));
}
// range(0): photons; range(1): 1 = a scratch kept between builds, 0 = fresh memory every build.
BENCHMARK(BM_BuildKdTree)
    ->ArgsProduct({benchmark::CreateRange(1 << 10, 1 << 20, 4), {0, 1}})
    ->Unit(benchmark::kMillisecond);

void BM_BuildKdTreeParallel(benchmark::State& state) {
  const size_t n = size_t(state.range(0));
  const std::vector<PhotonImpact> photons = MakeRoomImpacts(n, 1);
  std::vector<PhotonNode> tree(n);
  PhotonMapHeader header;
  HugePageBuffer scratch;
  for (auto _ : state) {
    BuildLeftBalancedKdTree(photons.data(), n, tree.data(), &header, KdTreeBuild::kParallel,
                            &scratch);
    benchmark::DoNotOptimize(tree.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(n));
}
BENCHMARK(BM_BuildKdTreeParallel)->Arg(1 << 20)->Unit(benchmark::kMillisecond)->UseRealTime();

// The in-place build of `cellar maps`'s big rooms: the photons encoded into the nodes (as the map
// builder decodes them from their blocks into the reserved record), then the tree selected on
// them; the same tree as BM_BuildKdTree's. range(0): photons; range(1): 1 = both cores.
void BM_BuildKdTreeInPlace(benchmark::State& state) {
  const size_t n = size_t(state.range(0));
  const std::vector<PhotonImpact> photons = MakeRoomImpacts(n, 1);
  PhotonBounds bounds;
  for (const PhotonImpact& p : photons) bounds.Add(p);
  const PhotonFrame frame = bounds.Frame();
  std::vector<PhotonNode> nodes(n);
  for (auto _ : state) {
    const NodeEncoder encoder(frame);
    for (size_t i = 0; i < n; ++i) {
      nodes[i] = encoder.Encode(photons[i]);
      nodes[i].set_kd_axis(0);
    }
    BuildLeftBalancedKdTreeInPlace(nodes.data(), n, frame,
                                   state.range(1) ? KdTreeBuild::kParallel : KdTreeBuild::kSerial);
    benchmark::DoNotOptimize(nodes.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(n));
}
BENCHMARK(BM_BuildKdTreeInPlace)
    ->ArgsProduct({{1 << 20}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// k-nearest queries at photon positions of a 1M-photon room (the renderer's case: a camera ray
// hits a surface that holds photons), default radius and normal filter; range(0) = k.
void BM_FindNearest(benchmark::State& state) {
  const std::vector<PhotonImpact> photons = MakeRoomImpacts(1 << 20, 2);
  std::vector<PhotonNode> tree;
  PhotonMapHeader header;
  BuildLeftBalancedKdTree(photons, &tree, &header);
  const PhotonMap map(tree.data(), tree.size(), header.frame);
  std::mt19937_64 rng(3);
  std::vector<PhotonQuery> queries(4096);
  for (PhotonQuery& q : queries) {
    const size_t at = rng() % tree.size();
    q.position = map.Position(at);
    q.normal = DecodeNodeNormal(tree[at]);
    q.k = uint32_t(state.range(0));
    q.max_radius = 0.25f;
  }
  std::vector<FoundPhoton> found(size_t(state.range(0)));
  size_t i = 0, total_found = 0;
  for (auto _ : state) {
    float r2;
    total_found += map.FindNearest(queries[i], found.data(), &r2);
    benchmark::DoNotOptimize(r2);
    i = (i + 1) % queries.size();
  }
  state.SetItemsProcessed(int64_t(state.iterations()));
  state.counters["found"] = double(total_found) / double(state.iterations());
}
BENCHMARK(BM_FindNearest)->Arg(64)->Arg(200);

// The whole `cellar maps` job on a database shaped like the paper's L-Shape: 4.6 M impacts in
// 27 rooms of uneven sizes, written in blocks of 16 K impacts. range(0): 1 = SyncMode::kFull.
void BM_BuildPhotonMaps(benchmark::State& state) {
  constexpr uint32_t kRooms = 27;
  constexpr uint64_t kImpacts = 4600000;
  constexpr size_t kBlock = 16384;
  char dir[] = "/tmp/cellar-bench-XXXXXX";
  if (::mkdtemp(dir) == nullptr) {
    state.SkipWithError("mkdtemp failed");
    return;
  }
  BuildingOpenOptions open;
  open.sync = state.range(0) ? SyncMode::kFull : SyncMode::kNone;
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Create(dir, open, &db);
  std::mt19937_64 rng(4);
  std::vector<double> weight(kRooms);
  double weight_sum = 0;
  for (double& w : weight) weight_sum += (w = 0.2 + double(rng() % 1000) / 1000.0);
  // The maps consume the impact blocks: every iteration starts from the blocks, written again
  // (and the maps deleted) outside the timing. A finished trace's config, with nothing left.
  auto write_impacts = [&]() -> Status {
    uint64_t written = 0;
    for (uint32_t room = 0; room < kRooms; ++room) {
      const uint64_t n = room + 1 == kRooms
                             ? kImpacts - written
                             : uint64_t(double(kImpacts) * weight[room] / weight_sum);
      written += n;
      const std::vector<PhotonImpact> impacts = MakeRoomImpacts(n, room);
      CELLAR_RETURN_IF_ERROR(db->env().Update([&](WriteTransaction& txn) -> Status {
        if (room == 0) {
          BuildingMeta meta;
          meta.room_count = kRooms;
          CELLAR_RETURN_IF_ERROR(WriteBuildingMeta(txn, db->tables(), meta));
          CELLAR_RETURN_IF_ERROR(WriteTraceConfig(txn, db->tables(), TraceConfig()));
        }
        for (const std::string& key : {RoomKey(room), CausticMapKey(room)}) {
          Status d = txn.Delete(db->tables().maps, key);
          if (!d.ok() && !d.IsNotFound()) return d;
        }
        for (uint64_t first = 0, seq = 0; first < n; first += kBlock, ++seq) {
          CELLAR_RETURN_IF_ERROR(WriteImpactBlock(txn, db->tables(), room, seq,
                                                  impacts.data() + first,
                                                  size_t(std::min<uint64_t>(kBlock, n - first))));
        }
        return Status::OK();
      }));
    }
    return Status::OK();
  };
  MapBuildOptions options;
  MapBuildSummary summary;
  for (auto _ : state) {
    if (!s.ok()) break;
    state.PauseTiming();
    s = write_impacts();
    state.ResumeTiming();
    if (s.ok()) s = BuildPhotonMaps(*db, options, &summary);
  }
  if (!s.ok()) state.SkipWithError(s.ToString().c_str());
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kImpacts));
  state.counters["rooms"] = double(summary.rooms_built);
  state.counters["MB_written"] = double(summary.bytes_written) / 1e6;
  db.reset();
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}
BENCHMARK(BM_BuildPhotonMaps)
    ->Arg(0)
    ->Arg(1)
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace cellar

BENCHMARK_MAIN();
