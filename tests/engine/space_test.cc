// Tests of Environment::MeasureSpace (where the data file's bytes go), of free-page reuse over
// write-then-delete cycles, and of MDB_WRITEMAP made safe on a full disk, on real LMDB files.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <lmdb.h>
#include <sched.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "engine/env.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

EnvOptions SpaceOptions() {
  EnvOptions o;
  o.create_if_missing = true;
  o.tables = {"alpha", "beta"};
  o.sync = SyncMode::kNone;
  return o;
}

std::string Key(uint64_t i) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "k%012llu", static_cast<unsigned long long>(i));
  return buf;
}

// A value that names its key: byte j of value i is (i * 131 + j) mod 251.
std::string Value(uint64_t i, size_t size) {
  std::string v(size, '\0');
  for (size_t j = 0; j < size; ++j) v[j] = char((i * 131 + j) % 251);
  return v;
}

uint64_t AllocatedBytes(const std::string& file) {
  struct stat st;
  if (::stat(file.c_str(), &st) != 0) return 0;
  return uint64_t(st.st_blocks) * 512;
}

// Writes value i of `size` bytes under Key(i) for i in [first, first + n) in one transaction.
Status PutRange(Environment& env, const Table& t, uint64_t first, uint64_t n, size_t size) {
  return env.Update([&](WriteTransaction& txn) {
    for (uint64_t i = first; i < first + n; ++i) {
      CELLAR_RETURN_IF_ERROR(txn.Put(t, Key(i), Value(i, size)));
    }
    return Status::OK();
  });
}

TEST(EngineSpace, EveryPageOfTheFileIsLiveFreeFreelistOrTail) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  ASSERT_OK(Environment::Open(dir.path(), SpaceOptions(), &env));
  Table alpha, beta;
  ASSERT_OK(env->GetTable("alpha", &alpha));
  ASSERT_OK(env->GetTable("beta", &beta));
  // Inline values (200 B, in leaf pages) and overflow values (300 KiB, runs of 74 pages).
  ASSERT_OK(PutRange(*env, alpha, 0, 2000, 200));
  ASSERT_OK(PutRange(*env, beta, 0, 40, 300 << 10));
  SpaceUsage full;
  ASSERT_OK(env->MeasureSpace(&full));
  EXPECT_EQ(full.page_bytes, 4096u);
  EXPECT_GE(full.tables[1].overflow_pages * full.page_bytes, uint64_t(40) * (300 << 10));
  EXPECT_EQ(full.tables[0].entries, 2000u);
  EXPECT_EQ(full.tables[1].entries, 40u);
  EXPECT_GE(full.live_bytes, 2000u * 200 + 40u * (300 << 10));

  // Delete half of each table in one transaction: their pages go to the freelist.
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    for (uint64_t i = 0; i < 2000; i += 2) CELLAR_RETURN_IF_ERROR(txn.Delete(alpha, Key(i)));
    for (uint64_t i = 0; i < 40; i += 2) CELLAR_RETURN_IF_ERROR(txn.Delete(beta, Key(i)));
    return Status::OK();
  }));
  SpaceUsage half;
  ASSERT_OK(env->MeasureSpace(&half));
  // The accounting is exact: every page of the file is in exactly one class.
  EXPECT_EQ(half.live_bytes + half.free_bytes + half.freelist_bytes + half.tail_bytes,
            half.file_bytes);
  // The 20 deleted overflow values alone free 20 runs of 74 pages.
  EXPECT_GE(half.free_bytes, uint64_t(20) * 74 * 4096);
  EXPECT_LT(half.live_bytes, full.live_bytes);

  // An independent count of the live pages: a compacting copy writes exactly the two meta pages
  // and the pages of the trees, and no free page.
  const std::string copy = dir.Sub("copy");
  ASSERT_EQ(::mkdir(copy.c_str(), 0775), 0);
  MDB_env* raw = nullptr;
  ASSERT_EQ(mdb_env_create(&raw), 0);
  ASSERT_EQ(mdb_env_set_maxdbs(raw, 4), 0);
  ASSERT_EQ(mdb_env_open(raw, dir.path().c_str(), MDB_RDONLY, 0664), 0);
  ASSERT_EQ(mdb_env_copy2(raw, copy.c_str(), MDB_CP_COMPACT), 0);
  mdb_env_close(raw);
  struct stat st;
  ASSERT_EQ(::stat((copy + "/data.mdb").c_str(), &st), 0);
  EXPECT_EQ(uint64_t(st.st_size), half.live_bytes);
}

// Cycle c of write-then-delete cycles: one transaction writes `per_cycle` values of `value` bytes
// and deletes the ones cycle c - 1 wrote.
Status WriteDeleteCycle(Environment& env, const Table& t, uint64_t c, uint64_t per_cycle,
                        size_t value) {
  return env.Update([&](WriteTransaction& txn) {
    for (uint64_t i = c * per_cycle; i < (c + 1) * per_cycle; ++i) {
      CELLAR_RETURN_IF_ERROR(txn.Put(t, Key(i), Value(i, value)));
    }
    if (c == 0) return Status::OK();
    for (uint64_t i = (c - 1) * per_cycle; i < c * per_cycle; ++i) {
      CELLAR_RETURN_IF_ERROR(txn.Delete(t, Key(i)));
    }
    return Status::OK();
  });
}

// Write-then-delete cycles as the tracer's pending blocks go: each transaction writes kPerCycle
// values of kValue bytes (overflow runs) and deletes the ones the previous transaction wrote.
// Pages freed by transaction T are reusable from T + 2 on (T + 1 may still be read from the
// snapshot of T), so in steady state the file holds the live values, the values freed by the
// previous transaction and the ones freed before it that this transaction is refilling: about
// 3 * kPerCycle * kValue, plus a few B-tree pages. Nothing grows with the number of cycles.
TEST(EngineSpace, FreedOverflowRunsAreReusedSoCyclesDoNotGrowTheFile) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  ASSERT_OK(Environment::Open(dir.path(), SpaceOptions(), &env));
  Table alpha;
  ASSERT_OK(env->GetTable("alpha", &alpha));
  constexpr uint64_t kPerCycle = 4, kCycles = 120;
  constexpr size_t kValue = 256 << 10;
  auto cycle = [&](uint64_t c) { return WriteDeleteCycle(*env, alpha, c, kPerCycle, kValue); };
  uint64_t c = 0;
  for (; c < 10; ++c) ASSERT_OK(cycle(c));
  const uint64_t warm = env->FileBytes();
  for (; c < kCycles; ++c) ASSERT_OK(cycle(c));
  const uint64_t after = env->FileBytes();
  // One value's overflow run (65 pages) of slack for the B-tree pages copied on write.
  EXPECT_LE(after, warm + kValue + 4096) << "the file grew over " << kCycles - 10 << " cycles";
  EXPECT_LE(after, 3 * kPerCycle * kValue + 64 * 4096);
  SpaceUsage u;
  ASSERT_OK(env->MeasureSpace(&u));
  EXPECT_EQ(u.tables[0].entries, kPerCycle);

  // A reader that stays open pins every page freed after its snapshot: each cycle then takes
  // fresh pages from the end of the file. Once it closes, the pinned pages are reused again.
  ReadTransaction reader;
  ASSERT_OK(env->BeginRead(&reader));
  const uint64_t pinned_from = env->FileBytes();
  constexpr uint64_t kPinnedCycles = 20;
  for (uint64_t end = c + kPinnedCycles; c < end; ++c) ASSERT_OK(cycle(c));
  const uint64_t pinned = env->FileBytes();
  EXPECT_GE(pinned, pinned_from + (kPinnedCycles - 3) * kPerCycle * kValue);
  reader.Close();
  for (uint64_t end = c + 40; c < end; ++c) ASSERT_OK(cycle(c));
  EXPECT_EQ(env->FileBytes(), pinned) << "pages freed under the reader were not reused";
}

// A process that ends inside a read transaction (killed, or a tool that exits without closing
// its environment) leaves its reader slot behind, and LMDB takes the slot's snapshot as still
// read. The writer clears such slots before each write transaction: the pages freed after that
// snapshot are reused, and the file does not grow by every cycle's writes until the next open.
TEST(EngineSpace, AReaderWhoseProcessEndedPinsNoPages) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  ASSERT_OK(Environment::Open(dir.path(), SpaceOptions(), &env));
  Table alpha;
  ASSERT_OK(env->GetTable("alpha", &alpha));
  constexpr uint64_t kPerCycle = 4;
  constexpr size_t kValue = 256 << 10;
  uint64_t c = 0;
  for (; c < 10; ++c) ASSERT_OK(WriteDeleteCycle(*env, alpha, c, kPerCycle, kValue));

  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {  // opens its own handle, begins a read and ends without closing anything
    std::unique_ptr<Environment> mine;
    ReadTransaction txn;
    const bool began =
        Environment::Open(dir.path(), SpaceOptions(), &mine).ok() && mine->BeginRead(&txn).ok();
    ::_exit(began ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the child's read did not begin";

  const uint64_t before = env->FileBytes();
  constexpr uint64_t kCycles = 40;
  for (uint64_t end = c + kCycles; c < end; ++c) {
    ASSERT_OK(WriteDeleteCycle(*env, alpha, c, kPerCycle, kValue));
  }
  // A live reader would have pinned them: the file would have grown by about
  // (kCycles - 3) * kPerCycle * kValue (FreedOverflowRunsAreReusedSoCyclesDoNotGrowTheFile).
  EXPECT_LE(env->FileBytes(), before + kPerCycle * kValue + 4096)
      << "pages freed after the dead reader's snapshot were not reused";
}

// ---------------------------------------------------------------------------------------------
// WRITEMAP

TEST(EngineWriteMap, TheMapIsReservedOnDiskAndTheFileTrimmedByTheJobHolder) {
  TempDir dir;
  EnvOptions o = SpaceOptions();
  o.write_map = true;
  o.initial_map_bytes = 8 << 20;
  const std::string file = dir.Sub("data.mdb");
  uint64_t in_use = 0;
  {
    std::unique_ptr<Environment> env;
    ASSERT_OK(Environment::Open(dir.path(), o, &env));
    ASSERT_TRUE(env->write_map());
    ASSERT_OK(env->LockForJob("test"));
    Table alpha;
    ASSERT_OK(env->GetTable("alpha", &alpha));
    // The blocks of the pages in use and of kWriteMapHeadroom past them are allocated (here more
    // than this small map: all of it), so no page fault can find a hole.
    EXPECT_EQ(env->FileBytes(), env->map_bytes());
    EXPECT_GE(AllocatedBytes(file), env->map_bytes());
    // 24 MiB: the map grows (to 64 MiB, then 128 MiB), and each growth is reserved too.
    for (uint64_t b = 0; b < 6; ++b) ASSERT_OK(PutRange(*env, alpha, b * 16, 16, 256 << 10));
    EXPECT_GT(env->growths(), 0);
    EXPECT_EQ(env->FileBytes(), env->map_bytes());
    EXPECT_GE(AllocatedBytes(file), env->map_bytes());
    SpaceUsage u;
    ASSERT_OK(env->MeasureSpace(&u));
    EXPECT_GT(u.tail_bytes, 0u);
    in_use = u.file_bytes - u.tail_bytes;
  }
  // Closed by the job holder: the file is its pages in use, and reads back without WRITEMAP.
  struct stat st;
  ASSERT_EQ(::stat(file.c_str(), &st), 0);
  EXPECT_EQ(uint64_t(st.st_size), in_use);
  // A WRITEMAP writer that ends without the job lock (as a killed one would) leaves the file as
  // long as its map; the next job, WRITEMAP or not, cuts it back.
  {
    std::unique_ptr<Environment> env;
    ASSERT_OK(Environment::Open(dir.path(), o, &env));
    EXPECT_GT(env->FileBytes(), in_use);
  }
  ASSERT_EQ(::stat(file.c_str(), &st), 0);
  EXPECT_GT(uint64_t(st.st_size), in_use);
  o.write_map = false;
  {
    std::unique_ptr<Environment> env;
    ASSERT_OK(Environment::Open(dir.path(), o, &env));
    ASSERT_OK(env->LockForJob("test"));
  }
  ASSERT_EQ(::stat(file.c_str(), &st), 0);
  EXPECT_EQ(uint64_t(st.st_size), in_use);
  std::unique_ptr<Environment> env;
  ASSERT_OK(Environment::Open(dir.path(), o, &env));
  Table alpha;
  ASSERT_OK(env->GetTable("alpha", &alpha));
  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));
  for (uint64_t i = 0; i < 96; ++i) {
    MappedBytes v;
    ASSERT_OK(r.Get(alpha, Key(i), &v));
    ASSERT_EQ(v.bytes(), ByteView(Value(i, 256 << 10))) << Key(i);
  }
}

// A map much larger than what is written: the disk holds the pages in use and the headroom past
// them, not the map (a map is 1.5 times the file, 90 GiB for a 60 GiB building), and a writer
// that announces a large write gets its blocks before the transaction.
TEST(EngineWriteMap, OnlyThePagesInUseAndTheHeadroomAreReserved) {
  TempDir dir;
  EnvOptions o = SpaceOptions();
  o.write_map = true;
  o.initial_map_bytes = uint64_t(1) << 30;
  const std::string file = dir.Sub("data.mdb");
  std::unique_ptr<Environment> env;
  ASSERT_OK(Environment::Open(dir.path(), o, &env));
  Table alpha;
  ASSERT_OK(env->GetTable("alpha", &alpha));
  ASSERT_OK(PutRange(*env, alpha, 0, 4, 256 << 10));
  EXPECT_EQ(env->FileBytes(), env->map_bytes()) << "LMDB's sparse file, as long as its map";
  SpaceUsage u;
  ASSERT_OK(env->MeasureSpace(&u));
  const uint64_t in_use = u.file_bytes - u.tail_bytes;
  // Reserved before the last transaction began, which then added its 1 MiB of values (and a few
  // pages of B-tree) to the pages in use.
  EXPECT_GE(AllocatedBytes(file), in_use + kWriteMapHeadroom - (uint64_t(1) << 20) - (64 << 10));
  EXPECT_LE(AllocatedBytes(file), in_use + kWriteMapHeadroom + (uint64_t(4) << 20));
  env->ReserveForNextWrite(uint64_t(512) << 20);
  ASSERT_OK(PutRange(*env, alpha, 4, 1, 4096));
  EXPECT_GE(AllocatedBytes(file), in_use + kWriteMapHeadroom + (uint64_t(512) << 20));
  EXPECT_LE(AllocatedBytes(file), env->map_bytes());
}

// Child-process outcomes of the full-disk runs below.
enum ChildExit { kChildOk = 0, kChildSkip = 77, kChildWrong = 1 };

// Runs fn in a child process and returns its wait status (so that a signal is observed, not
// suffered).
template <typename Fn>
int InChild(Fn fn) {
  std::fflush(nullptr);
  pid_t pid = ::fork();
  if (pid == 0) _exit(fn());
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

// In the calling (child) process: a private mount namespace with a tmpfs of `bytes` on `dir`, a
// real full disk that disappears with the process. False without the privilege for it.
bool MountTinyDisk(const std::string& dir, uint64_t bytes) {
  if (::unshare(CLONE_NEWNS) != 0) return false;
  if (::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) return false;
  const std::string opts = "size=" + std::to_string(bytes);
  return ::mount("tmpfs", dir.c_str(), "tmpfs", 0, opts.c_str()) == 0;
}

// Fills the environment in `dir` (with WRITEMAP or without) until it fails, then checks that
// the failure is kNoSpace and that every committed batch reads back. Returns a ChildExit.
int FillUntilFull(const std::string& dir, bool write_map) {
  EnvOptions o = SpaceOptions();
  o.write_map = write_map;
  o.initial_map_bytes = 2 << 20;
  std::unique_ptr<Environment> env;
  Status s = Environment::Open(dir, o, &env);
  if (!s.ok()) return kChildWrong;
  Table alpha;
  if (!env->GetTable("alpha", &alpha).ok()) return kChildWrong;
  uint64_t batches = 0;
  for (;; ++batches) {
    s = PutRange(*env, alpha, batches * 8, 8, 64 << 10);
    if (!s.ok()) break;
    if (batches > 10000) return kChildWrong;  // never filled
  }
  if (!s.IsNoSpace() || batches == 0) {
    std::fprintf(stderr, "after %llu batches: %s\n", (unsigned long long)batches,
                 s.ToString().c_str());
    return kChildWrong;
  }
  std::fprintf(stderr, "full after %llu batches: %s\n", (unsigned long long)batches,
               s.ToString().c_str());
  ReadTransaction r;
  if (!env->BeginRead(&r).ok()) return kChildWrong;
  for (uint64_t i = 0; i < batches * 8; ++i) {
    MappedBytes v;
    if (!r.Get(alpha, Key(i), &v).ok() || !(v.bytes() == ByteView(Value(i, 64 << 10)))) {
      return kChildWrong;
    }
  }
  MappedBytes v;
  if (!r.Get(alpha, Key(batches * 8), &v).IsNotFound()) return kChildWrong;
  return kChildOk;
}

// The hazard the reservation removes: plain LMDB with MDB_WRITEMAP on a full tmpfs. LMDB
// ftruncates the file to its 64 MiB map (a sparse file, no blocks); the first page fault past the
// 8 MiB the disk holds is SIGBUS, in the middle of a transaction.
TEST(EngineWriteMap, PlainLmdbWriteMapOnAFullDiskIsSigbus) {
  TempDir dir;
  int status = InChild([&]() -> int {
    if (!MountTinyDisk(dir.path(), 8 << 20)) return kChildSkip;
    ::signal(SIGBUS, SIG_DFL);  // a sanitizer's handler would turn the signal into an exit
    MDB_env* env = nullptr;
    mdb_env_create(&env);
    mdb_env_set_mapsize(env, 64 << 20);
    if (mdb_env_open(env, dir.path().c_str(), MDB_WRITEMAP | MDB_NOSYNC, 0664) != 0) {
      return kChildWrong;
    }
    const std::string value(64 << 10, 'x');
    for (uint64_t i = 0; i < 1024; ++i) {  // 64 MiB: more than the disk
      MDB_txn* txn = nullptr;
      MDB_dbi dbi;
      if (mdb_txn_begin(env, nullptr, 0, &txn) != 0 || mdb_dbi_open(txn, nullptr, 0, &dbi) != 0) {
        return kChildWrong;
      }
      const std::string k = Key(i);
      MDB_val key{k.size(), const_cast<char*>(k.data())};
      MDB_val val{value.size(), const_cast<char*>(value.data())};
      if (mdb_put(txn, dbi, &key, &val, 0) != 0 || mdb_txn_commit(txn) != 0) return kChildOk;
    }
    return kChildWrong;
  });
  if (WIFEXITED(status) && WEXITSTATUS(status) == kChildSkip) {
    GTEST_SKIP() << "no privilege to mount a tmpfs in a private mount namespace";
  }
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit " << WEXITSTATUS(status);
  EXPECT_EQ(WTERMSIG(status), SIGBUS);
}

// The same full tmpfs through Environment with write_map: the growth that cannot be reserved is
// a kNoSpace status, and everything committed before it is intact.
TEST(EngineWriteMap, AFullDiskIsNoSpaceNotASignal) {
  TempDir dir;
  int status = InChild([&]() -> int {
    if (!MountTinyDisk(dir.path(), 8 << 20)) return kChildSkip;
    return FillUntilFull(dir.path(), /*write_map=*/true);
  });
  if (WIFEXITED(status) && WEXITSTATUS(status) == kChildSkip) {
    GTEST_SKIP() << "no privilege to mount a tmpfs in a private mount namespace";
  }
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), kChildOk);
}

// Without WRITEMAP (the default) LMDB writes a commit's pages with pwrite, and a write cut short
// by the full disk comes back from it as EIO: still kNoSpace, naming the disk, with everything
// committed before intact.
TEST(EngineSpace, AFullDiskWithoutWriteMapIsNoSpace) {
  TempDir dir;
  int status = InChild([&]() -> int {
    if (!MountTinyDisk(dir.path(), 8 << 20)) return kChildSkip;
    return FillUntilFull(dir.path(), /*write_map=*/false);
  });
  if (WIFEXITED(status) && WEXITSTATUS(status) == kChildSkip) {
    GTEST_SKIP() << "no privilege to mount a tmpfs in a private mount namespace";
  }
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), kChildOk);
}

// Without the privilege to mount, a file-size limit (RLIMIT_FSIZE) stands in for the full disk:
// the reservation fails with EFBIG, reported as kNoSpace.
TEST(EngineWriteMap, AFileSizeLimitIsNoSpaceNotASignal) {
  TempDir dir;
  int status = InChild([&]() -> int {
    ::signal(SIGXFSZ, SIG_IGN);  // EFBIG from the call instead of the signal
    struct rlimit lim {
      8 << 20, 8 << 20
    };
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) return kChildWrong;
    return FillUntilFull(dir.path(), /*write_map=*/true);
  });
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), kChildOk);
}

}  // namespace
}  // namespace cellar
