// Record framing: the header in front of every value Cellar stores.
//
//   offset size field
//        0    2 record type       (what the payload is; the numbers belong to schema/)
//        2    2 format version    (of that record type's payload layout)
//        4    1 codec             (0 raw, 1 LZ4 block)
//        5    3 reserved, zero
//        8    4 raw size          (payload bytes after decoding)
//       12    4 stored size       (payload bytes as stored, after the header)
//       16    8 checksum          (XXH3-64 of bytes 0..15 and of the stored payload)
//       24      stored payload
//
// The header is 24 bytes, a multiple of 8, so a raw payload inside an 8-byte aligned LMDB overflow
// page is itself 8-byte aligned and can be read in place. Decoding checks every field and names
// the table and key of the record in its message.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/bytes.h"
#include "engine/status.h"

namespace cellar {

enum class Codec : uint8_t { kRaw = 0, kLz4 = 1 };

inline constexpr size_t kRecordHeaderSize = 24;
// No LZ4 record is allowed to decode to more than this; LZ4's block API is limited to ~2 GB
// anyway. A raw record's payload may take all that the header's 32-bit sizes hold
// (kMaxRawPayloadSize): one room's photon map is one record, and a hall's can pass 1 GiB.
inline constexpr uint32_t kMaxRecordRawSize = 1u << 30;
inline constexpr uint32_t kMaxRawPayloadSize = UINT32_MAX;

struct RecordHeader {
  uint16_t type = 0;
  uint16_t version = 0;
  Codec codec = Codec::kRaw;
  uint32_t raw_size = 0;
  uint32_t stored_size = 0;
  uint64_t checksum = 0;
};

// What a reader accepts: one record type, versions in [min_version, max_version].
struct RecordExpectation {
  uint16_t type;
  uint16_t min_version;
  uint16_t max_version;
  const char* type_name;  // for messages, e.g. "room"
};

// Appends header + (possibly compressed) payload to *out. LZ4 output that would not be smaller
// than the input is stored raw instead; the header says which.
void EncodeRecord(uint16_t type, uint16_t version, Codec codec, ByteView payload, std::string* out);

// Writes a raw (uncompressed) record, header and payload, into dst, which must hold
// kRecordHeaderSize + the payload's size bytes: lets a writer frame a record directly in LMDB's
// page (MDB_RESERVE) without an intermediate copy. The payload may come in parts, laid end to end
// (a photon map's header and its nodes), so that they are never joined in a buffer first.
void EncodeRawRecordInto(uint16_t type, uint16_t version, std::initializer_list<ByteView> parts,
                         uint8_t* dst);

// A raw record whose value space was reserved in a write transaction
// (WriteTransaction::ReserveRawRecord) and whose payload its writer fills in place. `value` points
// at the whole value: the 24-byte header, then payload_bytes of payload.
struct ReservedRecord {
  uint8_t* value = nullptr;
  size_t payload_bytes = 0;
  uint16_t type = 0;
  uint16_t version = 0;
  uint8_t* payload() const { return value + kRecordHeaderSize; }
};

// Frames a reserved record once its payload is written: the header, with the checksum of the
// payload as it now is. Until then the value holds no valid header (a reader finds Corruption).
void FinishReservedRecord(const ReservedRecord& record);

// Default-initializes what it constructs without arguments, so that a vector of bytes grows
// without zeroing its new bytes: see DecodeScratch.
template <typename T>
struct UninitializedAllocator : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <typename U>
  UninitializedAllocator(const UninitializedAllocator<U>&) {}  // NOLINT: as std::allocator
  template <typename U>
  void construct(U* p) {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

// Memory an LZ4 payload is decompressed into. LZ4 writes every byte of it, so resizing it leaves
// the new bytes as they are: zeroing them first wrote a room's or a grid's megabytes twice at
// every load (memset was 1.5% of a trace's samples).
using DecodeScratch = std::vector<uint8_t, UninitializedAllocator<uint8_t>>;

// Reads and checks only the header (type, version, sizes, codec; not the checksum).
// `where` names the record in messages ("impacts key 00000003.00000000.00000001").
Status DecodeRecordHeader(ByteView value, const RecordExpectation& expect, std::string_view where,
                          RecordHeader* header);

// Checks the header and checksum and returns the payload in *payload. A raw payload is a view into
// `value` (zero copy: same lifetime as `value`); an LZ4 payload is decompressed into *scratch and
// the view points there. *version receives the stored format version when not null.
Status DecodeRecord(ByteView value, const RecordExpectation& expect, std::string_view where,
                    DecodeScratch* scratch, ByteView* payload, uint16_t* version = nullptr);

}  // namespace cellar
