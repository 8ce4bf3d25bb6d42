// Tests of engine/env.h: transactions, cursors, map growth and views, on real LMDB databases.
#include "engine/env.h"

#include <gtest/gtest.h>
#include <lmdb.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "engine/bytes.h"
#include "engine/record.h"
#include "engine/status.h"
#include "tests/support/files.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace cellar {
namespace {

EnvOptions TestOptions() {
  EnvOptions o;
  o.create_if_missing = true;
  o.tables = {"alpha", "beta"};
  o.sync = SyncMode::kNone;
  return o;
}

// Opens `dir` with `options` and looks up the tables alpha and beta.
Status OpenTestEnv(const std::string& dir, const EnvOptions& options,
                   std::unique_ptr<Environment>* env, Table* alpha, Table* beta) {
  CELLAR_RETURN_IF_ERROR(Environment::Open(dir, options, env));
  CELLAR_RETURN_IF_ERROR((*env)->GetTable("alpha", alpha));
  return (*env)->GetTable("beta", beta);
}

// An environment whose map starts at 64 KiB, so that a few writes make it grow.
Status OpenTinyMapEnv(const std::string& dir, std::unique_ptr<Environment>* env, Table* alpha,
                      Table* beta) {
  EnvOptions o = TestOptions();
  o.initial_map_bytes = 64 << 10;
  return OpenTestEnv(dir, o, env, alpha, beta);
}

Status PutOne(Environment& env, const Table& t, const std::string& key, const std::string& value) {
  return env.Update([&](WriteTransaction& txn) { return txn.Put(t, key, value); });
}

// The value of `key` in `txn`, or nullopt when absent. Other failures fail the test.
std::optional<std::string> GetIn(const Transaction& txn, const Table& t, const std::string& key) {
  MappedBytes v;
  Status s = txn.Get(t, key, &v);
  if (s.IsNotFound()) return std::nullopt;
  EXPECT_OK(s);
  if (!s.ok()) return std::nullopt;
  return v.bytes().ToString();
}

// The value of `key` in a fresh read transaction.
std::optional<std::string> GetOne(Environment& env, const Table& t, const std::string& key) {
  ReadTransaction txn;
  Status s = env.BeginRead(&txn);
  EXPECT_OK(s);
  if (!s.ok()) return std::nullopt;
  return GetIn(txn, t, key);
}

// Deterministic bytes: the same (index, size) always gives the same value, so an Update body that
// runs again writes the same thing.
std::string ValueFor(uint64_t index, size_t size) {
  std::mt19937_64 rng(index * 0x9E3779B97F4A7C15ull + 1);
  std::string v(size, '\0');
  for (size_t i = 0; i < size; i += 8) {
    uint64_t r = rng();
    std::memcpy(v.data() + i, &r, std::min<size_t>(8, size - i));
  }
  return v;
}

std::string KeyFor(uint64_t index) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "key%08llu", static_cast<unsigned long long>(index));
  return buf;
}

// 64 values of 8 KiB in one Update: half a megabyte, eight times a tiny map.
Status WriteHalfAMegabyte(Environment& env, const Table& table) {
  return env.Update([&](WriteTransaction& txn) {
    for (int i = 0; i < 64; ++i)
      CELLAR_RETURN_IF_ERROR(txn.Put(table, KeyFor(i), ValueFor(i, 8192)));
    return Status::OK();
  });
}

// Cursor position as a string ("" when invalid), for compact expectations.
std::string At(const Cursor& c) { return c.Valid() ? c.key().ToString() : std::string(); }

// True when [p, p + n) lies inside one mapping of `file` in this process (per /proc/self/maps).
bool InsideMappingOf(const void* p, size_t n, const std::string& file) {
  const std::string want = std::filesystem::canonical(file).string();
  std::ifstream maps("/proc/self/maps");
  std::string line;
  const uintptr_t lo = reinterpret_cast<uintptr_t>(p);
  while (std::getline(maps, line)) {
    std::istringstream in(line);
    std::string range, perms, offset, dev, inode, path;
    in >> range >> perms >> offset >> dev >> inode >> path;
    if (path != want) continue;
    const size_t dash = range.find('-');
    const uintptr_t start = std::stoull(range.substr(0, dash), nullptr, 16);
    const uintptr_t end = std::stoull(range.substr(dash + 1), nullptr, 16);
    if (lo >= start && lo + n <= end) return true;
  }
  return false;
}

// ---------------------------------------------------------------------------------------------
// Transactions

TEST(Engine, CommitMakesWritesVisibleToALaterRead) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));

  WriteTransaction w;
  ASSERT_OK(env->BeginWrite(&w));
  ASSERT_OK(w.Put(alpha, std::string("k"), std::string("v1")));
  ASSERT_OK(w.Put(beta, std::string("k"), std::string("other table")));
  EXPECT_EQ(GetIn(w, alpha, "k"), "v1");  // a write transaction reads its own writes
  ASSERT_OK(w.Commit());
  EXPECT_FALSE(w.active());

  EXPECT_EQ(GetOne(*env, alpha, "k"), "v1");
  EXPECT_EQ(GetOne(*env, beta, "k"), "other table");

  // Replacing a value: the later read sees only the new one.
  ASSERT_OK(PutOne(*env, alpha, "k", "v2"));
  EXPECT_EQ(GetOne(*env, alpha, "k"), "v2");

  // And it is on disk: a new handle on the directory sees it.
  env.reset();
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  EXPECT_EQ(GetOne(*env, alpha, "k"), "v2");
}

// Each sync mode changes only when commits reach the disk, not what they hold: every commit is
// there for the next handle on the directory (kOrdered and kPeriodic flush on close).
TEST(Engine, EverySyncModeKeepsEveryCommitForTheNextOpen) {
  for (SyncMode mode :
       {SyncMode::kFull, SyncMode::kOrdered, SyncMode::kPeriodic, SyncMode::kNone}) {
    TempDir dir;
    EnvOptions o = TestOptions();
    o.sync = mode;
    std::unique_ptr<Environment> env;
    Table alpha, beta;
    ASSERT_OK(OpenTestEnv(dir.path(), o, &env, &alpha, &beta));
    for (int i = 0; i < 20; ++i) {
      ASSERT_OK(PutOne(*env, alpha, std::to_string(i), ValueFor(uint64_t(i), 5000)));
    }
    env.reset();
    ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
    for (int i = 0; i < 20; ++i) {
      EXPECT_EQ(GetOne(*env, alpha, std::to_string(i)), ValueFor(uint64_t(i), 5000))
          << "mode " << int(mode) << ", commit " << i;
    }
  }
}

TEST(Engine, ExplicitAbortLeavesNothing) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  ASSERT_OK(PutOne(*env, alpha, "kept", "old"));

  WriteTransaction w;
  ASSERT_OK(env->BeginWrite(&w));
  ASSERT_OK(w.Put(alpha, std::string("new"), std::string("x")));
  ASSERT_OK(w.Put(alpha, std::string("kept"), std::string("changed")));
  ASSERT_OK(w.Delete(alpha, std::string("kept")));
  ASSERT_OK(w.Clear(beta));
  w.Abort();
  EXPECT_FALSE(w.active());
  EXPECT_EQ(w.Commit().code(), StatusCode::kInvalidArgument);  // nothing left to commit

  EXPECT_EQ(GetOne(*env, alpha, "new"), std::nullopt);
  EXPECT_EQ(GetOne(*env, alpha, "kept"), "old");
}

TEST(Engine, DestroyingAnUncommittedWriteTransactionAborts) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  ASSERT_OK(PutOne(*env, alpha, "kept", "old"));
  {
    WriteTransaction w;
    ASSERT_OK(env->BeginWrite(&w));
    ASSERT_OK(w.Put(alpha, std::string("new"), std::string("x")));
    ASSERT_OK(w.Put(alpha, std::string("kept"), std::string("changed")));
  }
  EXPECT_EQ(GetOne(*env, alpha, "new"), std::nullopt);
  EXPECT_EQ(GetOne(*env, alpha, "kept"), "old");
  // The writer lock was released: another write transaction can start and commit.
  ASSERT_OK(PutOne(*env, alpha, "after", "y"));
  EXPECT_EQ(GetOne(*env, alpha, "after"), "y");
}

TEST(Engine, UpdateBodyFailureWritesNothing) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  Status s = env->Update([&](WriteTransaction& txn) {
    CELLAR_RETURN_IF_ERROR(txn.Put(alpha, std::string("k"), std::string("v")));
    return Status::InvalidArgument("body gives up");
  });
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "body gives up");
  EXPECT_EQ(GetOne(*env, alpha, "k"), std::nullopt);
}

TEST(Engine, ReadTransactionSeesASnapshot) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  ASSERT_OK(PutOne(*env, alpha, "a", "before"));

  ReadTransaction snapshot;
  ASSERT_OK(env->BeginRead(&snapshot));
  MappedBytes held;
  ASSERT_OK(snapshot.Get(alpha, std::string("a"), &held));

  // Commits after the snapshot began: a new key, a replaced value, a deletion, a cleared table.
  ASSERT_OK(PutOne(*env, beta, "b", "1"));
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    CELLAR_RETURN_IF_ERROR(txn.Put(alpha, std::string("new"), std::string("x")));
    return txn.Put(alpha, std::string("a"), std::string("after"));
  }));

  EXPECT_EQ(GetIn(snapshot, alpha, "new"), std::nullopt);
  EXPECT_EQ(GetIn(snapshot, alpha, "a"), "before");
  EXPECT_EQ(held.bytes().ToString(), "before");  // views of the snapshot stay valid
  uint64_t n = 0;
  ASSERT_OK(snapshot.Count(beta, &n));
  EXPECT_EQ(n, 0u);

  ASSERT_OK(
      env->Update([&](WriteTransaction& txn) { return txn.Delete(alpha, std::string("a")); }));
  EXPECT_EQ(GetIn(snapshot, alpha, "a"), "before");

  // A read that begins now sees everything committed.
  EXPECT_EQ(GetOne(*env, alpha, "a"), std::nullopt);
  EXPECT_EQ(GetOne(*env, alpha, "new"), "x");
  EXPECT_EQ(GetOne(*env, beta, "b"), "1");
  snapshot.Close();
  EXPECT_FALSE(snapshot.active());
}

TEST(Engine, NotFoundIsAnOrdinaryResult) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  ASSERT_OK(PutOne(*env, alpha, "present", "v"));

  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));
  MappedBytes v;
  Status s = r.Get(alpha, std::string("absent"), &v);
  EXPECT_TRUE(s.IsNotFound());
  EXPECT_FALSE(s.ok());
  EXPECT_FALSE(s.IsCorruption());
  EXPECT_EQ(s.message(), "alpha key 'absent'");
  // The transaction is still usable after a miss.
  ASSERT_OK(r.Get(alpha, std::string("present"), &v));
  EXPECT_EQ(v.bytes().ToString(), "v");
  r.Close();

  Status del =
      env->Update([&](WriteTransaction& txn) { return txn.Delete(alpha, std::string("absent")); });
  EXPECT_TRUE(del.IsNotFound()) << del.ToString();

  Table t;
  EXPECT_TRUE(env->GetTable("gamma", &t).IsNotFound());
  EXPECT_FALSE(t.valid());
}

TEST(Engine, WhereNamesTableAndKey) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  EXPECT_EQ(Transaction::Where(alpha, std::string("building")), "alpha key 'building'");
  const std::string binary("\x00\x00\x00\x03\x00\x00\x00\x00\x00\x00\x00\x01", 12);
  EXPECT_EQ(Transaction::Where(beta, binary), "beta key 00000003.00000000.00000001");
  EXPECT_EQ(LmdbError("mdb_put", MDB_MAP_FULL), "mdb_put: MDB_MAP_FULL");
}

TEST(Engine, TransactionsAreMoveOnlyHandles) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  EnvOptions o = TestOptions();
  o.initial_map_bytes = 64 << 10;  // so that the last Update below must grow the map
  ASSERT_OK(OpenTestEnv(dir.path(), o, &env, &alpha, &beta));

  WriteTransaction w1;
  EXPECT_FALSE(w1.active());
  ASSERT_OK(env->BeginWrite(&w1));
  WriteTransaction w2(std::move(w1));
  EXPECT_FALSE(w1.active());
  EXPECT_TRUE(w2.active());
  ASSERT_OK(w2.Put(alpha, std::string("k"), std::string("moved")));
  EXPECT_EQ(w1.Commit().code(), StatusCode::kInvalidArgument);
  WriteTransaction w3;
  w3 = std::move(w2);
  EXPECT_FALSE(w2.active());
  ASSERT_TRUE(w3.active());
  EXPECT_EQ(GetIn(w3, alpha, "k"), "moved");
  ASSERT_OK(w3.Commit());
  EXPECT_EQ(GetOne(*env, alpha, "k"), "moved");

  // Move-assigning onto an active read transaction ends the overwritten snapshot.
  ReadTransaction old_snapshot;
  ASSERT_OK(env->BeginRead(&old_snapshot));
  ASSERT_OK(PutOne(*env, alpha, "k", "newer"));
  ReadTransaction new_snapshot;
  ASSERT_OK(env->BeginRead(&new_snapshot));
  EXPECT_EQ(GetIn(old_snapshot, alpha, "k"), "moved");
  old_snapshot = std::move(new_snapshot);
  EXPECT_FALSE(new_snapshot.active());
  ASSERT_TRUE(old_snapshot.active());
  EXPECT_EQ(GetIn(old_snapshot, alpha, "k"), "newer");
  ReadTransaction moved(std::move(old_snapshot));
  EXPECT_FALSE(old_snapshot.active());
  EXPECT_EQ(GetIn(moved, alpha, "k"), "newer");
  moved.Close();

  // Every transaction of this process is now closed; had the overwritten snapshot leaked, the map
  // could not grow (Grow refuses while this process has open transactions).
  const int growths = env->growths();
  ASSERT_OK(WriteHalfAMegabyte(*env, beta));
  EXPECT_GT(env->growths(), growths);
}

TEST(Engine, UpdateRefusesToGrowWhileThisProcessHoldsATransaction) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTinyMapEnv(dir.path(), &env, &alpha, &beta));
  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));
  Status s = WriteHalfAMegabyte(*env, beta);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_NE(s.message().find("transaction(s) of this process are open"), std::string::npos)
      << s.message();
  EXPECT_EQ(env->growths(), 0);
  r.Close();
  EXPECT_EQ(GetOne(*env, beta, KeyFor(0)), std::nullopt);
}

// Another thread's read transaction is waited for: the map grows once it has ended, and the
// reader saw its snapshot whole meanwhile.
TEST(Engine, UpdateGrowsOnceAnotherThreadsTransactionEnds) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTinyMapEnv(dir.path(), &env, &alpha, &beta));
  std::atomic<bool> reading{false}, reader_done{false};
  std::thread reader([&] {
    ReadTransaction r;
    if (!env->BeginRead(&r).ok()) return;
    reading = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    MappedBytes v;
    EXPECT_TRUE(r.Get(beta, KeyFor(0), &v).IsNotFound());  // the snapshot before the writes
    reader_done = true;
    r.Close();
  });
  while (!reading) std::this_thread::yield();
  ASSERT_OK(WriteHalfAMegabyte(*env, beta));
  EXPECT_TRUE(reader_done);  // the growth waited for the reader
  reader.join();
  EXPECT_GT(env->growths(), 0);
  EXPECT_EQ(GetOne(*env, beta, KeyFor(63)), ValueFor(63, 8192));
}

TEST(Engine, EndingATransactionWithAnOpenCursorStopsTheProcess) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  // The transactions begin in this process; only the forked child of each death test ends one,
  // and it stops before calling into LMDB.
  WriteTransaction w;
  ASSERT_OK(env->BeginWrite(&w));
  Cursor c;
  ASSERT_OK(w.OpenCursor(alpha, &c));
  EXPECT_DEATH((void)w.Commit(), "transaction committed with 1 open cursor");
  EXPECT_DEATH(w.Abort(), "transaction ended with 1 open cursor");
  c.Close();
  ASSERT_OK(w.Put(alpha, std::string("k"), std::string("v")));
  ASSERT_OK(w.Commit());
  EXPECT_EQ(GetOne(*env, alpha, "k"), "v");

  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));
  Cursor c1, c2;
  ASSERT_OK(r.OpenCursor(alpha, &c1));
  ASSERT_OK(r.OpenCursor(beta, &c2));
  EXPECT_DEATH(r.Close(), "transaction ended with 2 open cursor");
  c1.Close();
  EXPECT_DEATH(r.Close(), "transaction ended with 1 open cursor");
  c2.Close();
  r.Close();
}

// ---------------------------------------------------------------------------------------------
// Cursors, prefixes, Count, Clear

TEST(Engine, CursorSeeksAndSteps) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    for (const char* k : {"k07", "k01", "k09", "k05", "k03"}) {  // inserted out of order
      CELLAR_RETURN_IF_ERROR(txn.Put(alpha, std::string(k), std::string("v").append(k + 1)));
    }
    return txn.Put(beta, std::string("k04"), std::string("other table"));
  }));

  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));
  {
    Cursor c;
    EXPECT_FALSE(c.Valid());
    ASSERT_OK(r.OpenCursor(alpha, &c));
    EXPECT_FALSE(c.Valid());  // not positioned yet

    ASSERT_OK(c.Seek(std::string("k04")));  // between keys: the next one
    EXPECT_EQ(At(c), "k05");
    EXPECT_EQ(c.value().bytes().ToString(), "v05");
    ASSERT_OK(c.Next());
    EXPECT_EQ(At(c), "k07");
    ASSERT_OK(c.Prev());
    EXPECT_EQ(At(c), "k05");
    ASSERT_OK(c.Prev());
    EXPECT_EQ(At(c), "k03");
    ASSERT_OK(c.Prev());
    EXPECT_EQ(At(c), "k01");
    ASSERT_OK(c.Prev());  // before the first: invalid, still OK
    EXPECT_FALSE(c.Valid());

    ASSERT_OK(c.Seek(std::string("k05")));  // exact match
    EXPECT_EQ(At(c), "k05");
    ASSERT_OK(c.Seek(std::string("k0")));  // a prefix of every key sorts before them
    EXPECT_EQ(At(c), "k01");
    ASSERT_OK(c.Seek(std::string("k10")));  // past the last key
    EXPECT_FALSE(c.Valid());
    ASSERT_OK(c.Seek(std::string()));  // empty key: the first entry
    EXPECT_EQ(At(c), "k01");

    ASSERT_OK(c.SeekToLast());
    EXPECT_EQ(At(c), "k09");
    EXPECT_EQ(c.value().bytes().ToString(), "v09");
    ASSERT_OK(c.Prev());
    EXPECT_EQ(At(c), "k07");
    ASSERT_OK(c.SeekToLast());
    ASSERT_OK(c.Next());  // past the end
    EXPECT_FALSE(c.Valid());

    // Walking forward visits every key once, in order.
    std::vector<std::string> seen;
    for (Status s = c.SeekToFirst(); s.ok() && c.Valid(); s = c.Next()) seen.push_back(At(c));
    EXPECT_EQ(seen, (std::vector<std::string>{"k01", "k03", "k05", "k07", "k09"}));

    // A moved cursor keeps its position; the source is empty.
    ASSERT_OK(c.Seek(std::string("k03")));
    Cursor moved(std::move(c));
    EXPECT_FALSE(c.Valid());
    EXPECT_EQ(At(moved), "k03");
    ASSERT_OK(moved.Next());
    EXPECT_EQ(At(moved), "k05");
    Cursor assigned;
    assigned = std::move(moved);
    EXPECT_FALSE(moved.Valid());
    ASSERT_OK(assigned.Prev());
    EXPECT_EQ(At(assigned), "k03");
    c.Close();  // closing an empty cursor is a no-op
  }
  {
    // An empty table: nothing to position on, and no error.
    ASSERT_OK(env->Update([&](WriteTransaction& txn) { return txn.Clear(beta); }));
    ReadTransaction r2;
    ASSERT_OK(env->BeginRead(&r2));
    Cursor c;
    ASSERT_OK(r2.OpenCursor(beta, &c));
    ASSERT_OK(c.SeekToFirst());
    EXPECT_FALSE(c.Valid());
    ASSERT_OK(c.SeekToLast());
    EXPECT_FALSE(c.Valid());
    ASSERT_OK(c.Seek(std::string("k")));
    EXPECT_FALSE(c.Valid());
  }
}

TEST(Engine, ForEachWithPrefixVisitsExactlyThePrefixInOrder) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  const std::vector<std::string> keys = {"a",
                                         "ab",
                                         "abc",
                                         "abd",
                                         "abz",
                                         "ac",
                                         "b",
                                         std::string("\xfe\xff", 2),
                                         std::string("\xff", 1),
                                         std::string("\xff\x00", 2),
                                         std::string("\xff\xff", 2),
                                         std::string("ab\x00", 3),
                                         std::string("aa\xff", 3)};
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    for (const std::string& k : keys) CELLAR_RETURN_IF_ERROR(txn.Put(alpha, k, "v:" + k));
    return Status::OK();
  }));
  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));

  auto visit = [&](const std::string& prefix, size_t stop_after = SIZE_MAX) {
    std::vector<std::string> seen;
    Status s = r.ForEachWithPrefix(alpha, prefix, [&](ByteView k, MappedBytes v, bool* stop) {
      EXPECT_EQ(v.bytes().ToString(), "v:" + k.ToString());
      seen.push_back(k.ToString());
      if (seen.size() >= stop_after) *stop = true;
      return Status::OK();
    });
    EXPECT_OK(s);
    return seen;
  };
  using Keys = std::vector<std::string>;
  EXPECT_EQ(visit("ab"), (Keys{"ab", std::string("ab\x00", 3), "abc", "abd", "abz"}));
  EXPECT_EQ(visit("abc"), (Keys{"abc"}));
  EXPECT_EQ(visit("abe"), (Keys{}));   // sorts between keys, matches none
  EXPECT_EQ(visit("abzz"), (Keys{}));  // longer than the key it would match
  EXPECT_EQ(visit("a"), (Keys{"a", std::string("aa\xff", 3), "ab", std::string("ab\x00", 3), "abc",
                              "abd", "abz", "ac"}));
  EXPECT_EQ(visit(std::string("\xff", 1)),
            (Keys{std::string("\xff", 1), std::string("\xff\x00", 2), std::string("\xff\xff", 2)}));
  EXPECT_EQ(visit("c"), (Keys{}));  // between "b" and the 0xfe keys
  EXPECT_EQ(visit("ab", 2), (Keys{"ab", std::string("ab\x00", 3)}));  // *stop ends the walk
  // The empty prefix is every key, in byte order.
  Keys sorted = keys;
  std::sort(sorted.begin(), sorted.end(), [](const std::string& x, const std::string& y) {
    const int c = std::memcmp(x.data(), y.data(), std::min(x.size(), y.size()));
    return c != 0 ? c < 0 : x.size() < y.size();
  });
  EXPECT_EQ(visit(""), sorted);

  // A callback's failure ends the walk and is returned as is.
  int calls = 0;
  Status s = r.ForEachWithPrefix(alpha, std::string("ab"), [&](ByteView, MappedBytes, bool*) {
    ++calls;
    return Status::Corruption("stop here");
  });
  EXPECT_TRUE(s.IsCorruption());
  EXPECT_EQ(s.message(), "stop here");
  EXPECT_EQ(calls, 1);
}

TEST(Engine, CountAndClear) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  auto count = [&](const Table& t) {
    ReadTransaction r;
    EXPECT_OK(env->BeginRead(&r));
    uint64_t n = UINT64_MAX;
    EXPECT_OK(r.Count(t, &n));
    return n;
  };
  EXPECT_EQ(count(alpha), 0u);
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    for (int i = 0; i < 1000; ++i)
      CELLAR_RETURN_IF_ERROR(txn.Put(alpha, KeyFor(i), ValueFor(i, 40)));
    for (int i = 0; i < 7; ++i) CELLAR_RETURN_IF_ERROR(txn.Put(beta, KeyFor(i), ValueFor(i, 5000)));
    return Status::OK();
  }));
  EXPECT_EQ(count(alpha), 1000u);
  EXPECT_EQ(count(beta), 7u);
  // Replacing does not add an entry; deleting removes one.
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    CELLAR_RETURN_IF_ERROR(txn.Put(alpha, KeyFor(3), std::string("replaced")));
    return txn.Delete(alpha, KeyFor(4));
  }));
  EXPECT_EQ(count(alpha), 999u);

  // Count inside a write transaction reflects its own writes.
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    CELLAR_RETURN_IF_ERROR(txn.Clear(alpha));
    uint64_t n = UINT64_MAX;
    CELLAR_RETURN_IF_ERROR(txn.Count(alpha, &n));
    EXPECT_EQ(n, 0u);
    return Status::OK();
  }));
  EXPECT_EQ(count(alpha), 0u);
  EXPECT_EQ(count(beta), 7u);  // the other table is untouched
  EXPECT_EQ(GetOne(*env, alpha, KeyFor(0)), std::nullopt);
  EXPECT_EQ(GetOne(*env, beta, KeyFor(6)), ValueFor(6, 5000));

  // A cleared table is still usable.
  ASSERT_OK(PutOne(*env, alpha, "again", "1"));
  EXPECT_EQ(count(alpha), 1u);
}

// ---------------------------------------------------------------------------------------------
// Opening

TEST(Engine, OpenRefusesWhatIsNotADatabase) {
  TempDir dir;
  EnvOptions o = TestOptions();
  o.create_if_missing = false;
  std::unique_ptr<Environment> env;

  Status s = Environment::Open(dir.Sub("missing"), o, &env);
  EXPECT_EQ(s.code(), StatusCode::kIOError) << s.ToString();
  EXPECT_NE(s.message().find(dir.Sub("missing")), std::string::npos) << s.message();
  EXPECT_FALSE(PathExists(dir.Sub("missing")));

  s = Environment::Open(dir.path(), o, &env);  // a directory without data.mdb
  EXPECT_EQ(s.code(), StatusCode::kIOError) << s.ToString();
  EXPECT_NE(s.message().find(dir.path()), std::string::npos) << s.message();
  EXPECT_FALSE(PathExists(dir.Sub("data.mdb")));

  { std::ofstream(dir.Sub("file")) << "not a directory"; }
  s = Environment::Open(dir.Sub("file"), o, &env);
  EXPECT_EQ(s.code(), StatusCode::kIOError) << s.ToString();

  // A data.mdb that is not an LMDB file.
  std::filesystem::create_directory(dir.Sub("garbage"));
  { std::ofstream(dir.Sub("garbage/data.mdb")) << std::string(8192, 'g'); }
  s = Environment::Open(dir.Sub("garbage"), o, &env);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not a Cellar database"), std::string::npos) << s.ToString();
  EXPECT_EQ(ReadFileBytes(dir.Sub("garbage/data.mdb")), std::string(8192, 'g'));
  EXPECT_EQ(env, nullptr);
}

TEST(Engine, ReadOnlyEnvironmentReadsButRefusesWrites) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  ASSERT_OK(PutOne(*env, alpha, "k", "v"));
  env.reset();

  EnvOptions o = TestOptions();
  o.create_if_missing = false;
  o.read_only = true;
  ASSERT_OK(OpenTestEnv(dir.path(), o, &env, &alpha, &beta));
  EXPECT_TRUE(env->read_only());
  EXPECT_EQ(GetOne(*env, alpha, "k"), "v");
  WriteTransaction w;
  EXPECT_EQ(env->BeginWrite(&w).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(PutOne(*env, alpha, "k", "w").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(GetOne(*env, alpha, "k"), "v");

  // A table the database does not have cannot be created read-only.
  env.reset();
  o.tables = {"alpha", "gamma"};
  Status s = Environment::Open(dir.path(), o, &env);
  EXPECT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_NE(s.message().find("gamma"), std::string::npos) << s.message();
}

// ---------------------------------------------------------------------------------------------
// Map growth

TEST(Engine, UpdateGrowsATinyMapToTensOfMegabytes) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  EnvOptions o = TestOptions();
  o.initial_map_bytes = 64 << 10;
  ASSERT_OK(OpenTestEnv(dir.path(), o, &env, &alpha, &beta));
  const uint64_t initial_map = env->map_bytes();
  EXPECT_LT(initial_map, uint64_t(1) << 20);

  // 10 transactions of 64 values, most of 64 KiB (overflow pages), some small (leaf pages):
  // about 38 MiB in all.
  constexpr int kBatches = 10, kPerBatch = 64;
  auto size_of = [](int i) { return i % 5 == 0 ? size_t(100 + i % 300) : size_t(65536 + i % 13); };
  uint64_t total = 0;
  int calls = 0;
  for (int b = 0; b < kBatches; ++b) {
    ASSERT_OK(env->Update([&](WriteTransaction& txn) {
      ++calls;
      for (int i = b * kPerBatch; i < (b + 1) * kPerBatch; ++i) {
        CELLAR_RETURN_IF_ERROR(txn.Put(alpha, KeyFor(i), ValueFor(i, size_of(i))));
      }
      return Status::OK();
    }));
  }
  for (int i = 0; i < kBatches * kPerBatch; ++i) total += size_of(i);
  EXPECT_GT(total, uint64_t(30) << 20);
  EXPECT_GT(env->growths(), 0);
  EXPECT_GT(env->map_bytes(), initial_map);
  EXPECT_GE(env->map_bytes(), total);
  // Every growth followed exactly one attempt that ran out of map.
  EXPECT_EQ(calls, kBatches + env->growths());
  EXPECT_GE(env->FileBytes(), total);

  auto check_all = [&](Environment& e) {
    ReadTransaction r;
    ASSERT_OK(e.BeginRead(&r));
    uint64_t n = 0;
    ASSERT_OK(r.Count(alpha, &n));
    EXPECT_EQ(n, uint64_t(kBatches * kPerBatch));
    for (int i = 0; i < kBatches * kPerBatch; ++i) {
      MappedBytes v;
      ASSERT_OK(r.Get(alpha, KeyFor(i), &v));
      ASSERT_EQ(v.bytes(), ByteView(ValueFor(i, size_of(i)))) << "key " << KeyFor(i);
    }
  };
  check_all(*env);
  env.reset();
  o.initial_map_bytes = 64 << 10;  // the existing file decides the map size on reopen
  ASSERT_OK(OpenTestEnv(dir.path(), o, &env, &alpha, &beta));
  EXPECT_GE(env->map_bytes(), total);
  check_all(*env);
}

TEST(Engine, BeginWriteDoesNotGrowAndReportsMapFull) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTinyMapEnv(dir.path(), &env, &alpha, &beta));
  {
    WriteTransaction w;
    ASSERT_OK(env->BeginWrite(&w));
    EXPECT_FALSE(w.map_full());
    Status s = w.Put(alpha, std::string("big"), ValueFor(1, 1 << 20));
    EXPECT_TRUE(s.IsNoSpace()) << s.ToString();
    EXPECT_NE(s.message().find("mdb_put: MDB_MAP_FULL"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("alpha key 'big'"), std::string::npos) << s.message();
    EXPECT_TRUE(w.map_full());
  }
  EXPECT_EQ(env->growths(), 0);
  EXPECT_EQ(GetOne(*env, alpha, "big"), std::nullopt);
  // Update grows where BeginWrite would not.
  ASSERT_OK(PutOne(*env, alpha, "big", ValueFor(1, 1 << 20)));
  EXPECT_GT(env->growths(), 0);
  EXPECT_EQ(GetOne(*env, alpha, "big"), ValueFor(1, 1 << 20));
}

// A transaction begun with room for 32 MiB takes 32 MiB of writes without running out of map:
// the map was grown before it began, not during it.
TEST(Engine, BeginWriteWithRoomGrowsTheMapFirst) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTinyMapEnv(dir.path(), &env, &alpha, &beta));
  const uint64_t initial_map = env->map_bytes();
  constexpr uint64_t kAdded = uint64_t(32) << 20;
  ASSERT_LT(initial_map, kAdded);
  WriteTransaction w;
  uint64_t room = 0;
  ASSERT_OK(env->BeginWriteWithRoom(kAdded, &w, &room));
  EXPECT_EQ(room, kAdded);
  EXPECT_GT(env->growths(), 0);
  EXPECT_GE(env->map_bytes(), kAdded + kWriteMapHeadroom);
  constexpr int kValues = 32;  // 1 MiB each, less their overflow pages' headers
  for (int i = 0; i < kValues; ++i) {
    ASSERT_OK(w.Put(alpha, KeyFor(i), ValueFor(i, (1 << 20) - 4096)));
  }
  EXPECT_FALSE(w.map_full());
  ASSERT_OK(env->CommitWrite(&w));
  EXPECT_FALSE(w.active());
  for (int i = 0; i < kValues; i += 7) {
    EXPECT_EQ(GetOne(*env, alpha, KeyFor(i)), ValueFor(i, (1 << 20) - 4096));
  }
}

// At max_map_bytes the map cannot grow: the room is half of what the map has left, and a writer
// that keeps within it commits.
TEST(Engine, BeginWriteWithRoomAtTheSizeLimitGivesHalfWhatIsLeft) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  EnvOptions o = TestOptions();
  o.initial_map_bytes = 4 << 20;
  o.max_map_bytes = 4 << 20;
  ASSERT_OK(OpenTestEnv(dir.path(), o, &env, &alpha, &beta));
  ASSERT_OK(WriteHalfAMegabyte(*env, alpha));
  WriteTransaction w;
  uint64_t room = 0;
  ASSERT_OK(env->BeginWriteWithRoom(uint64_t(64) << 20, &w, &room));
  EXPECT_EQ(env->growths(), 0);
  EXPECT_GT(room, uint64_t(1) << 20);
  EXPECT_LT(room, uint64_t(2) << 20);
  const int values = int(room / 8192) - 1;  // each value takes two overflow pages
  for (int i = 0; i < values; ++i) ASSERT_OK(w.Put(beta, KeyFor(i), ValueFor(i, 8000)));
  ASSERT_OK(env->CommitWrite(&w));
  EXPECT_EQ(GetOne(*env, beta, KeyFor(values - 1)), ValueFor(values - 1, 8000));
}

TEST(Engine, UpdatePastMaxMapBytesFailsAndKeepsTheLastCommit) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  EnvOptions o = TestOptions();
  o.initial_map_bytes = 64 << 10;
  o.max_map_bytes = 1 << 20;
  ASSERT_OK(OpenTestEnv(dir.path(), o, &env, &alpha, &beta));

  // The last state that fits: 20 values of 10 KiB.
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    for (int i = 0; i < 20; ++i)
      CELLAR_RETURN_IF_ERROR(txn.Put(alpha, KeyFor(i), ValueFor(i, 10240)));
    return Status::OK();
  }));
  // Then a transaction that changes it and needs about 2 MiB.
  Status s = env->Update([&](WriteTransaction& txn) {
    CELLAR_RETURN_IF_ERROR(txn.Put(alpha, KeyFor(0), std::string("changed")));
    CELLAR_RETURN_IF_ERROR(txn.Delete(alpha, KeyFor(1)));
    for (int i = 100; i < 200; ++i) {
      CELLAR_RETURN_IF_ERROR(txn.Put(alpha, KeyFor(i), ValueFor(i, 20480)));
    }
    return Status::OK();
  });
  ASSERT_TRUE(s.IsNoSpace()) << s.ToString();
  EXPECT_NE(s.message().find(dir.path()), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("size limit"), std::string::npos) << s.message();
  EXPECT_LE(env->map_bytes(), o.max_map_bytes);

  auto check_last_commit = [&](Environment& e) {
    ReadTransaction r;
    ASSERT_OK(e.BeginRead(&r));
    uint64_t n = 0;
    ASSERT_OK(r.Count(alpha, &n));
    EXPECT_EQ(n, 20u);
    for (int i = 0; i < 20; ++i) EXPECT_EQ(GetIn(r, alpha, KeyFor(i)), ValueFor(i, 10240));
    EXPECT_EQ(GetIn(r, alpha, KeyFor(100)), std::nullopt);
  };
  check_last_commit(*env);
  env.reset();
  ASSERT_OK(OpenTestEnv(dir.path(), o, &env, &alpha, &beta));
  check_last_commit(*env);
  // The environment is still usable for writes that fit.
  ASSERT_OK(PutOne(*env, beta, "small", "fits"));
  EXPECT_EQ(GetOne(*env, beta, "small"), "fits");
}

// ---------------------------------------------------------------------------------------------
// Views

TEST(Engine, GetReturnsAViewIntoTheMapWithoutCopying) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  const std::string small = ValueFor(7, 100), large = ValueFor(8, 50000);
  ASSERT_OK(PutOne(*env, alpha, "small", small));
  ASSERT_OK(PutOne(*env, alpha, "large", large));

  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));
  for (const auto& [key, value] : {std::pair{"small", &small}, std::pair{"large", &large}}) {
    MappedBytes a, b;
    ASSERT_OK(r.Get(alpha, std::string(key), &a));
    ASSERT_OK(r.Get(alpha, std::string(key), &b));
    EXPECT_EQ(a.bytes(), ByteView(*value));
    EXPECT_EQ(a.size(), value->size());
    EXPECT_EQ(a.data(), b.data()) << key << ": two Gets in one transaction, two places";
    const uint8_t* mine = reinterpret_cast<const uint8_t*>(value->data());
    EXPECT_TRUE(a.data() + a.size() <= mine || a.data() >= mine + value->size());
    EXPECT_TRUE(InsideMappingOf(a.data(), a.size(), dir.Sub("data.mdb")))
        << key << " does not point into the memory map of data.mdb";
  }
}

TEST(Engine, MappedArrayChecksSizeAndAlignment) {
  alignas(8) uint64_t words[4] = {1, 2, 3, 4};
  const auto* bytes = reinterpret_cast<const uint8_t*>(words);

  MappedArray<uint64_t> a;
  ASSERT_TRUE(MappedArray<uint64_t>::FromBytes(ByteView(bytes, 32), &a));
  EXPECT_EQ(a.size(), 4u);
  EXPECT_EQ(a.data(), words);
  EXPECT_EQ(a[3], 4u);
  uint64_t sum = 0;
  for (uint64_t w : a) sum += w;
  EXPECT_EQ(sum, 10u);
  ASSERT_TRUE(MappedArray<uint64_t>::FromBytes(ByteView(bytes + 8, 16), &a));
  EXPECT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0], 2u);
  ASSERT_TRUE(MappedArray<uint64_t>::FromBytes(ByteView(bytes, 0), &a));
  EXPECT_TRUE(a.empty());

  // A failed FromBytes leaves the array empty, even one that held a view before.
  MappedArray<uint64_t> b;
  ASSERT_TRUE(MappedArray<uint64_t>::FromBytes(ByteView(bytes, 32), &b));
  EXPECT_FALSE(MappedArray<uint64_t>::FromBytes(ByteView(bytes, 12), &b));  // 1.5 items
  EXPECT_TRUE(b.empty());
  EXPECT_EQ(b.data(), nullptr);
  for (size_t offset = 1; offset < 8; ++offset) {  // every misalignment of an 8-byte type
    ASSERT_TRUE(MappedArray<uint64_t>::FromBytes(ByteView(bytes, 32), &b));
    EXPECT_FALSE(MappedArray<uint64_t>::FromBytes(ByteView(bytes + offset, 16), &b)) << offset;
    EXPECT_TRUE(b.empty()) << offset;
  }
  // Alignment is T's, not 8: a 4-byte type accepts a 4-aligned view.
  MappedArray<uint32_t> c;
  EXPECT_TRUE(MappedArray<uint32_t>::FromBytes(ByteView(bytes + 4, 8), &c));
  EXPECT_EQ(c.size(), 2u);
  EXPECT_FALSE(MappedArray<uint32_t>::FromBytes(ByteView(bytes + 2, 8), &c));
  EXPECT_FALSE(MappedArray<uint32_t>::FromBytes(ByteView(bytes + 4, 7), &c));
}

TEST(Engine, LargeValuesAreEightByteAlignedAfterTheRecordHeader) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  // Values above 4 KiB live in overflow pages; put small entries around them so that their
  // placement is not trivially the first page.
  const std::vector<size_t> sizes = {4104, 5000, 8192, 12296, 65536, 100000, 1 << 20};
  const RecordExpectation expect{77, 1, 1, "test"};
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    for (size_t i = 0; i < sizes.size(); ++i) {
      CELLAR_RETURN_IF_ERROR(txn.Put(alpha, KeyFor(i).append("s"), ValueFor(i, 3 + i)));
      CELLAR_RETURN_IF_ERROR(
          txn.PutRecord(alpha, KeyFor(i), 77, 1, Codec::kRaw, ValueFor(100 + i, sizes[i])));
    }
    return Status::OK();
  }));
  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));
  for (size_t i = 0; i < sizes.size(); ++i) {
    MappedBytes raw;
    ASSERT_OK(r.Get(alpha, KeyFor(i), &raw));
    ASSERT_EQ(raw.size(), kRecordHeaderSize + sizes[i]);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(raw.data() + kRecordHeaderSize) % 8, 0u)
        << "payload of " << sizes[i] << " bytes";
    DecodeScratch scratch;
    ByteView payload;
    ASSERT_OK(r.GetRecord(alpha, KeyFor(i), expect, &scratch, &payload));
    EXPECT_EQ(payload.data(), raw.data() + kRecordHeaderSize);  // raw records are read in place
    EXPECT_TRUE(scratch.empty());
    EXPECT_EQ(payload, ByteView(ValueFor(100 + i, sizes[i])));
    if (sizes[i] % 8 == 0) {
      MappedArray<uint64_t> words;
      EXPECT_TRUE(MappedArray<uint64_t>::FromBytes(payload, &words)) << sizes[i];
      EXPECT_EQ(words.size(), sizes[i] / 8);
    }
  }
}

// A payload given in parts is stored as the same bytes as the parts joined (header, checksum and
// all), whatever the parts' sizes, empty ones included.
TEST(Engine, RawRecordInPartsIsTheRecordOfThePartsJoined) {
  TempDir dir;
  std::unique_ptr<Environment> env;
  Table alpha, beta;
  ASSERT_OK(OpenTestEnv(dir.path(), TestOptions(), &env, &alpha, &beta));
  const std::string a = ValueFor(1, 32), b = ValueFor(2, 100000), empty;
  ASSERT_OK(env->Update([&](WriteTransaction& txn) {
    CELLAR_RETURN_IF_ERROR(txn.PutRecord(alpha, KeyFor(0), 77, 3, Codec::kRaw, a + b));
    CELLAR_RETURN_IF_ERROR(txn.PutRawRecord(alpha, KeyFor(1), 77, 3, {a, empty, b}));
    return txn.PutRawRecord(alpha, KeyFor(2), 77, 3, {empty});
  }));
  ReadTransaction r;
  ASSERT_OK(env->BeginRead(&r));
  MappedBytes joined, parts, none;
  ASSERT_OK(r.Get(alpha, KeyFor(0), &joined));
  ASSERT_OK(r.Get(alpha, KeyFor(1), &parts));
  EXPECT_EQ(joined.bytes(), parts.bytes());
  DecodeScratch scratch;
  ByteView payload;
  ASSERT_OK(r.GetRecord(alpha, KeyFor(1), RecordExpectation{77, 3, 3, "test"}, &scratch, &payload));
  EXPECT_EQ(payload, ByteView(a + b));
  ASSERT_OK(r.GetRecord(alpha, KeyFor(2), RecordExpectation{77, 3, 3, "test"}, &scratch, &payload));
  EXPECT_TRUE(payload.empty());
}

}  // namespace
}  // namespace cellar
