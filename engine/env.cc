#include "engine/env.h"

#include <fcntl.h>
#include <lmdb.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "base/check.h"

namespace cellar {
namespace {

// Below this much free space, a commit whose page write was cut short (EIO from LMDB) is taken for
// a full disk: a write cut short leaves the disk full, to within the blocks being allocated.
constexpr uint64_t kFullDiskBytes = uint64_t(64) << 20;

const char* LmdbCodeName(int rc) {
  switch (rc) {
    case MDB_KEYEXIST:
      return "MDB_KEYEXIST";
    case MDB_NOTFOUND:
      return "MDB_NOTFOUND";
    case MDB_PAGE_NOTFOUND:
      return "MDB_PAGE_NOTFOUND";
    case MDB_CORRUPTED:
      return "MDB_CORRUPTED";
    case MDB_PANIC:
      return "MDB_PANIC";
    case MDB_VERSION_MISMATCH:
      return "MDB_VERSION_MISMATCH";
    case MDB_INVALID:
      return "MDB_INVALID";
    case MDB_MAP_FULL:
      return "MDB_MAP_FULL";
    case MDB_DBS_FULL:
      return "MDB_DBS_FULL";
    case MDB_READERS_FULL:
      return "MDB_READERS_FULL";
    case MDB_TXN_FULL:
      return "MDB_TXN_FULL";
    case MDB_CURSOR_FULL:
      return "MDB_CURSOR_FULL";
    case MDB_PAGE_FULL:
      return "MDB_PAGE_FULL";
    case MDB_MAP_RESIZED:
      return "MDB_MAP_RESIZED";
    case MDB_INCOMPATIBLE:
      return "MDB_INCOMPATIBLE";
    case MDB_BAD_RSLOT:
      return "MDB_BAD_RSLOT";
    case MDB_BAD_TXN:
      return "MDB_BAD_TXN";
    case MDB_BAD_VALSIZE:
      return "MDB_BAD_VALSIZE";
    case MDB_BAD_DBI:
      return "MDB_BAD_DBI";
    default:
      return nullptr;
  }
}

// Maps an LMDB return code to our status codes; the message keeps the failing call.
Status FromLmdb(const char* call, int rc, const std::string& where) {
  std::string msg = LmdbError(call, rc);
  if (!where.empty()) msg = where + ": " + msg;
  switch (rc) {
    case MDB_NOTFOUND:
      return Status::NotFound(msg);
    case MDB_CORRUPTED:
    case MDB_PAGE_NOTFOUND:
    case MDB_INVALID:
    case MDB_PANIC:
      return Status::Corruption(msg);
    case MDB_VERSION_MISMATCH:
    case MDB_INCOMPATIBLE:
      return Status::VersionMismatch(msg);
    case MDB_MAP_FULL:
    case ENOSPC:
    case EDQUOT:
    case EFBIG:  // the file-size limit (RLIMIT_FSIZE) is a space limit too
      return Status::NoSpace(msg);
    case EAGAIN:
    case EBUSY:
      return Status::Busy(msg);
    case MDB_BAD_VALSIZE:
    case EINVAL:
      return Status::InvalidArgument(msg);
    default:
      return Status::IOError(msg);
  }
}

MDB_val ToVal(ByteView b) { return MDB_val{b.size(), const_cast<uint8_t*>(b.data())}; }
ByteView FromVal(const MDB_val& v) { return ByteView(v.mv_data, v.mv_size); }

uint64_t RoundUpToMiB(uint64_t n) {
  const uint64_t mib = uint64_t(1) << 20;
  return (n + mib - 1) / mib * mib;
}

}  // namespace

std::string LmdbError(const char* call, int rc) {
  std::string msg = call;
  msg += ": ";
  if (const char* name = LmdbCodeName(rc)) {
    msg += name;
  } else {
    msg += mdb_strerror(rc);
  }
  return msg;
}

std::string HexString(ByteView bytes, size_t group) {
  static const char kDigits[] = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < bytes.size(); ++i) {
    if (group && i && i % group == 0) s.push_back('.');
    s.push_back(kDigits[bytes[i] >> 4]);
    s.push_back(kDigits[bytes[i] & 15]);
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// Transaction

Transaction::Transaction(Transaction&& other) noexcept
    : env_(other.env_), txn_(other.txn_), live_cursors_(other.live_cursors_) {
  // Open cursors point at `other`; moving would leave them dangling.
  other.CheckNoCursors("transaction moved");
  other.txn_ = nullptr;
  other.env_ = nullptr;
  other.live_cursors_ = 0;
}

Transaction::~Transaction() { End(false); }

void Transaction::MoveFrom(Transaction&& other) noexcept {
  if (this == &other) return;
  other.CheckNoCursors("transaction moved");
  End(false);
  env_ = other.env_;
  txn_ = other.txn_;
  live_cursors_ = other.live_cursors_;
  other.txn_ = nullptr;
  other.env_ = nullptr;
  other.live_cursors_ = 0;
}

void Transaction::CheckNoCursors(const char* what) const {
  CELLAR_CHECK_EQ(live_cursors_, 0, "%s with %d open cursor(s)", what, live_cursors_);
}

void Transaction::End(bool /*commit_failed_already*/) {
  if (!txn_) return;
  CheckNoCursors("transaction ended");
  mdb_txn_abort(txn_);
  txn_ = nullptr;
  env_->TransactionEnded();
}

std::string Transaction::Where(const Table& table, ByteView key) {
  std::string s = table.valid() ? table.name() : std::string("?");
  s += " key ";
  // Keys are either text (meta, run) or big-endian numbers (room, room + sequence).
  bool printable = !key.empty();
  for (size_t i = 0; i < key.size(); ++i) printable &= key[i] >= 0x20 && key[i] < 0x7f;
  if (printable) {
    s.push_back('\'');
    s.append(reinterpret_cast<const char*>(key.data()), key.size());
    s.push_back('\'');
  } else {
    s += HexString(key, 4);
  }
  return s;
}

Status Transaction::Get(const Table& table, ByteView key, MappedBytes* value) const {
  MDB_val k = ToVal(key), v{};
  int rc = mdb_get(txn_, table.dbi_, &k, &v);
  if (rc == MDB_NOTFOUND) return Status::NotFound(Where(table, key));
  if (rc != 0) return FromLmdb("mdb_get", rc, Where(table, key));
  *value = MappedBytes(FromVal(v));
  return Status::OK();
}

Status Transaction::GetRecord(const Table& table, ByteView key, const RecordExpectation& expect,
                              DecodeScratch* scratch, ByteView* payload, uint16_t* version) const {
  MappedBytes raw;
  CELLAR_RETURN_IF_ERROR(Get(table, key, &raw));
  return DecodeRecord(raw.bytes(), expect, Where(table, key), scratch, payload, version);
}

Status Transaction::OpenCursor(const Table& table, Cursor* cursor) const {
  cursor->Close();
  MDB_cursor* c = nullptr;
  int rc = mdb_cursor_open(txn_, table.dbi_, &c);
  if (rc != 0) return FromLmdb("mdb_cursor_open", rc, table.name());
  cursor->txn_ = this;
  cursor->table_ = table;
  cursor->cursor_ = c;
  cursor->valid_ = false;
  live_cursors_++;
  return Status::OK();
}

Status Transaction::Count(const Table& table, uint64_t* entries) const {
  MDB_stat st;
  int rc = mdb_stat(txn_, table.dbi_, &st);
  if (rc != 0) return FromLmdb("mdb_stat", rc, table.name());
  *entries = st.ms_entries;
  return Status::OK();
}

Status Transaction::ForEachWithPrefix(
    const Table& table, ByteView prefix,
    const std::function<Status(ByteView key, MappedBytes value, bool* stop)>& fn) const {
  Cursor c;
  CELLAR_RETURN_IF_ERROR(OpenCursor(table, &c));
  CELLAR_RETURN_IF_ERROR(c.Seek(prefix));
  for (; c.Valid();) {
    ByteView k = c.key();
    if (k.size() < prefix.size() || !(k.substr(0, prefix.size()) == prefix)) break;
    bool stop = false;
    CELLAR_RETURN_IF_ERROR(fn(k, c.value(), &stop));
    if (stop) break;
    CELLAR_RETURN_IF_ERROR(c.Next());
  }
  return Status::OK();
}

// ---------------------------------------------------------------------------------------------
// WriteTransaction

Status WriteTransaction::Fail(const char* call, int rc, const Table* table, ByteView key) {
  if (rc == MDB_MAP_FULL) map_full_ = true;
  return FromLmdb(call, rc, table ? Where(*table, key) : env_->path());
}

Status WriteTransaction::Put(const Table& table, ByteView key, ByteView value) {
  MDB_val k = ToVal(key), v = ToVal(value);
  int rc = mdb_put(txn_, table.dbi_, &k, &v, 0);
  if (rc != 0) return Fail("mdb_put", rc, &table, key);
  return Status::OK();
}

Status WriteTransaction::PutRecord(const Table& table, ByteView key, uint16_t type,
                                   uint16_t version, Codec codec, ByteView payload) {
  if (codec == Codec::kRaw) return PutRawRecord(table, key, type, version, {payload});
  if (payload.size() > kMaxRecordRawSize) {
    return Status::InvalidArgument(Where(table, key) + ": a record of " +
                                   std::to_string(payload.size()) + " bytes exceeds the " +
                                   std::to_string(kMaxRecordRawSize) + "-byte record limit");
  }
  std::string framed;
  EncodeRecord(type, version, codec, payload, &framed);
  return Put(table, key, framed);
}

Status WriteTransaction::PutRawRecord(const Table& table, ByteView key, uint16_t type,
                                      uint16_t version, std::initializer_list<ByteView> parts) {
  size_t size = 0;
  for (ByteView part : parts) size += part.size();
  if (size > kMaxRecordRawSize) {
    return Status::InvalidArgument(Where(table, key) + ": a record of " + std::to_string(size) +
                                   " bytes exceeds the " + std::to_string(kMaxRecordRawSize) +
                                   "-byte record limit");
  }
  // One copy of the payload instead of two: it is framed in the page MDB_RESERVE hands back.
  MDB_val k = ToVal(key), v{kRecordHeaderSize + size, nullptr};
  int rc = mdb_put(txn_, table.dbi_, &k, &v, MDB_RESERVE);
  if (rc != 0) return Fail("mdb_put", rc, &table, key);
  EncodeRawRecordInto(type, version, parts, static_cast<uint8_t*>(v.mv_data));
  return Status::OK();
}

Status WriteTransaction::Delete(const Table& table, ByteView key) {
  MDB_val k = ToVal(key);
  int rc = mdb_del(txn_, table.dbi_, &k, nullptr);
  if (rc == MDB_NOTFOUND) return Status::NotFound(Where(table, key));
  if (rc != 0) return Fail("mdb_del", rc, &table, key);
  return Status::OK();
}

Status WriteTransaction::Clear(const Table& table) {
  int rc = mdb_drop(txn_, table.dbi_, 0);
  if (rc != 0) return Fail("mdb_drop", rc, &table, ByteView());
  return Status::OK();
}

Status WriteTransaction::Commit() {
  if (!txn_) return Status::InvalidArgument("commit of a transaction that is not active");
  CheckNoCursors("transaction committed");
  int rc = mdb_txn_commit(txn_);  // frees the transaction, success or not
  txn_ = nullptr;
  env_->TransactionEnded();
  if (rc != 0) {
    if (rc == MDB_MAP_FULL) map_full_ = true;
    // LMDB reports a page write cut short as EIO (mdb_page_flush): that is how a disk that fills
    // during the commit shows, so on a disk with almost nothing left it is a full disk. Nothing
    // of the transaction is in the database either way (the meta page is written last).
    if (rc == EIO && env_->AvailableDiskBytes() < kFullDiskBytes) {
      return Status::NoSpace(env_->path() + ": mdb_txn_commit: a page write was cut short (" +
                             std::string(std::strerror(rc)) + ")");
    }
    return FromLmdb("mdb_txn_commit", rc, env_->path());
  }
  return Status::OK();
}

// ---------------------------------------------------------------------------------------------
// Cursor

Cursor::Cursor(Cursor&& other) noexcept { *this = std::move(other); }

Cursor& Cursor::operator=(Cursor&& other) noexcept {
  if (this == &other) return *this;
  Close();
  txn_ = other.txn_;
  table_ = other.table_;
  cursor_ = other.cursor_;
  valid_ = other.valid_;
  key_ = other.key_;
  value_ = other.value_;
  other.cursor_ = nullptr;
  other.txn_ = nullptr;
  other.valid_ = false;
  return *this;
}

void Cursor::Close() {
  if (!cursor_) return;
  mdb_cursor_close(cursor_);
  cursor_ = nullptr;
  valid_ = false;
  txn_->live_cursors_--;
  txn_ = nullptr;
}

Status Cursor::Step(int op, ByteView key) {
  MDB_val k = ToVal(key), v{};
  int rc = mdb_cursor_get(cursor_, &k, &v, MDB_cursor_op(op));
  if (rc == MDB_NOTFOUND) {
    valid_ = false;
    return Status::OK();
  }
  if (rc != 0) {
    valid_ = false;
    return FromLmdb("mdb_cursor_get", rc, table_.name());
  }
  valid_ = true;
  key_ = FromVal(k);
  value_ = FromVal(v);
  return Status::OK();
}

Status Cursor::Seek(ByteView key) {
  if (key.empty()) return SeekToFirst();
  return Step(MDB_SET_RANGE, key);
}
Status Cursor::SeekToFirst() { return Step(MDB_FIRST, ByteView()); }
Status Cursor::SeekToLast() { return Step(MDB_LAST, ByteView()); }
Status Cursor::Next() { return Step(MDB_NEXT, ByteView()); }
Status Cursor::Prev() { return Step(MDB_PREV, ByteView()); }

// ---------------------------------------------------------------------------------------------
// Environment

namespace {
double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

Status Environment::Sync() {
  int rc = mdb_env_sync(env_, 1);
  if (rc != 0) return FromLmdb("mdb_env_sync", rc, path_);
  last_sync_seconds_ = SteadySeconds();
  return Status::OK();
}

Environment::~Environment() {
  if (env_ && !options_.read_only && !unusable_ &&
      (options_.sync == SyncMode::kPeriodic || options_.sync == SyncMode::kOrdered)) {
    (void)Sync();
  }
  // A WRITEMAP file is as long as its map; give the unused tail back, also when a WRITEMAP job
  // was killed and this job ran without it. Only the holder of the job lock does it: no other
  // WRITEMAP writer can have the file mapped then (see ShrinkToPagesInUse).
  if (env_ && !options_.read_only && job_lock_fd_ >= 0 && open_txns_ == 0 && !unusable_) {
    (void)ShrinkToPagesInUse();
  }
  if (env_) mdb_env_close(env_);
  if (job_lock_fd_ >= 0) ::close(job_lock_fd_);
}

Status Environment::LockForJob(const std::string& job) {
  if (job_lock_fd_ >= 0) return Status::OK();
  const std::string file = path_ + "/data.mdb";
  int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status::IOError(file + ": open: " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK) {
      return Status::Busy(path_ + " is in use by another cellar process; " + job +
                          " refuses to run beside it (wait for it to finish, or stop it)");
    }
    return Status::IOError(file + ": flock: " + std::strerror(err));
  }
  job_lock_fd_ = fd;
  return Status::OK();
}

Status Environment::Open(const std::string& dir, const EnvOptions& options,
                         std::unique_ptr<Environment>* out) {
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0) {
    if (!options.create_if_missing) {
      return Status::IOError(dir + ": no such database directory");
    }
    if (::mkdir(dir.c_str(), 0775) != 0) {
      return Status::IOError(dir + ": cannot create directory: " + std::strerror(errno));
    }
  } else if (!S_ISDIR(st.st_mode)) {
    return Status::IOError(dir + ": not a directory (a database is a directory)");
  }
  const std::string data_file = dir + "/data.mdb";
  struct stat dst;
  const bool exists = ::stat(data_file.c_str(), &dst) == 0;
  if (!exists && !options.create_if_missing) {
    return Status::IOError(dir + ": not a Cellar database (no data.mdb)");
  }

  std::unique_ptr<Environment> env(new Environment());
  env->path_ = dir;
  env->options_ = options;
  int rc = mdb_env_create(&env->env_);
  if (rc != 0) return FromLmdb("mdb_env_create", rc, dir);
  rc = mdb_env_set_maxdbs(env->env_, MDB_dbi(std::max<size_t>(options.tables.size(), 1)));
  if (rc != 0) return FromLmdb("mdb_env_set_maxdbs", rc, dir);
  rc = mdb_env_set_maxreaders(env->env_, 254);
  if (rc != 0) return FromLmdb("mdb_env_set_maxreaders", rc, dir);

  uint64_t file_bytes = exists ? uint64_t(dst.st_size) : 0;
  uint64_t map = std::max(options.initial_map_bytes, RoundUpToMiB(file_bytes + file_bytes / 2));
  map = std::min(map, std::max(options.max_map_bytes, RoundUpToMiB(file_bytes)));
  if (!options.read_only) {
    rc = mdb_env_set_mapsize(env->env_, size_t(map));
    if (rc != 0) return FromLmdb("mdb_env_set_mapsize", rc, dir);
  }

  unsigned flags = MDB_NOTLS;  // read transactions are not tied to threads
  if (options.read_only) flags |= MDB_RDONLY;
  if (options.sync == SyncMode::kOrdered) flags |= MDB_NOMETASYNC;
  if (options.sync == SyncMode::kPeriodic || options.sync == SyncMode::kNone) flags |= MDB_NOSYNC;
  // LMDB ftruncates a WRITEMAP file to the map size. The map chosen above is never smaller than
  // the file, so opening never shortens a file that another WRITEMAP writer has mapped.
  if (env->write_map()) flags |= MDB_WRITEMAP;
  rc = mdb_env_open(env->env_, dir.c_str(), flags, 0664);
  if (rc != 0) {
    if (rc == MDB_INVALID || rc == MDB_VERSION_MISMATCH) {
      return Status::Corruption(dir + ": not a Cellar database (" + LmdbError("mdb_env_open", rc) +
                                ")");
    }
    return FromLmdb("mdb_env_open", rc, dir);
  }
  MDB_envinfo info;
  mdb_env_info(env->env_, &info);
  env->map_bytes_ = info.me_mapsize;
  // The sparse tail LMDB may have added stays when this fails: it holds no blocks, and cutting it
  // here could shorten the map of a WRITEMAP writer in another process.
  if (env->write_map()) CELLAR_RETURN_IF_ERROR(env->ReserveMap(env->map_bytes_));
  env->last_sync_seconds_ = SteadySeconds();

  // A process killed inside a read transaction leaves its reader slot behind; clearing it keeps
  // the pages it pinned reusable.
  int dead = 0;
  mdb_reader_check(env->env_, &dead);

  // Open (or create) the named tables in one transaction.
  MDB_txn* txn = nullptr;
  rc = mdb_txn_begin(env->env_, nullptr, options.read_only ? MDB_RDONLY : 0, &txn);
  if (rc != 0) return FromLmdb("mdb_txn_begin", rc, dir);
  for (const std::string& name : options.tables) {
    MDB_dbi dbi;
    rc = mdb_dbi_open(txn, name.c_str(), options.read_only ? 0 : MDB_CREATE, &dbi);
    if (rc != 0) {
      mdb_txn_abort(txn);
      if (rc == MDB_NOTFOUND) {
        return Status::Corruption(dir + ": not a Cellar database (table '" + name +
                                  "' is missing)");
      }
      return FromLmdb("mdb_dbi_open", rc, dir + " table " + name);
    }
    env->table_names_.push_back(std::make_unique<std::string>(name));
    Table t;
    t.dbi_ = dbi;
    t.name_ = env->table_names_.back().get();
    env->tables_.push_back(t);
  }
  // Committed even when read-only: aborting the transaction that opened the tables would close
  // their handles again (mdb_dbi_open), and every later read would fail with EINVAL.
  rc = mdb_txn_commit(txn);
  if (rc != 0) return FromLmdb("mdb_txn_commit", rc, dir);
  *out = std::move(env);
  return Status::OK();
}

Status Environment::GetTable(std::string_view name, Table* table) const {
  for (const Table& t : tables_) {
    if (t.name() == name) {
      *table = t;
      return Status::OK();
    }
  }
  return Status::NotFound("no table named " + std::string(name));
}

namespace {

// Transactions open in this thread, per environment (a thread rarely uses more than one).
struct ThreadTransactions {
  const Environment* env;
  int open;
};
thread_local std::vector<ThreadTransactions> thread_transactions;

void CountThreadTransaction(const Environment* env, int delta) {
  for (ThreadTransactions& t : thread_transactions) {
    if (t.env == env) {
      t.open += delta;
      return;
    }
  }
  thread_transactions.push_back({env, delta});
}

}  // namespace

int TransactionsOpenInThisThread() {
  int open = 0;
  for (const ThreadTransactions& t : thread_transactions) open += t.open;
  return open;
}

void CheckNoTransactionHeld(const char* wait) {
  const int open = TransactionsOpenInThisThread();
  CELLAR_CHECK_EQ(open, 0,
                  "waiting for %s while holding %d transaction(s): a map growth there would wait "
                  "for them forever",
                  wait, open);
}

int Environment::ThreadOpenTransactions() const {
  for (const ThreadTransactions& t : thread_transactions) {
    if (t.env == this) return t.open;
  }
  return 0;
}

void Environment::TransactionEnded() {
  CountThreadTransaction(this, -1);
  {
    std::lock_guard<std::mutex> l(txn_mu_);
    open_txns_--;
  }
  txn_cv_.notify_all();
}

Status Environment::Begin(unsigned flags, MDB_txn** txn) {
  {
    // Counted before LMDB begins it, so that a Grow of another thread waits for it. A thread
    // that already holds a transaction is not held back: the growth waits for that one too, so
    // waiting here would wait on itself.
    std::unique_lock<std::mutex> l(txn_mu_);
    if (ThreadOpenTransactions() == 0) txn_cv_.wait(l, [&] { return !growing_; });
    if (unusable_) {
      return Status::IOError(path_ +
                             ": the memory map could not be restored after a failed "
                             "growth; reopen the database");
    }
    open_txns_++;
  }
  CountThreadTransaction(this, +1);
  Status s = BeginCounted(flags, txn);
  if (!s.ok()) TransactionEnded();
  return s;
}

Status Environment::BeginCounted(unsigned flags, MDB_txn** txn) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    int rc = mdb_txn_begin(env_, nullptr, flags, txn);
    if (rc == MDB_MAP_RESIZED) {
      // Another process grew the map: adopt its size and try again.
      rc = mdb_env_set_mapsize(env_, 0);
      if (rc != 0) {
        std::lock_guard<std::mutex> l(txn_mu_);
        unusable_ = true;  // see Grow
        return FromLmdb("mdb_env_set_mapsize", rc, path_);
      }
      MDB_envinfo info;
      mdb_env_info(env_, &info);
      map_bytes_ = info.me_mapsize;
      if (write_map()) CELLAR_RETURN_IF_ERROR(ReserveMap(map_bytes_));
      continue;
    }
    if (rc != 0) return FromLmdb("mdb_txn_begin", rc, path_);
    return Status::OK();
  }
  return Status::IOError(path_ + ": mdb_txn_begin: the map kept being resized");
}

Status Environment::BeginRead(ReadTransaction* txn) {
  MDB_txn* t = nullptr;
  CELLAR_RETURN_IF_ERROR(Begin(MDB_RDONLY, &t));
  *txn = ReadTransaction(this, t);
  return Status::OK();
}

Status Environment::BeginWrite(WriteTransaction* txn) {
  if (options_.read_only) return Status::InvalidArgument(path_ + ": opened read-only");
  MDB_txn* t = nullptr;
  CELLAR_RETURN_IF_ERROR(Begin(0, &t));
  *txn = WriteTransaction(this, t);
  return Status::OK();
}

Status Environment::Grow() {
  if (const int mine = ThreadOpenTransactions(); mine != 0) {
    return Status::InvalidArgument(path_ + ": cannot grow the map while " + std::to_string(mine) +
                                   " transaction(s) of this process are open");
  }
  // Other threads' transactions end by themselves: wait for them, and let no new one begin
  // until the map is grown.
  std::unique_lock<std::mutex> l(txn_mu_);
  growing_ = true;
  txn_cv_.wait(l, [&] { return open_txns_ == 0; });
  struct Done {
    Environment* env;
    ~Done() {
      env->growing_ = false;
      env->txn_cv_.notify_all();
    }
  } done{this};
  return GrowLocked();
}

Status Environment::GrowLocked() {
  if (map_bytes_ >= options_.max_map_bytes) {
    return Status::NoSpace(path_ + ": the database needs more than its size limit of " +
                           std::to_string(options_.max_map_bytes >> 20) + " MiB (it holds " +
                           std::to_string(FileBytes() >> 20) + " MiB)");
  }
  uint64_t next = std::min(options_.max_map_bytes, std::max(map_bytes_ * 2, uint64_t(1) << 26));
  if (write_map()) {
    // Reserve the grown map before LMDB maps it. LMDB's mdb_env_set_mapsize unmaps the old map
    // first and, with WRITEMAP, ftruncates: if that failed (EFBIG past RLIMIT_FSIZE), the
    // environment would be left without a map, beyond repair. With the blocks already there,
    // its ftruncate has nothing left to fail on.
    Status reserved = ReserveMap(next);
    if (!reserved.ok()) {
      // Give back what a partial reservation added past the current map (nothing of ours is
      // there, and no other WRITEMAP writer maps more than the file held before).
      int fd = -1;
      if (mdb_env_get_fd(env_, &fd) == 0 && FileBytes() > map_bytes_) {
        (void)::ftruncate(fd, off_t(map_bytes_));
      }
      return reserved;
    }
  }
  int rc = mdb_env_set_mapsize(env_, size_t(next));
  if (rc != 0) {
    unusable_ = true;  // LMDB unmapped the old map before failing to make the new one
    return FromLmdb("mdb_env_set_mapsize", rc, path_);
  }
  MDB_envinfo info;
  mdb_env_info(env_, &info);
  map_bytes_ = info.me_mapsize;
  growths_++;
  return Status::OK();
}

Status Environment::ReserveMap(uint64_t map_bytes) {
  int fd = -1;
  int rc = mdb_env_get_fd(env_, &fd);
  if (rc != 0) return FromLmdb("mdb_env_get_fd", rc, path_);
  // posix_fallocate allocates every block of the range (or writes zeros where the filesystem
  // cannot), so later page faults on the map find blocks, not holes. On copy-on-write filesystems
  // (btrfs, ZFS) a reservation does not guarantee the later write: WRITEMAP is unsafe there.
  rc = ::posix_fallocate(fd, 0, off_t(map_bytes));
  if (rc == 0) return Status::OK();
  const std::string what = path_ + "/data.mdb: posix_fallocate of the " +
                           std::to_string(map_bytes >> 20) +
                           " MiB WRITEMAP map: " + std::strerror(rc);
  if (rc == ENOSPC || rc == EDQUOT || rc == EFBIG) {
    const uint64_t available = AvailableDiskBytes();
    const std::string free_space =
        available == UINT64_MAX ? "unknown" : std::to_string(available >> 20) + " MiB";
    const std::string full = rc == EFBIG ? "the file-size limit (ulimit -f) is reached"
                                         : "the disk is full (" + free_space + " free)";
    return Status::NoSpace(path_ + ": " + full +
                           "; WRITEMAP reserves the whole map before writing into it: " + what);
  }
  return Status::IOError(what);
}

Status Environment::ShrinkToPagesInUse() {
  if (options_.read_only) return Status::OK();
  // The writer lock: no other writer allocates pages (or extends the file) while we cut it.
  MDB_txn* txn = nullptr;
  int rc = mdb_txn_begin(env_, nullptr, 0, &txn);
  if (rc != 0) return FromLmdb("mdb_txn_begin", rc, path_);
  MDB_envinfo info;
  MDB_stat st;
  mdb_env_info(env_, &info);
  mdb_env_stat(env_, &st);
  const uint64_t in_use = (uint64_t(info.me_last_pgno) + 1) * st.ms_psize;
  int fd = -1;
  Status s;
  rc = mdb_env_get_fd(env_, &fd);
  if (rc != 0) {
    s = FromLmdb("mdb_env_get_fd", rc, path_);
  } else if (FileBytes() > in_use && ::ftruncate(fd, off_t(in_use)) != 0) {
    s = Status::IOError(path_ + "/data.mdb: ftruncate: " + std::strerror(errno));
  }
  mdb_txn_abort(txn);
  return s;
}

Status Environment::MeasureSpace(SpaceUsage* usage) {
  *usage = SpaceUsage();
  ReadTransaction rt;
  CELLAR_RETURN_IF_ERROR(BeginRead(&rt));
  MDB_stat env_stat;
  int rc = mdb_env_stat(env_, &env_stat);
  if (rc != 0) return FromLmdb("mdb_env_stat", rc, path_);
  const uint64_t page = env_stat.ms_psize;
  usage->page_bytes = env_stat.ms_psize;
  usage->file_bytes = FileBytes();
  usage->map_bytes = map_bytes_;
  auto pages_of = [](const MDB_stat& st) {
    return uint64_t(st.ms_branch_pages) + st.ms_leaf_pages + st.ms_overflow_pages;
  };
  // LMDB's two reserved handles: 0 is the freelist, 1 the catalog of named tables.
  constexpr MDB_dbi kFreeDbi = 0, kMainDbi = 1;
  MDB_stat st;
  rc = mdb_stat(rt.txn_, kMainDbi, &st);
  if (rc != 0) return FromLmdb("mdb_stat", rc, path_ + " catalog");
  uint64_t live_pages = 2 + pages_of(st);  // two meta pages
  for (const Table& t : tables_) {
    rc = mdb_stat(rt.txn_, t.dbi_, &st);
    if (rc != 0) return FromLmdb("mdb_stat", rc, t.name());
    TableSpace ts;
    ts.name = t.name();
    ts.entries = st.ms_entries;
    ts.branch_pages = st.ms_branch_pages;
    ts.leaf_pages = st.ms_leaf_pages;
    ts.overflow_pages = st.ms_overflow_pages;
    live_pages += ts.pages();
    usage->tables.push_back(std::move(ts));
  }
  rc = mdb_stat(rt.txn_, kFreeDbi, &st);
  if (rc != 0) return FromLmdb("mdb_stat", rc, path_ + " freelist");
  usage->freelist_bytes = pages_of(st) * page;
  // Each freelist record is an ID list: its first word is the number of page numbers after it.
  MDB_cursor* c = nullptr;
  rc = mdb_cursor_open(rt.txn_, kFreeDbi, &c);
  if (rc != 0) return FromLmdb("mdb_cursor_open", rc, path_ + " freelist");
  uint64_t free_pages = 0;
  MDB_val k, v;
  for (rc = mdb_cursor_get(c, &k, &v, MDB_FIRST); rc == 0;
       rc = mdb_cursor_get(c, &k, &v, MDB_NEXT)) {
    if (v.mv_size < sizeof(size_t)) continue;
    size_t n;
    std::memcpy(&n, v.mv_data, sizeof n);
    free_pages += n;
  }
  mdb_cursor_close(c);
  if (rc != MDB_NOTFOUND) return FromLmdb("mdb_cursor_get", rc, path_ + " freelist");
  usage->live_bytes = live_pages * page;
  usage->free_bytes = free_pages * page;
  MDB_envinfo info;
  mdb_env_info(env_, &info);
  const uint64_t in_use = (uint64_t(info.me_last_pgno) + 1) * page;
  usage->tail_bytes = usage->file_bytes > in_use ? usage->file_bytes - in_use : 0;
  return Status::OK();
}

Status Environment::Update(const std::function<Status(WriteTransaction&)>& body) {
  for (;;) {
    WriteTransaction txn;
    CELLAR_RETURN_IF_ERROR(BeginWrite(&txn));
    Status s = body(txn);
    if (s.ok()) {
      if (!txn.active()) return Status::InvalidArgument("Update body ended its transaction");
      s = txn.Commit();
      if (s.ok() && options_.sync == SyncMode::kPeriodic &&
          SteadySeconds() - last_sync_seconds_ >= options_.sync_interval_seconds) {
        s = Sync();
      }
      if (s.ok()) return s;
    }
    if (!txn.map_full()) {
      if (s.IsNoSpace()) {
        // The disk itself is full. Nothing of this transaction is in the database.
        const uint64_t available = AvailableDiskBytes();
        const std::string free_space =
            available == UINT64_MAX ? "unknown" : std::to_string(available >> 20) + " MiB";
        return Status::NoSpace(path_ + ": the disk is full (" + free_space +
                               " free, the database file is " + std::to_string(FileBytes() >> 20) +
                               " MiB; the last transaction " + "needed more): " + s.message());
      }
      return s;  // txn's destructor aborts
    }
    txn.Abort();
    CELLAR_RETURN_IF_ERROR(Grow());
  }
}

uint64_t Environment::AvailableDiskBytes() const {
  struct statvfs vfs;
  if (::statvfs(path_.c_str(), &vfs) != 0) return UINT64_MAX;
  return uint64_t(vfs.f_bavail) * vfs.f_frsize;
}

uint64_t Environment::FileBytes() const {
  struct stat st;
  if (::stat((path_ + "/data.mdb").c_str(), &st) != 0) return 0;
  return uint64_t(st.st_size);
}

}  // namespace cellar
