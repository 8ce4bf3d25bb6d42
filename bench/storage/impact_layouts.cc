// Impact record layouts (schema/impact_layouts.h): what each costs to encode and decode, and how
// many bytes an impact takes on disk, raw and LZ4, on the impact blocks of a real trace
// (storage_fixture.h: lshape, 20,000 photons per light unless told otherwise).
//
// BM_ImpactEncode/<layout>/<codec>: every block encoded as the tracer stores it (record framed,
//   LZ4 when asked). items = impacts, bytes = their 24-byte in-memory size.
// BM_ImpactDecode/<layout>/<codec>: every block decoded through DecodeImpactBlock and each
//   impact's position and power read once (what the map builder does), from records in memory.
// BM_ImpactWriteRead/<layout>/<codec>: every block written into a real LMDB environment in one
//   committed transaction (sync none), then read back and decoded in a read transaction.
// Counters of all three: stored_bytes_per_impact (framed records, headers included, divided by the
//   impacts), compression (24 x impacts / stored bytes), impacts (in all).
#include "schema/impact_layouts.h"

#include <benchmark/benchmark.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bench/storage/storage_fixture.h"
#include "schema/building_db.h"
#include "schema/block_scan.h"
#include "schema/keys.h"
#include "schema/record_format.h"

namespace cellar::bench {
namespace {

const std::vector<std::vector<PhotonImpact>>* RealImpactBlocks(std::string* error) {
  static std::vector<std::vector<PhotonImpact>> blocks;
  static std::string failure;
  static bool loaded = false;
  if (!loaded) {
    loaded = true;
    std::string dir;
    Status s = TracedBuilding(StoragePreset(), StoragePhotonsPerLight(), &dir);
    if (s.ok()) s = ReadImpactBlocks(dir, &blocks);
    if (!s.ok()) failure = s.ToString();
    if (s.ok() && blocks.empty()) failure = dir + " holds no impacts";
  }
  *error = failure;
  return failure.empty() ? &blocks : nullptr;
}

// room16's frame for the benchmark: over every block's impacts. The tracer frames each room over
// its own vertices; one frame over all the impacts costs the same to apply.
PhotonFrame FrameOfAll(const std::vector<std::vector<PhotonImpact>>& blocks) {
  Bounds3f b;
  for (const auto& block : blocks) {
    for (const PhotonImpact& p : block) b.Extend({p.position[0], p.position[1], p.position[2]});
  }
  return RoomImpactFrame(b);
}

struct EncodedBlocks {
  std::vector<std::string> records;
  uint64_t impacts = 0;
  uint64_t stored_bytes = 0;
};

EncodedBlocks EncodeAll(const std::vector<std::vector<PhotonImpact>>& blocks,
                        const ImpactBlockCoding& coding) {
  EncodedBlocks e;
  e.records.resize(blocks.size());
  const PhotonFrame frame = FrameOfAll(blocks);
  for (size_t i = 0; i < blocks.size(); ++i) {
    EncodeImpactBlockRecord(coding, blocks[i].data(), blocks[i].size(), &frame, &e.records[i]);
    e.impacts += blocks[i].size();
    e.stored_bytes += e.records[i].size();
  }
  return e;
}

void SetLayoutCounters(benchmark::State& state, const EncodedBlocks& e) {
  state.counters["impacts"] = double(e.impacts);
  state.counters["stored_bytes_per_impact"] = double(e.stored_bytes) / double(e.impacts);
  state.counters["compression"] = double(e.impacts * sizeof(PhotonImpact)) / double(e.stored_bytes);
  state.SetItemsProcessed(int64_t(state.iterations() * e.impacts));
  state.SetBytesProcessed(int64_t(state.iterations() * e.impacts * sizeof(PhotonImpact)));
}

// What a reader does with every impact: touches its position and power.
float Touch(const MappedArray<PhotonImpact>& view) {
  float sum = 0;
  for (const PhotonImpact& p : view)
    sum += p.position[0] + p.position[1] + p.position[2] + p.power[3];
  return sum;
}

void BM_ImpactEncode(benchmark::State& state, ImpactBlockCoding coding) {
  std::string error;
  const auto* blocks = RealImpactBlocks(&error);
  if (!blocks) return state.SkipWithError(error.c_str());
  EncodedBlocks e = EncodeAll(*blocks, coding);
  const PhotonFrame frame = FrameOfAll(*blocks);
  for (auto _ : state) {
    for (size_t i = 0; i < blocks->size(); ++i) {
      e.records[i].clear();
      EncodeImpactBlockRecord(coding, (*blocks)[i].data(), (*blocks)[i].size(), &frame,
                              &e.records[i]);
      benchmark::DoNotOptimize(e.records[i].data());
    }
  }
  SetLayoutCounters(state, e);
}

void BM_ImpactDecode(benchmark::State& state, ImpactBlockCoding coding) {
  std::string error;
  const auto* blocks = RealImpactBlocks(&error);
  if (!blocks) return state.SkipWithError(error.c_str());
  const EncodedBlocks e = EncodeAll(*blocks, coding);
  // Records as they sit in LMDB's overflow pages: 8-byte aligned.
  std::vector<std::vector<uint64_t>> aligned(e.records.size());
  for (size_t i = 0; i < e.records.size(); ++i) {
    aligned[i].resize((e.records[i].size() + 7) / 8);
    std::memcpy(aligned[i].data(), e.records[i].data(), e.records[i].size());
  }
  ImpactBlockScratch scratch;
  for (auto _ : state) {
    float sum = 0;
    for (size_t i = 0; i < aligned.size(); ++i) {
      MappedArray<PhotonImpact> view;
      Status s = DecodeImpactBlock(ByteView(aligned[i].data(), e.records[i].size()), "bench",
                                   &scratch, &view);
      if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
      sum += Touch(view);
    }
    benchmark::DoNotOptimize(sum);
  }
  SetLayoutCounters(state, e);
}

void BM_ImpactWriteRead(benchmark::State& state, ImpactBlockCoding coding) {
  std::string error;
  const auto* blocks = RealImpactBlocks(&error);
  if (!blocks) return state.SkipWithError(error.c_str());
  const EncodedBlocks e = EncodeAll(*blocks, coding);
  const std::string dir = ScratchDir("impact-write-read");
  std::unique_ptr<BuildingDb> db;
  Status s = BuildingDb::Create(dir, BuildingOpenOptions{.sync = SyncMode::kNone}, &db);
  if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
  const BuildingTables& t = db->tables();
  const PhotonFrame frame = FrameOfAll(*blocks);
  ImpactBlockScratch scratch;
  for (auto _ : state) {
    s = db->env().Update([&](WriteTransaction& txn) -> Status {
      CELLAR_RETURN_IF_ERROR(txn.Clear(t.impacts));
      for (size_t i = 0; i < blocks->size(); ++i) {
        CELLAR_RETURN_IF_ERROR(WriteImpactBlock(txn, t, uint32_t(i >> 8), i & 255,
                                                (*blocks)[i].data(), (*blocks)[i].size(), coding,
                                                &frame));
      }
      return Status::OK();
    });
    if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
    ReadTransaction rt;
    s = db->env().BeginRead(&rt);
    float sum = 0;
    for (uint32_t r = 0; s.ok() && r <= (blocks->size() >> 8); ++r) {
      s = ForEachRoomBlock(rt, t.impacts, r, [&](uint64_t, ByteView value, const std::string& w) {
        MappedArray<PhotonImpact> view;
        CELLAR_RETURN_IF_ERROR(DecodeImpactBlock(value, w, &scratch, &view));
        sum += Touch(view);
        return Status::OK();
      });
    }
    if (!s.ok()) return state.SkipWithError(s.ToString().c_str());
    benchmark::DoNotOptimize(sum);
  }
  SetLayoutCounters(state, e);
  state.counters["db_file_bytes"] = double(DatabaseFileBytes(dir));
}

const ImpactBlockCoding kCodings[] = {
    {ImpactLayout::kCellar24, Codec::kRaw},    {ImpactLayout::kCellar24, Codec::kLz4},
    {ImpactLayout::kJensen20, Codec::kRaw},    {ImpactLayout::kJensen20, Codec::kLz4},
    {ImpactLayout::kQuantized16, Codec::kRaw}, {ImpactLayout::kQuantized16, Codec::kLz4},
    {ImpactLayout::kRoom16, Codec::kRaw},      {ImpactLayout::kRoom16, Codec::kLz4},
};

// Registered at load time, like BENCHMARK(): "BM_ImpactEncode/quantized16/lz4".
const bool kRegistered = [] {
  for (const ImpactBlockCoding& c : kCodings) {
    const std::string suffix =
        std::string("/") + ImpactLayoutName(c.layout) + "/" + ImpactCodecName(c.codec);
    benchmark::RegisterBenchmark(("BM_ImpactEncode" + suffix).c_str(), BM_ImpactEncode, c)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_ImpactDecode" + suffix).c_str(), BM_ImpactDecode, c)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_ImpactWriteRead" + suffix).c_str(), BM_ImpactWriteRead, c)
        ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
}  // namespace cellar::bench
