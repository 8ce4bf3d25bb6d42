// Private to engine/: LMDB's return codes as Status values, and ByteView <-> MDB_val. Shared by
// the environment (env.cc) and its transactions and cursors (transaction.cc).
#pragma once

#include <lmdb.h>

#include <cstdint>
#include <string>

#include "engine/bytes.h"
#include "engine/status.h"

namespace cellar {

// Below this much free space, a commit whose page write was cut short (EIO from LMDB) is taken for
// a full disk: a write cut short leaves the disk full, to within the blocks being allocated.
inline constexpr uint64_t kFullDiskBytes = uint64_t(64) << 20;

// The name of an LMDB error code (MDB_MAP_FULL, ...), or nullptr for an errno value.
const char* LmdbCodeName(int rc);

// Maps an LMDB return code to our status codes; the message keeps the failing call and `where`.
Status FromLmdb(const char* call, int rc, const std::string& where);

inline MDB_val ToVal(ByteView b) { return MDB_val{b.size(), const_cast<uint8_t*>(b.data())}; }
inline ByteView FromVal(const MDB_val& v) { return ByteView(v.mv_data, v.mv_size); }

}  // namespace cellar
