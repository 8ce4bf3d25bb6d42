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
#include "engine/lmdb_status.h"

namespace cellar {
namespace {

uint64_t RoundUpToMiB(uint64_t n) {
  const uint64_t mib = uint64_t(1) << 20;
  return (n + mib - 1) / mib * mib;
}

}  // namespace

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
  if (options.no_readahead) flags |= MDB_NORDAHEAD;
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
    MutexLock l(&txn_mu_);
    open_txns_--;
  }
  txn_cv_.SignalAll();
}

Status Environment::Begin(unsigned flags, MDB_txn** txn) {
  {
    // Counted before LMDB begins it, so that a Grow of another thread waits for it. A thread
    // that already holds a transaction is not held back: the growth waits for that one too, so
    // waiting here would wait on itself.
    MutexLock l(&txn_mu_);
    if (ThreadOpenTransactions() == 0) {
      while (growing_) txn_cv_.Wait(&txn_mu_);
    }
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
        MutexLock l(&txn_mu_);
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
  // A process that ended inside a read transaction after this one opened the environment left
  // its reader slot, whose snapshot LMDB would keep (every page freed since stays unused, and a
  // long job's file grows by all it writes). A check of the slots' processes costs microseconds.
  int dead = 0;
  mdb_reader_check(env_, &dead);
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
  MutexLock l(&txn_mu_);
  growing_ = true;
  while (open_txns_ != 0) txn_cv_.Wait(&txn_mu_);
  Status s = GrowLocked();  // returns, never throws (no exception leaves engine/)
  growing_ = false;
  txn_cv_.SignalAll();
  return s;
}

Status Environment::GrowLocked() {
  if (map_bytes_ >= options_.max_map_bytes) {
    return Status::NoSpace(path_ + ": the database needs more than its size limit of " +
                           std::to_string(options_.max_map_bytes >> 20) + " MiB (it holds " +
                           std::to_string(FileBytes() >> 20) + " MiB)");
  }
  uint64_t next = std::min(options_.max_map_bytes, std::max(map_bytes_ * 2, uint64_t(1) << 26));
  if (write_map()) {
    // Lengthen the file before LMDB maps it. LMDB's mdb_env_set_mapsize unmaps the old map
    // first and, with WRITEMAP, ftruncates: if that failed (EFBIG past RLIMIT_FSIZE), the
    // environment would be left without a map, beyond repair. With the file already that long,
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
  if (FileBytes() < map_bytes && ::ftruncate(fd, off_t(map_bytes)) != 0) {
    const int err = errno;
    const std::string what = path_ + "/data.mdb: ftruncate to the " +
                             std::to_string(map_bytes >> 20) +
                             " MiB WRITEMAP map: " + std::strerror(err);
    if (err == EFBIG) {
      return Status::NoSpace(path_ + ": the file-size limit (ulimit -f) is reached: " + what);
    }
    return Status::IOError(what);
  }
  return ReserveBlocks(BytesInUse() + kWriteMapHeadroom);
}

uint64_t Environment::BytesInUse() const {
  MDB_envinfo info;
  MDB_stat st;
  mdb_env_info(env_, &info);
  mdb_env_stat(env_, &st);
  return (uint64_t(info.me_last_pgno) + 1) * st.ms_psize;
}

Status Environment::ReserveBlocks(uint64_t bytes) {
  bytes = std::min(bytes, map_bytes_);
  if (bytes <= reserved_bytes_) return Status::OK();
  int fd = -1;
  int rc = mdb_env_get_fd(env_, &fd);
  if (rc != 0) return FromLmdb("mdb_env_get_fd", rc, path_);
  // posix_fallocate allocates every block of the range (or writes zeros where the filesystem
  // cannot), so later page faults on the map find blocks, not holes. On copy-on-write filesystems
  // (btrfs, ZFS) a reservation does not guarantee the later write: WRITEMAP is unsafe there.
  rc = ::posix_fallocate(fd, off_t(reserved_bytes_), off_t(bytes - reserved_bytes_));
  if (rc == 0) {
    reserved_bytes_ = bytes;
    return Status::OK();
  }
  const std::string what =
      path_ + "/data.mdb: posix_fallocate of " + std::to_string((bytes - reserved_bytes_) >> 20) +
      " MiB past the first " + std::to_string(reserved_bytes_ >> 20) + " MiB: " + std::strerror(rc);
  if (rc == ENOSPC || rc == EDQUOT || rc == EFBIG) {
    const uint64_t available = AvailableDiskBytes();
    const std::string free_space =
        available == UINT64_MAX ? "unknown" : std::to_string(available >> 20) + " MiB";
    const std::string full = rc == EFBIG ? "the file-size limit (ulimit -f) is reached"
                                         : "the disk is full (" + free_space + " free)";
    return Status::NoSpace(path_ + ": " + full +
                           "; WRITEMAP reserves the blocks of a write before it begins: " + what);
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
    if (write_map()) {
      // Under LMDB's writer lock: no other writer adds pages meanwhile.
      CELLAR_RETURN_IF_ERROR(
          ReserveBlocks(BytesInUse() + kWriteMapHeadroom + next_write_bytes_.exchange(0)));
    }
    Status s = body(txn);
    if (s.ok()) {
      if (!txn.active()) return Status::InvalidArgument("Update body ended its transaction");
      s = txn.Commit();
      if (s.ok()) s = SyncIfDue();
      if (s.ok()) return s;
    }
    if (!txn.map_full()) {
      // A full disk: nothing of this transaction is in the database.
      if (s.IsNoSpace()) return NameFullDisk(s);
      return s;  // txn's destructor aborts
    }
    txn.Abort();
    CELLAR_RETURN_IF_ERROR(Grow());
  }
}

Status Environment::BeginWriteWithRoom(uint64_t added_bytes, WriteTransaction* txn,
                                       uint64_t* room_bytes) {
  const uint64_t room = added_bytes + kWriteMapHeadroom;
  for (;;) {
    CELLAR_RETURN_IF_ERROR(BeginWrite(txn));
    // Under LMDB's writer lock: the pages in use stay as they are until this transaction adds.
    const uint64_t in_use = BytesInUse();
    const bool at_limit = map_bytes_ >= options_.max_map_bytes;
    if (map_bytes_ >= in_use + room || at_limit) {
      *room_bytes = added_bytes;
      if (map_bytes_ < in_use + room)
        *room_bytes = map_bytes_ > in_use ? (map_bytes_ - in_use) / 2 : 0;
      if (write_map()) {
        Status s = ReserveBlocks(in_use + room);
        if (!s.ok()) {
          txn->Abort();
          return s.IsNoSpace() ? NameFullDisk(s) : s;
        }
      }
      return Status::OK();
    }
    txn->Abort();
    CELLAR_RETURN_IF_ERROR(Grow());
  }
}

Status Environment::CommitWrite(WriteTransaction* txn) {
  Status s = txn->Commit();
  if (s.ok()) s = SyncIfDue();
  return s.IsNoSpace() ? NameFullDisk(s) : s;
}

Status Environment::SyncIfDue() {
  if (options_.sync != SyncMode::kPeriodic ||
      SteadySeconds() - last_sync_seconds_ < options_.sync_interval_seconds) {
    return Status::OK();
  }
  return Sync();
}

Status Environment::NameFullDisk(const Status& s) const {
  const uint64_t available = AvailableDiskBytes();
  const std::string free_space =
      available == UINT64_MAX ? "unknown" : std::to_string(available >> 20) + " MiB";
  return Status::NoSpace(path_ + ": the disk is full (" + free_space +
                         " free, the database file is " + std::to_string(FileBytes() >> 20) +
                         " MiB; the last transaction " + "needed more): " + s.message());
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
