// Environment: one LMDB database directory with a fixed set of named tables.
//
// The environment sizes LMDB's memory map itself: it starts small, and when a write transaction
// runs out of map (MDB_MAP_FULL) Update() aborts it, grows the map and runs the transaction again,
// so nobody ever chooses a map size. The only ceiling is EnvOptions::max_map_bytes.
//
// Transactions are move-only handles. A write transaction that is never committed is aborted by
// its destructor. A cursor cannot outlive its transaction: committing, aborting or destroying a
// transaction that still has open cursors is a programming error and stops the process.
//
// Thread safety: an Environment may be shared by threads. A transaction and its cursors belong to
// the thread that began it. At most one write transaction exists at a time (LMDB's rule); read
// transactions may run beside it, in this process or in others. When Update must grow the map
// while other threads of this process hold transactions, it waits for them to end (and holds
// back new ones meanwhile), since LMDB can only remap with no transaction open.
//
// The rule that keeps that wait from waiting on itself (docs/architecture.md, "No wait on
// itself"): a thread that holds a transaction never waits for another thread that may begin one
// or wait for one to end (a commit, a writer's queue). Such waits call CheckNoTransactionHeld,
// which stops the process when the rule is broken; a thread that holds a transaction and begins
// another is never held back by a growth (the growth waits for both to end).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/bytes.h"
#include "engine/mutex.h"
#include "engine/page_alias.h"
#include "engine/record.h"
#include "engine/status.h"

struct MDB_env;
struct MDB_txn;
struct MDB_cursor;

namespace cellar {

// How commits reach the disk. In every mode a killed process loses nothing that was committed
// (committed pages are in the kernel's page cache); the modes differ on a power loss or a kernel
// crash.
enum class SyncMode : uint8_t {
  kFull,      // every commit is flushed (fdatasync, then a synchronous write of the meta page)
              // before Commit() returns: durable
  kOrdered,   // every commit's pages are flushed before Commit() returns, and its meta page
              // (the pointer that makes it the database's state) with the next commit or on
              // close (LMDB's MDB_NOMETASYNC): a power loss can undo the last commit, never more,
              // and never leaves a meta page pointing at pages that did not reach the disk
  kPeriodic,  // commits are flushed at most every EnvOptions::sync_interval_seconds, and on
              // close: a power loss can undo the last few seconds of commits
  kNone,      // the operating system decides when commits reach the disk
};

// What a write_map environment reserves on disk past the pages in use before a write transaction
// (EnvOptions::write_map).
inline constexpr uint64_t kWriteMapHeadroom = uint64_t(256) << 20;

struct EnvOptions {
  bool create_if_missing = false;
  bool read_only = false;
  // Named tables to open (created when the environment is created or opened writable).
  std::vector<std::string> tables;
  uint64_t initial_map_bytes = uint64_t(64) << 20;
  // The map never grows past this; a write that needs more fails with a kNoSpace status.
  uint64_t max_map_bytes = uint64_t(1) << 40;
  SyncMode sync = SyncMode::kFull;
  double sync_interval_seconds = 5.0;  // kPeriodic
  // MDB_WRITEMAP: transactions write their pages straight into a writable memory map instead of
  // through pwrite. LMDB then ftruncates the file to the map size, which leaves a sparse file: a
  // page fault on a hole with the disk full would be SIGBUS. The environment therefore reserves
  // the disk blocks (posix_fallocate) of the pages in use and kWriteMapHeadroom beyond them
  // before every write transaction (more when told, Environment::ReserveForNextWrite), so a full
  // disk is a kNoSpace status before the transaction, never a signal, and the disk holds what is
  // written plus the headroom, not the whole map (a map is 1.5 times the file). The contract: a
  // write transaction adds at most that many bytes past the pages in use. A writable close trims
  // the file back to the pages in use (also one left long by a killed WRITEMAP job). Ignored when
  // read_only (LMDB maps read-only then).
  bool write_map = false;
  // MDB_NORDAHEAD: the memory map is advised MADV_RANDOM, so a page fault reads the page it needs
  // and not the disk's readahead window around it (8 MiB on this machine). For a job that asks
  // for its bulk reads ahead (Transaction::WillNeed) on a database larger than the page cache:
  // there the windows read around the B-tree pages that cursors and commits touch evict what
  // was asked for before its use. A job that reads records by faults alone should leave it off.
  bool no_readahead = false;
};

// Pages of one named table, from mdb_stat.
struct TableSpace {
  std::string name;
  uint64_t entries = 0;
  uint64_t branch_pages = 0, leaf_pages = 0, overflow_pages = 0;
  uint64_t pages() const { return branch_pages + leaf_pages + overflow_pages; }
};

// Where the bytes of the data file go, in one snapshot. Every page of the file is exactly one of:
// a meta page (LMDB keeps two), a page of a table's B+tree (branch, leaf or overflow; the named
// tables and the catalog that names them), a free page (listed in LMDB's freelist, reusable by
// later transactions once no reader can see it), a page of the freelist's own B+tree, or a page
// past the last one ever used (a WRITEMAP file is as long as its map until it is trimmed).
struct SpaceUsage {
  uint32_t page_bytes = 0;
  uint64_t file_bytes = 0;      // size of data.mdb
  uint64_t live_bytes = 0;      // (2 meta pages + catalog pages + every named table's pages) * page
  uint64_t free_bytes = 0;      // pages listed in the freelist * page
  uint64_t freelist_bytes = 0;  // pages of the freelist's B+tree * page
  uint64_t tail_bytes = 0;      // file bytes past the last page in use
  uint64_t map_bytes = 0;       // the memory map's size
  std::vector<TableSpace> tables;  // in EnvOptions::tables order
  // file_bytes / live_bytes: 1 for a file holding nothing but live pages.
  double ratio() const { return live_bytes ? double(file_bytes) / double(live_bytes) : 0.0; }
};

// A handle to one named table; cheap to copy, valid as long as its Environment.
class Table {
 public:
  Table() = default;
  const std::string& name() const { return *name_; }
  bool valid() const { return name_ != nullptr; }

 private:
  friend class Environment;
  friend class Transaction;
  friend class WriteTransaction;
  friend class Cursor;
  unsigned int dbi_ = 0;
  const std::string* name_ = nullptr;
};

class Environment;
class Cursor;

// What both kinds of transaction can do: read.
class Transaction {
 public:
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  bool active() const { return txn_ != nullptr; }

  // Looks `key` up. Returns NotFound when absent. *value is a view into the map (see bytes.h).
  Status Get(const Table& table, ByteView key, MappedBytes* value) const;

  // Get() followed by DecodeRecord(): checks framing and checksum and names table and key on
  // failure. For raw records *payload points into the map, for LZ4 records into *scratch.
  Status GetRecord(const Table& table, ByteView key, const RecordExpectation& expect,
                   DecodeScratch* scratch, ByteView* payload, uint16_t* version = nullptr) const;

  // Opens a cursor on `table` inside this transaction.
  Status OpenCursor(const Table& table, Cursor* cursor) const;

  // Number of entries in `table`.
  Status Count(const Table& table, uint64_t* entries) const;

  // Calls fn(key, value) for every entry whose key starts with `prefix`, in key order, until fn
  // returns a non-OK status (returned) or sets *stop.
  Status ForEachWithPrefix(
      const Table& table, ByteView prefix,
      const std::function<Status(ByteView key, MappedBytes value, bool* stop)>& fn) const;

  // Maps the tails values[i][skip..) of values this transaction gave (Get, ReserveRawRecord) one
  // after another into fresh address space (*alias, engine/page_alias.h): the same file pages, no
  // copy. A value LMDB keeps in an overflow run starts 16 bytes (its page header) into the run's
  // first page, so `skip` must make 16 + skip a whole number of pages, and each tail but the last
  // must be a whole number of pages. Writable only in a write transaction of a write_map
  // environment. Returns false and leaves *alias empty when the values cannot be aliased: a write
  // transaction without write_map (its values may be in pages of its own, not yet the file's), a
  // value not in an overflow run, tails that do not fit the pages, or a mapping the system
  // refused. The caller then copies instead.
  bool AliasPages(const ByteView* values, size_t n, size_t skip, bool writable,
                  PageAlias* alias) const;

  // Asks the system to read the file pages under `bytes`, a view this transaction gave, ahead of
  // their use (madvise MADV_WILLNEED): the reads are queued at once and the call does not wait
  // for them. A page of the map that is touched while absent is read by a fault, together with
  // the device's whole readahead window around it (8 MiB on this machine's disk); where the
  // database is larger than the page cache most of that window is evicted unused. Pages asked
  // for here are present (or being read) when touched, so their faults read nothing more. A
  // hint: for a view outside the memory map (a write transaction's own pages, allocated memory)
  // the system has nothing to read, and a refusal by the system changes nothing but speed.
  void WillNeed(ByteView bytes) const;

  // "impacts key 00000003.00000000.00000001": how messages name a record.
  static std::string Where(const Table& table, ByteView key);

 protected:
  Transaction() = default;
  Transaction(Environment* env, MDB_txn* txn) : env_(env), txn_(txn) {}
  Transaction(Transaction&& other) noexcept;
  ~Transaction();
  void MoveFrom(Transaction&& other) noexcept;
  void End(bool commit_failed_already);  // aborts when active
  void CheckNoCursors(const char* what) const;

  friend class Cursor;
  friend class Environment;
  Environment* env_ = nullptr;
  MDB_txn* txn_ = nullptr;
  mutable int live_cursors_ = 0;
  bool writes_ = false;  // a WriteTransaction
};

class ReadTransaction : public Transaction {
 public:
  ReadTransaction() = default;
  ReadTransaction(ReadTransaction&& other) noexcept : Transaction(std::move(other)) {}
  ReadTransaction& operator=(ReadTransaction&& other) noexcept {
    MoveFrom(std::move(other));
    return *this;
  }
  ~ReadTransaction() = default;
  // Ends the snapshot; every view obtained from it becomes invalid.
  void Close() { End(false); }

 private:
  friend class Environment;
  ReadTransaction(Environment* env, MDB_txn* txn) : Transaction(env, txn) {}
};

class WriteTransaction : public Transaction {
 public:
  WriteTransaction() { writes_ = true; }
  WriteTransaction(WriteTransaction&& other) noexcept
      : Transaction(std::move(other)), map_full_(other.map_full_) {
    writes_ = true;
  }
  WriteTransaction& operator=(WriteTransaction&& other) noexcept {
    MoveFrom(std::move(other));
    map_full_ = other.map_full_;
    return *this;
  }
  ~WriteTransaction() = default;  // aborts when not committed

  // Stores value under key, replacing what was there. Views obtained earlier in this transaction
  // may be invalid afterwards (LMDB's rule).
  Status Put(const Table& table, ByteView key, ByteView value);
  // Frames `payload` (EncodeRecord) and stores it.
  Status PutRecord(const Table& table, ByteView key, uint16_t type, uint16_t version, Codec codec,
                   ByteView payload);
  // Stores a raw record whose payload is `parts` laid end to end, framed in place in LMDB's page:
  // the parts are copied once, straight into the map's page.
  Status PutRawRecord(const Table& table, ByteView key, uint16_t type, uint16_t version,
                      std::initializer_list<ByteView> parts);
  // Reserves the value of a raw record of `payload_bytes` under key (LMDB's MDB_RESERVE) and
  // gives its space in *record, for the caller to write the payload in place and then frame it
  // (FinishReservedRecord, engine/record.h): the payload is never copied. The space is inside the
  // memory map's pages: with EnvOptions::write_map the file's (page cache), otherwise the pages
  // LMDB allocates for the transaction's writes. It is valid until this transaction's next write
  // or its end: the caller fills and frames it before writing anything else. A record reserved
  // and never framed must not be committed (its header is not valid).
  Status ReserveRawRecord(const Table& table, ByteView key, uint16_t type, uint16_t version,
                          size_t payload_bytes, ReservedRecord* record);
  // True when this transaction writes straight into the file's pages (EnvOptions::write_map):
  // then the space ReserveRawRecord gives is the memory map's own, stays where it is until the
  // commit, and may be aliased writable (AliasPages).
  bool WritesFilePages() const;
  // Removes key. Returns NotFound when it was absent.
  Status Delete(const Table& table, ByteView key);
  // Removes every entry of the table.
  Status Clear(const Table& table);

  // Makes every write of this transaction durable (per the SyncMode) and ends it. On failure
  // nothing of the transaction is in the database.
  Status Commit();
  void Abort() { End(false); }

  // True once a write failed because the map was full: Environment::Update then retries.
  bool map_full() const { return map_full_; }

 private:
  friend class Environment;
  WriteTransaction(Environment* env, MDB_txn* txn) : Transaction(env, txn) { writes_ = true; }
  Status Fail(const char* call, int rc, const Table* table, ByteView key);
  bool map_full_ = false;
};

// A position in one table. Views it returns follow the transaction's lifetime rule.
class Cursor {
 public:
  Cursor() = default;
  Cursor(Cursor&& other) noexcept;
  Cursor& operator=(Cursor&& other) noexcept;
  Cursor(const Cursor&) = delete;
  Cursor& operator=(const Cursor&) = delete;
  ~Cursor() { Close(); }

  // Positions on the first entry whose key is >= key.
  Status Seek(ByteView key);
  Status SeekToFirst();
  Status SeekToLast();
  Status Next();
  Status Prev();
  // False when the cursor ran past the last entry (or was never positioned).
  bool Valid() const { return valid_; }
  ByteView key() const { return key_; }
  MappedBytes value() const { return MappedBytes(value_); }
  void Close();

 private:
  friend class Transaction;
  Status Step(int op, ByteView key);
  const Transaction* txn_ = nullptr;
  Table table_;
  MDB_cursor* cursor_ = nullptr;
  bool valid_ = false;
  ByteView key_, value_;
};

class Environment {
 public:
  Environment(const Environment&) = delete;
  Environment& operator=(const Environment&) = delete;
  ~Environment();

  // Opens (or with create_if_missing, creates) the database directory `dir`. Clears reader slots
  // left by killed processes. Fails with kIOError and a message naming `dir` when it does not
  // exist or is not an LMDB environment.
  static Status Open(const std::string& dir, const EnvOptions& options,
                     std::unique_ptr<Environment>* env);

  // Returns the handle of a table named in EnvOptions::tables; NotFound otherwise.
  Status GetTable(std::string_view name, Table* table) const;

  Status BeginRead(ReadTransaction* txn);

  // A write transaction without automatic map growth: a write that overflows the map fails with
  // kNoSpace. Prefer Update().
  Status BeginWrite(WriteTransaction* txn);

  // Runs body in a write transaction and commits it. When the map fills up (during body or at
  // commit), the transaction is aborted, the map grown and body run again from the start.
  // REQUIRES: body derives its writes only from its inputs and the transaction (it may run more
  // than once), and the calling thread holds no other transaction on this environment (growing
  // the map then fails with InvalidArgument). Transactions of other threads are waited for.
  Status Update(const std::function<Status(WriteTransaction&)>& body);

  // A write transaction for a writer that streams records into it as they come, and so cannot
  // run it again the way Update does: it may add up to *room_bytes past the pages in use (beyond
  // kWriteMapHeadroom) without filling the map. That is `added_bytes`, the map grown first when it
  // has less room, and with write_map their disk blocks reserved; or, when the map has reached
  // max_map_bytes, half the room it has left. The writer commits (CommitWrite) before it has added
  // *room_bytes; a write past the map still fails, with kNoSpace.
  // REQUIRES: the calling thread holds no transaction on this environment.
  Status BeginWriteWithRoom(uint64_t added_bytes, WriteTransaction* txn, uint64_t* room_bytes);
  // Commits txn as Update commits its own: then syncs when the SyncMode says it is time; a full
  // disk is named with the space left.
  Status CommitWrite(WriteTransaction* txn);

  // Flushes every commit to disk now (whatever the SyncMode).
  Status Sync();

  // Takes an advisory lock (flock on the data file) that only one process at a time can hold, so
  // that two long jobs (two traces, say) never interleave their transactions. Fails with kBusy,
  // naming `job`, when another process holds it. Released when the Environment is destroyed or
  // the process ends, however it ends.
  Status LockForJob(const std::string& job);

  // write_map: the next write transaction (Update) may add up to `bytes` past the pages in use,
  // beyond kWriteMapHeadroom: their disk blocks are reserved before it begins. For a writer that
  // knows it is about to write a large record (a hall's photon map built in place).
  void ReserveForNextWrite(uint64_t bytes) { next_write_bytes_.store(bytes); }

  // Counts the pages of every table and of the freelist in one read snapshot (see SpaceUsage).
  Status MeasureSpace(SpaceUsage* usage);

  const std::string& path() const { return path_; }
  uint64_t map_bytes() const { return map_bytes_; }
  // Bytes of the data file on disk.
  uint64_t FileBytes() const;
  // Bytes the filesystem holding the database still has for this process (statvfs f_bavail);
  // UINT64_MAX when it cannot tell.
  uint64_t AvailableDiskBytes() const;
  // Number of map growths done by this handle (for tests and statistics).
  int growths() const { return growths_; }
  bool read_only() const { return options_.read_only; }
  bool write_map() const { return options_.write_map && !options_.read_only; }

 private:
  friend class Transaction;
  friend class WriteTransaction;
  Environment() = default;
  Status Grow();
  // REQUIRES: no transaction open in this process.
  Status GrowLocked() CELLAR_REQUIRES(txn_mu_);
  Status BeginCounted(unsigned flags, MDB_txn** txn);
  // WRITEMAP: makes the file as long as a map of map_bytes (a sparse tail, so that LMDB's own
  // ftruncate has nothing left to fail on) and reserves the blocks of the pages in use and the
  // headroom past them (ReserveBlocks).
  Status ReserveMap(uint64_t map_bytes);
  // WRITEMAP: reserves the disk blocks of the file's first min(bytes, map) bytes, so that no page
  // fault there can hit a hole. Called with LMDB's writer lock held (or before any writer runs).
  Status ReserveBlocks(uint64_t bytes);
  // (me_last_pgno + 1) * page: the bytes of the file's pages in use.
  uint64_t BytesInUse() const;
  // Cuts the data file back to the pages in use (only a WRITEMAP file has more), under LMDB's
  // writer lock so that no writer extends it meanwhile. Readers are safe (a snapshot never reaches
  // past the last page in use); a WRITEMAP writer of another process is not, which is why the
  // destructor does it only while holding the job lock. This process must not write through its map
  // afterwards.
  Status ShrinkToPagesInUse();
  Status Begin(unsigned flags, MDB_txn** txn);
  // After a commit: Sync() when SyncMode::kPeriodic's interval has passed.
  Status SyncIfDue();
  // s (kNoSpace from a write or commit) as the one line that names the full disk.
  Status NameFullDisk(const Status& s) const;
  // Counts a transaction that ended (committed, aborted or closed) and wakes a waiting Grow.
  void TransactionEnded();
  // Transactions of this environment open in the calling thread.
  int ThreadOpenTransactions() const;

  MDB_env* env_ = nullptr;
  std::string path_;
  EnvOptions options_;
  std::vector<std::unique_ptr<std::string>> table_names_;
  std::vector<Table> tables_;
  uint64_t map_bytes_ = 0;
  uint64_t reserved_bytes_ = 0;  // WRITEMAP: the file's first bytes whose blocks are reserved
  std::atomic<uint64_t> next_write_bytes_{0};  // ReserveForNextWrite
  int growths_ = 0;
  std::atomic<int> open_txns_{0};
  // Grow waits on txn_cv_ for open_txns_ to reach zero; while growing_, Begin waits.
  Mutex txn_mu_;
  CondVar txn_cv_;
  bool growing_ CELLAR_GUARDED_BY(txn_mu_) = false;
  int job_lock_fd_ = -1;
  bool unusable_ CELLAR_GUARDED_BY(txn_mu_) = false;  // a failed growth left no map (see Grow)
  double last_sync_seconds_ = 0;                      // steady clock, for kPeriodic
};

// "mdb_put: MDB_MAP_FULL: Environment mapsize limit reached": names the LMDB call and its error.
std::string LmdbError(const char* call, int rc);

// Transactions of any Environment open in the calling thread.
int TransactionsOpenInThisThread();

// Called before the calling thread waits for another thread that may begin a transaction or wait
// for one to end (a commit in flight, a writer's queue): when the calling thread holds a
// transaction, prints an internal error naming `wait` and stops the process, since a growth of the
// map in the awaited thread would wait for that transaction forever.
void CheckNoTransactionHeld(const char* wait);

}  // namespace cellar
