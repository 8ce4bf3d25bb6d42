// Pending-photon block size (the paper's MAX_TMP_PHOTONS, `cellar trace --block-photons`) and
// write-combining rows (`--portal-rows`).
//
// BM_PendingBlockWriteRead/<photons per block>: 2^20 pending photons (64 MiB) written as blocks
//   of that many photons into a real LMDB environment (one committed transaction, sync none), read
//   back in place (DecodeBlock, every photon touched) in a read transaction, then deleted in a
//   committed transaction, as the tracer consumes them. items = photons, bytes = 64 per photon;
//   counters records (blocks per iteration) and db_file_bytes. The photons' values do not matter
//   here (pending blocks are raw); they are a deterministic pattern.
// BM_TraceBlockPhotons/<photons per block>, BM_TracePortalRows/<rows>: a whole trace of a copy
//   of the generated building (CELLAR_BENCH_STORAGE_PRESET, lshape by default) with
//   CELLAR_BENCH_STORAGE_TRACE_PHOTONS photons per light (default 10,000), every core, sync none;
//   the copy is made outside the timed region. Real time (the trace runs on every core).
//   items = photon paths emitted; counters room_visits, impacts, portal_crossings, db_file_bytes.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bench/storage/storage_fixture.h"
#include "schema/building_db.h"
#include "schema/block_scan.h"
#include "schema/keys.h"
#include "schema/record_format.h"
#include "tracer/trace.h"

namespace cellar::bench {
namespace {

constexpr size_t kPendingPhotons = size_t(1) << 20;

void BM_PendingBlockWriteRead(benchmark::State& state) {
  const size_t per_block = size_t(state.range(0));
  std::vector<PendingPhoton> photons(kPendingPhotons);
  for (size_t i = 0; i < photons.size(); ++i) {
    PendingPhoton& p = photons[i];
    std::memset(&p, 0, sizeof p);
    p.position[0] = double(i % 1000) * 0.01;
    p.position[1] = double(i % 777) * 0.01;
    p.position[2] = 1.0;
    p.direction[0] = 1.0f;
    p.power[0] = p.power[1] = p.power[2] = 1e-4f;
    p.path_id = MakePathId(uint32_t(i % 24), uint32_t(i));
    p.bounce = uint16_t(i % 7);
    p.from_room = 1;
  }
  const std::string dir = ScratchDir("pending-write-read");
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Create(dir, BuildingOpenOptions{.sync = SyncMode::kNone}, &db);
  if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
  const BuildingTables& t = db->tables();
  const size_t blocks = (kPendingPhotons + per_block - 1) / per_block;
  for (auto _ : state) {
    s = db->env().Update([&](WriteTransaction& txn) -> Status {
      for (size_t b = 0; b < blocks; ++b) {
        const size_t first = b * per_block;
        const size_t n = std::min(per_block, kPendingPhotons - first);
        CELLAR_RETURN_IF_ERROR(WritePendingBlock(txn, t, 0, b, photons.data() + first, n));
      }
      return Status::OK();
    });
    if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
    double sum = 0;
    {
      ReadTransaction rt;
      s = db->env().BeginRead(&rt);
      std::vector<PendingPhoton> fallback;
      if (s.ok()) {
        s = ForEachRoomBlock(rt, t.pending, 0, [&](uint64_t, ByteView value, const std::string& w) {
          MappedArray<PendingPhoton> view;
          CELLAR_RETURN_IF_ERROR(DecodeBlock(value, kPendingBlockFormat, w, &fallback, &view));
          for (const PendingPhoton& p : view) sum += p.position[0] + p.power[0];
          return Status::OK();
        });
      }
    }
    if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
    benchmark::DoNotOptimize(sum);
    s = db->env().Update([&](WriteTransaction& txn) -> Status {
      for (size_t b = 0; b < blocks; ++b) {
        CELLAR_RETURN_IF_ERROR(txn.Delete(t.pending, RoomSeqKey(0, b)));
      }
      return Status::OK();
    });
    if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
  }
  state.SetItemsProcessed(int64_t(state.iterations() * kPendingPhotons));
  state.SetBytesProcessed(int64_t(state.iterations() * kPendingPhotons * sizeof(PendingPhoton)));
  state.counters["records"] = double(blocks);
  state.counters["db_file_bytes"] = double(DatabaseFileBytes(dir));
}
BENCHMARK(BM_PendingBlockWriteRead)
    ->Arg(1000)
    ->Arg(4096)
    ->Arg(10000)
    ->Arg(16384)
    ->Arg(65536)
    ->Arg(262144)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond);

uint32_t TracePhotonsPerLight() {
  const char* env = std::getenv("CELLAR_BENCH_STORAGE_TRACE_PHOTONS");
  const long n = env ? std::atol(env) : 0;
  return n > 0 ? uint32_t(n) : 10000;
}

// One whole trace per iteration with `options` (photons per light set here).
void RunTraces(benchmark::State& state, TraceOptions options, const std::string& name) {
  std::string generated;
  Status s = GeneratedBuilding(StoragePreset(), &generated);
  if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
  options.photons_per_light = TracePhotonsPerLight();
  const std::string dir = ScratchDir(name) + "/db";
  TraceSummary sum;
  uint64_t paths = 0;
  for (auto _ : state) {
    state.PauseTiming();
    s = CopyDatabase(generated, dir);
    std::unique_ptr<BuildingDb> db;
    if (s.ok()) s = BuildingDb::Open(dir, BuildingOpenOptions{.sync = SyncMode::kNone}, &db);
    if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
    state.ResumeTiming();
    sum = TraceSummary();
    s = TraceBuilding(*db, options, &sum);
    if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
    state.PauseTiming();
    db.reset();
    paths += sum.emitted_paths;
    state.ResumeTiming();
  }
  state.SetItemsProcessed(int64_t(paths));
  state.counters["room_visits"] = double(sum.room_visits);
  state.counters["impacts"] = double(sum.impacts);
  state.counters["portal_crossings"] = double(sum.portal_crossings);
  state.counters["db_file_bytes"] = double(DatabaseFileBytes(dir));
}

void BM_TraceBlockPhotons(benchmark::State& state) {
  TraceOptions o;
  o.pending_block_photons = uint32_t(state.range(0));
  RunTraces(state, o, "trace-block-photons");
}
BENCHMARK(BM_TraceBlockPhotons)
    ->Arg(1000)
    ->Arg(4096)
    ->Arg(10000)
    ->Arg(16384)
    ->Arg(65536)
    ->Arg(262144)
    ->Arg(1000000)
    ->Iterations(1)
    ->Repetitions(3)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_TracePortalRows(benchmark::State& state) {
  TraceOptions o;
  o.portal_rows = uint32_t(state.range(0));
  RunTraces(state, o, "trace-portal-rows");
}
BENCHMARK(BM_TracePortalRows)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Arg(8)
    ->Arg(32)
    ->Arg(128)
    ->Iterations(1)
    ->Repetitions(3)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cellar::bench
