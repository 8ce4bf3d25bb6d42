// LMDB options against each other, through engine/env.h as Cellar uses it, on real files in
// $CELLAR_BENCH_DIR (default /tmp; put it on the disk you care about):
//
//   BM_Commit/<writemap>/<sync>      one write transaction as a room visit does it: 8 records of
//                                    1 MiB (full pending blocks) written, the 8 of the previous
//                                    transaction deleted, commit. sync: 0 full (fdatasync per
//                                    commit), 1 periodic (every 5 s), 2 none. writemap: 0 pwrite,
//                                    1 MDB_WRITEMAP (map reserved with posix_fallocate).
//   BM_ValueWrite/<bytes>            16 MiB of values of one size written in one transaction
//                                    into an empty table, then the table cleared (untimed).
//                                    table_per_value: bytes of the table's pages per value byte.
//                                    Values above about 2 KiB (4 KiB pages) go to overflow pages,
//                                    whole pages per value.
//   BM_ValueRead/<bytes>             the same 16 MiB read back in place with a cursor, every byte
//                                    touched (a sum).
//   BM_FreePageReuse/<bytes>/<mix>/<reader>
//                                    200 write-then-delete cycles of pending blocks (4 records a
//                                    transaction, each deleting the previous transaction's):
//                                    mix 0: all records of <bytes>; mix 1: sizes uniform in
//                                    [1 page, <bytes>] (partial blocks, as visits flush them).
//                                    reader 1: a read transaction stays open over the last 150
//                                    cycles. file_to_live: file bytes / live bytes at the end;
//                                    growth_per_cycle: file bytes added per cycle over the last
//                                    150.
// items_per_second counts records, bytes_per_second their bytes. Run with --benchmark_format=json.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "engine/env.h"

namespace cellar {
namespace {

// A fresh database directory, removed with its files at the end of the scope.
class BenchDir {
 public:
  BenchDir() {
    const char* base = std::getenv("CELLAR_BENCH_DIR");
    std::string tmpl = std::string(base && *base ? base : "/tmp") + "/cellar-bench-lmdb-XXXXXX";
    if (::mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
  }
  ~BenchDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string Key(uint64_t i) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(i));
  return buf;
}

// Opens a fresh environment with one table "t"; on failure skips the benchmark.
bool OpenFresh(benchmark::State& state, const BenchDir& dir, bool write_map, SyncMode sync,
               std::unique_ptr<Environment>* env, Table* table,
               uint64_t initial_map_bytes = uint64_t(64) << 20) {
  if (dir.path().empty()) {
    state.SkipWithError("cannot create a directory under $CELLAR_BENCH_DIR");
    return false;
  }
  EnvOptions o;
  o.create_if_missing = true;
  o.tables = {"t"};
  o.sync = sync;
  o.write_map = write_map;
  o.initial_map_bytes = initial_map_bytes;
  Status s = Environment::Open(dir.path(), o, env);
  if (s.ok()) s = (*env)->GetTable("t", table);
  if (s.ok() && write_map) s = (*env)->LockForJob("bench");  // trims the file at close
  if (!s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return false;
  }
  return true;
}

double LiveRatio(Environment& env) {
  SpaceUsage u;
  if (!env.MeasureSpace(&u).ok()) return 0;
  return u.ratio();
}

void BM_Commit(benchmark::State& state) {
  const bool write_map = state.range(0) != 0;
  const SyncMode sync = state.range(1) == 0   ? SyncMode::kFull
                        : state.range(1) == 1 ? SyncMode::kPeriodic
                                              : SyncMode::kNone;
  constexpr uint64_t kRecords = 8;
  constexpr size_t kBytes = 1 << 20;
  BenchDir dir;
  std::unique_ptr<Environment> env;
  Table t;
  if (!OpenFresh(state, dir, write_map, sync, &env, &t)) return;
  std::vector<uint8_t> value(kBytes, 0x5a);
  uint64_t txn = 0;
  for (auto _ : state) {
    Status s = env->Update([&](WriteTransaction& w) {
      for (uint64_t i = txn * kRecords; i < (txn + 1) * kRecords; ++i) {
        value[0] = uint8_t(i);
        CELLAR_RETURN_IF_ERROR(w.Put(t, Key(i), ByteView(value.data(), value.size())));
      }
      if (txn == 0) return Status::OK();
      for (uint64_t i = (txn - 1) * kRecords; i < txn * kRecords; ++i) {
        CELLAR_RETURN_IF_ERROR(w.Delete(t, Key(i)));
      }
      return Status::OK();
    });
    if (!s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      return;
    }
    ++txn;
  }
  state.SetItemsProcessed(int64_t(state.iterations() * kRecords));
  state.SetBytesProcessed(int64_t(state.iterations() * kRecords * kBytes));
  state.counters["file_to_live"] = LiveRatio(*env);
}
BENCHMARK(BM_Commit)
    ->ArgNames({"writemap", "sync"})
    ->ArgsProduct({{0, 1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

constexpr size_t kValueTotal = 16 << 20;

void BM_ValueWrite(benchmark::State& state) {
  const size_t bytes = size_t(state.range(0));
  const uint64_t count = std::max<uint64_t>(1, kValueTotal / bytes);
  BenchDir dir;
  std::unique_ptr<Environment> env;
  Table t;
  if (!OpenFresh(state, dir, false, SyncMode::kNone, &env, &t)) return;
  std::vector<uint8_t> value(bytes, 0x33);
  uint64_t live = 0;
  for (auto _ : state) {
    Status s = env->Update([&](WriteTransaction& w) {
      for (uint64_t i = 0; i < count; ++i) {
        CELLAR_RETURN_IF_ERROR(w.Put(t, Key(i), ByteView(value.data(), value.size())));
      }
      return Status::OK();
    });
    state.PauseTiming();
    SpaceUsage u;
    if (s.ok()) s = env->MeasureSpace(&u);
    live = u.tables.empty() ? 0 : u.tables[0].pages() * u.page_bytes;
    if (s.ok()) s = env->Update([&](WriteTransaction& w) { return w.Clear(t); });
    state.ResumeTiming();
    if (!s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      return;
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations() * count));
  state.SetBytesProcessed(int64_t(state.iterations() * count * bytes));
  state.counters["table_per_value"] = double(live) / double(count * bytes);
}

void BM_ValueRead(benchmark::State& state) {
  const size_t bytes = size_t(state.range(0));
  const uint64_t count = std::max<uint64_t>(1, kValueTotal / bytes);
  BenchDir dir;
  std::unique_ptr<Environment> env;
  Table t;
  if (!OpenFresh(state, dir, false, SyncMode::kNone, &env, &t)) return;
  std::vector<uint8_t> value(bytes, 0x33);
  Status s = env->Update([&](WriteTransaction& w) {
    for (uint64_t i = 0; i < count; ++i) {
      CELLAR_RETURN_IF_ERROR(w.Put(t, Key(i), ByteView(value.data(), value.size())));
    }
    return Status::OK();
  });
  if (!s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  uint64_t sum = 0;
  for (auto _ : state) {
    ReadTransaction r;
    s = env->BeginRead(&r);
    Cursor c;
    if (s.ok()) s = r.OpenCursor(t, &c);
    if (s.ok()) s = c.SeekToFirst();
    while (s.ok() && c.Valid()) {
      ByteView v = c.value().bytes();
      for (size_t i = 0; i < v.size(); i += 64) sum += v[i];
      s = c.Next();
    }
    c.Close();
    if (!s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      return;
    }
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(int64_t(state.iterations() * count));
  state.SetBytesProcessed(int64_t(state.iterations() * count * bytes));
}

// 256 B to 4 MiB: inline (<= 2 KiB with a 4 KiB page), just past the inline limit (2100 B takes
// a whole overflow page), 4 KiB (the 16-byte page header makes it two pages), and the pending
// (64 B photons) and impact (20 B photons) block sizes of 1,000 to 65,536 photons.
void ValueSizes(benchmark::internal::Benchmark* b) {
  for (int64_t v : {256, 1024, 2000, 2100, 4096, 16384, 65536, 262144, 1 << 20, 4 << 20}) {
    b->Arg(v);
  }
}
BENCHMARK(BM_ValueWrite)->ArgName("bytes")->Apply(ValueSizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ValueRead)->ArgName("bytes")->Apply(ValueSizes)->Unit(benchmark::kMillisecond);

void BM_FreePageReuse(benchmark::State& state) {
  const size_t bytes = size_t(state.range(0));
  const bool mixed = state.range(1) != 0;
  const bool reader_open = state.range(2) != 0;
  constexpr uint64_t kRecords = 4, kCycles = 200, kWarm = 50;
  std::vector<uint8_t> value(bytes, 0x77);
  double ratio = 0, growth = 0;
  uint64_t written = 0;
  for (auto _ : state) {
    state.PauseTiming();
    BenchDir dir;
    std::unique_ptr<Environment> env;
    Table t;
    // A map large enough for every cycle: the open reader would forbid growing it.
    if (!OpenFresh(state, dir, false, SyncMode::kNone, &env, &t, kRecords * kCycles * bytes * 2)) {
      return;
    }
    std::mt19937_64 rng(7);
    std::uniform_int_distribution<size_t> size_of(4096 - 64, bytes);
    std::vector<size_t> sizes(kRecords * kCycles);
    for (size_t& s : sizes) {
      s = mixed ? size_of(rng) : bytes;
      written += s;
    }
    ReadTransaction reader;
    uint64_t file_warm = 0;
    state.ResumeTiming();
    for (uint64_t c = 0; c < kCycles; ++c) {
      if (c == kWarm) {
        file_warm = env->FileBytes();
        if (reader_open && !env->BeginRead(&reader).ok()) {
          state.SkipWithError("BeginRead failed");
          return;
        }
      }
      Status s = env->Update([&](WriteTransaction& w) {
        for (uint64_t i = c * kRecords; i < (c + 1) * kRecords; ++i) {
          CELLAR_RETURN_IF_ERROR(w.Put(t, Key(i), ByteView(value.data(), sizes[i])));
        }
        if (c == 0) return Status::OK();
        for (uint64_t i = (c - 1) * kRecords; i < c * kRecords; ++i) {
          CELLAR_RETURN_IF_ERROR(w.Delete(t, Key(i)));
        }
        return Status::OK();
      });
      if (!s.ok()) {
        state.SkipWithError(s.ToString().c_str());
        return;
      }
    }
    state.PauseTiming();
    reader.Close();
    growth = double(env->FileBytes() - file_warm) / double(kCycles - kWarm);
    ratio = LiveRatio(*env);
    env.reset();
    state.ResumeTiming();
  }
  state.SetItemsProcessed(int64_t(state.iterations() * kRecords * kCycles));
  state.SetBytesProcessed(int64_t(written));
  state.counters["file_to_live"] = ratio;
  state.counters["growth_per_cycle"] = growth;
}
BENCHMARK(BM_FreePageReuse)
    ->ArgNames({"bytes", "mix", "reader"})
    ->ArgsProduct({{65536, 1 << 20}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace cellar
