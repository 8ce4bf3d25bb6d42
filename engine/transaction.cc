// Transaction, WriteTransaction and Cursor (engine/env.h): reads, writes and commits of one LMDB
// transaction; the environment that begins them and grows their map is env.cc.
#include <lmdb.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "base/check.h"
#include "engine/env.h"  // declares them
#include "engine/lmdb_status.h"

namespace cellar {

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
    : env_(other.env_),
      txn_(other.txn_),
      live_cursors_(other.live_cursors_),
      writes_(other.writes_) {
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
  writes_ = other.writes_;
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
  if (size > kMaxRawPayloadSize) {
    return Status::InvalidArgument(Where(table, key) + ": a record of " + std::to_string(size) +
                                   " bytes exceeds the " + std::to_string(kMaxRawPayloadSize) +
                                   "-byte raw record limit");
  }
  // One copy of the payload instead of two: it is framed in the page MDB_RESERVE hands back.
  MDB_val k = ToVal(key), v{kRecordHeaderSize + size, nullptr};
  int rc = mdb_put(txn_, table.dbi_, &k, &v, MDB_RESERVE);
  if (rc != 0) return Fail("mdb_put", rc, &table, key);
  EncodeRawRecordInto(type, version, parts, static_cast<uint8_t*>(v.mv_data));
  return Status::OK();
}

Status WriteTransaction::ReserveRawRecord(const Table& table, ByteView key, uint16_t type,
                                          uint16_t version, size_t payload_bytes,
                                          ReservedRecord* record) {
  *record = ReservedRecord();
  if (payload_bytes > kMaxRawPayloadSize) {
    return Status::InvalidArgument(Where(table, key) + ": a record of " +
                                   std::to_string(payload_bytes) + " bytes exceeds the " +
                                   std::to_string(kMaxRawPayloadSize) + "-byte raw record limit");
  }
  MDB_val k = ToVal(key), v{kRecordHeaderSize + payload_bytes, nullptr};
  int rc = mdb_put(txn_, table.dbi_, &k, &v, MDB_RESERVE);
  if (rc != 0) return Fail("mdb_put", rc, &table, key);
  record->value = static_cast<uint8_t*>(v.mv_data);
  record->payload_bytes = payload_bytes;
  record->type = type;
  record->version = version;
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

bool WriteTransaction::WritesFilePages() const { return env_ != nullptr && env_->write_map(); }

void Transaction::WillNeed(ByteView bytes) const {
  if (txn_ == nullptr || bytes.empty()) return;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(bytes.data());
  const uintptr_t end = begin + bytes.size();
  const uintptr_t page = uintptr_t(::sysconf(_SC_PAGESIZE));
  // Linux reads at most one readahead window (or the device's largest request) per call and drops
  // the rest of a longer range, so the range is asked for in pieces of the smallest window it
  // sets by default.
  constexpr uintptr_t kPiece = uintptr_t(128) << 10;
  for (uintptr_t at = begin / page * page; at < end; at += kPiece) {
    ::madvise(reinterpret_cast<void*>(at), std::min(kPiece, end - at), MADV_WILLNEED);  // a hint
  }
}

bool Transaction::AliasPages(const ByteView* values, size_t n, size_t skip, bool writable,
                             PageAlias* alias) const {
  alias->Reset();
  if (txn_ == nullptr || n == 0) return false;
  if (writes_ && !env_->write_map()) return false;
  if (writable && !writes_) return false;
  MDB_env* env = mdb_txn_env(txn_);
  MDB_stat stat;
  int fd = -1;
  if (mdb_env_stat(env, &stat) != 0 || mdb_env_get_fd(env, &fd) != 0) return false;
  const size_t page = stat.ms_psize;
  if (page != size_t(::sysconf(_SC_PAGESIZE)) || (kLmdbPageHeader + skip) % page != 0) {
    return false;
  }
  // The file offset of each tail, from its run's page header (LMDB's on-disk page: the page
  // number in its first 8 bytes, the flags at byte 10, an overflow run's page count at byte 12).
  constexpr uint16_t kOverflowPage = 0x04;  // LMDB's P_OVERFLOW
  std::vector<uint64_t> offsets(n);
  size_t total = 0;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* head = values[i].data() - kLmdbPageHeader;
    if (reinterpret_cast<uintptr_t>(head) % page != 0 || values[i].size() <= skip) return false;
    uint64_t pgno;
    uint16_t flags;
    uint32_t run_pages;
    std::memcpy(&pgno, head, 8);
    std::memcpy(&flags, head + 10, 2);
    std::memcpy(&run_pages, head + 12, 4);
    const size_t tail = values[i].size() - skip;
    if ((flags & kOverflowPage) == 0 ||
        uint64_t(run_pages) * page < kLmdbPageHeader + values[i].size() ||
        (i + 1 < n && tail % page != 0)) {
      return false;
    }
    offsets[i] = pgno * page + kLmdbPageHeader + skip;
    total += (tail + page - 1) / page * page;
  }
  // Address space first, then each tail over it: tails that follow each other in the file are
  // one mapping (one VMA), however many records they span.
  void* space =
      ::mmap(nullptr, total, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (space == MAP_FAILED) return false;
  uint8_t* out = static_cast<uint8_t*>(space);
  const int prot = writable ? PROT_READ | PROT_WRITE : PROT_READ;
  size_t at = 0;
  for (size_t i = 0; i < n;) {
    size_t bytes = (values[i].size() - skip + page - 1) / page * page;
    size_t j = i + 1;
    while (j < n && offsets[j] == offsets[i] + bytes) {
      bytes += (values[j].size() - skip + page - 1) / page * page;
      ++j;
    }
    if (::mmap(out + at, bytes, prot, MAP_SHARED | MAP_FIXED, fd, off_t(offsets[i])) ==
        MAP_FAILED) {
      ::munmap(space, total);
      return false;
    }
    at += bytes;
    i = j;
  }
  alias->data_ = out;
  alias->bytes_ = total;
  return true;
}

}  // namespace cellar
