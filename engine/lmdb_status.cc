#include "engine/lmdb_status.h"

#include <cerrno>

#include "engine/env.h"  // LmdbError

namespace cellar {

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

}  // namespace cellar
