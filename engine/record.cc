#include "engine/record.h"

#include <lz4.h>

#include <cstring>

#include "engine/coding.h"
#include "engine/hash.h"

namespace cellar {
namespace {

uint64_t Checksum(const uint8_t* header16, ByteView stored) {
  return Xxh3(stored.data(), stored.size(), Xxh3(header16, 16));
}

void WriteHeaderPrefix(uint16_t type, uint16_t version, Codec codec, uint32_t raw_size,
                       uint32_t stored_size, std::string* out) {
  ByteWriter w(out);
  w.U16(type);
  w.U16(version);
  w.U8(uint8_t(codec));
  w.U8(0);
  w.U16(0);
  w.U32(raw_size);
  w.U32(stored_size);
}

}  // namespace

void EncodeRecord(uint16_t type, uint16_t version, Codec codec, ByteView payload,
                  std::string* out) {
  const size_t start = out->size();
  if (codec == Codec::kLz4 && payload.size() > 0) {
    const int bound = LZ4_compressBound(int(payload.size()));
    std::string compressed(size_t(bound), '\0');
    const int n = LZ4_compress_default(reinterpret_cast<const char*>(payload.data()),
                                       compressed.data(), int(payload.size()), bound);
    if (n > 0 && size_t(n) < payload.size()) {
      WriteHeaderPrefix(type, version, Codec::kLz4, uint32_t(payload.size()), uint32_t(n), out);
      ByteView stored(compressed.data(), size_t(n));
      uint64_t sum = Checksum(reinterpret_cast<const uint8_t*>(out->data() + start), stored);
      ByteWriter(out).U64(sum);
      out->append(compressed.data(), size_t(n));
      return;
    }
  }
  WriteHeaderPrefix(type, version, Codec::kRaw, uint32_t(payload.size()), uint32_t(payload.size()),
                    out);
  uint64_t sum = Checksum(reinterpret_cast<const uint8_t*>(out->data() + start), payload);
  ByteWriter(out).U64(sum);
  out->append(reinterpret_cast<const char*>(payload.data()), payload.size());
}

void EncodeRawRecordInto(uint16_t type, uint16_t version, std::initializer_list<ByteView> parts,
                         uint8_t* dst) {
  size_t size = 0;
  for (ByteView part : parts) {
    if (!part.empty()) std::memcpy(dst + kRecordHeaderSize + size, part.data(), part.size());
    size += part.size();
  }
  std::string header;
  header.reserve(kRecordHeaderSize);
  WriteHeaderPrefix(type, version, Codec::kRaw, uint32_t(size), uint32_t(size), &header);
  // The payload is hashed where it now lies, contiguous.
  const uint64_t sum = Checksum(reinterpret_cast<const uint8_t*>(header.data()),
                                ByteView(dst + kRecordHeaderSize, size));
  ByteWriter(&header).U64(sum);
  std::memcpy(dst, header.data(), kRecordHeaderSize);
}

void FinishReservedRecord(const ReservedRecord& record) {
  std::string header;
  header.reserve(kRecordHeaderSize);
  WriteHeaderPrefix(record.type, record.version, Codec::kRaw, uint32_t(record.payload_bytes),
                    uint32_t(record.payload_bytes), &header);
  const uint64_t sum = Checksum(reinterpret_cast<const uint8_t*>(header.data()),
                                ByteView(record.payload(), record.payload_bytes));
  ByteWriter(&header).U64(sum);
  std::memcpy(record.value, header.data(), kRecordHeaderSize);
}

Status DecodeRecordHeader(ByteView value, const RecordExpectation& expect, std::string_view where,
                          RecordHeader* h) {
  auto corrupt = [&](const std::string& what) {
    return Status::Corruption(std::string(where) + ": " + what);
  };
  if (value.size() < kRecordHeaderSize) {
    return corrupt("record of " + std::to_string(value.size()) + " bytes is shorter than its " +
                   std::to_string(kRecordHeaderSize) + "-byte header");
  }
  ByteReader r(value);
  h->type = r.U16();
  h->version = r.U16();
  uint8_t codec = r.U8();
  uint8_t reserved0 = r.U8();
  uint16_t reserved1 = r.U16();
  h->raw_size = r.U32();
  h->stored_size = r.U32();
  h->checksum = r.U64();
  if (h->type != expect.type) {
    return corrupt("record type " + std::to_string(h->type) + " where a " + expect.type_name +
                   " record (type " + std::to_string(expect.type) + ") was expected");
  }
  if (h->version > expect.max_version) {
    return Status::VersionMismatch(std::string(where) + ": " + expect.type_name +
                                   " record has format version " + std::to_string(h->version) +
                                   ", newer than this build reads (up to " +
                                   std::to_string(expect.max_version) + "); upgrade Cellar");
  }
  if (h->version < expect.min_version) {
    return Status::VersionMismatch(std::string(where) + ": " + expect.type_name +
                                   " record has old format version " + std::to_string(h->version) +
                                   "; this build reads " + std::to_string(expect.min_version) +
                                   " and later");
  }
  if (codec > uint8_t(Codec::kLz4)) return corrupt("unknown codec " + std::to_string(codec));
  h->codec = Codec(codec);
  if (reserved0 != 0 || reserved1 != 0) return corrupt("reserved header bytes are not zero");
  if (h->stored_size != value.size() - kRecordHeaderSize) {
    return corrupt("header says " + std::to_string(h->stored_size) + " payload bytes, record has " +
                   std::to_string(value.size() - kRecordHeaderSize) + " (truncated?)");
  }
  if (h->codec == Codec::kLz4 && h->raw_size > kMaxRecordRawSize) {
    return corrupt("raw size " + std::to_string(h->raw_size) + " exceeds the record limit");
  }
  if (h->codec == Codec::kRaw && h->raw_size != h->stored_size) {
    return corrupt("raw record with raw size " + std::to_string(h->raw_size) + " != stored size " +
                   std::to_string(h->stored_size));
  }
  return Status::OK();
}

Status DecodeRecord(ByteView value, const RecordExpectation& expect, std::string_view where,
                    DecodeScratch* scratch, ByteView* payload, uint16_t* version) {
  // The checksum covers the header too, so it is checked first: a damaged byte anywhere is
  // reported as corruption, never as a newer version or another record type.
  if (value.size() >= kRecordHeaderSize) {
    uint64_t stored_sum;
    std::memcpy(&stored_sum, value.data() + 16, 8);
    if (Checksum(value.data(), value.substr(kRecordHeaderSize)) != stored_sum) {
      uint32_t stored_size;
      std::memcpy(&stored_size, value.data() + 12, 4);
      const bool truncated = stored_size != value.size() - kRecordHeaderSize;
      return Status::Corruption(std::string(where) + ": checksum mismatch in " + expect.type_name +
                                " record (" + std::to_string(value.size()) + " bytes" +
                                (truncated ? ", truncated?" : "") + ")");
    }
  }
  RecordHeader h;
  CELLAR_RETURN_IF_ERROR(DecodeRecordHeader(value, expect, where, &h));
  ByteView stored = value.substr(kRecordHeaderSize);
  if (version) *version = h.version;
  if (h.codec == Codec::kRaw) {
    *payload = stored;
    return Status::OK();
  }
  scratch->resize(h.raw_size);
  const int n = LZ4_decompress_safe(reinterpret_cast<const char*>(stored.data()),
                                    reinterpret_cast<char*>(scratch->data()), int(stored.size()),
                                    int(h.raw_size));
  if (n < 0 || uint32_t(n) != h.raw_size) {
    return Status::Corruption(std::string(where) + ": LZ4 payload of " + expect.type_name +
                              " record does not decode to its " + std::to_string(h.raw_size) +
                              " bytes");
  }
  *payload = ByteView(scratch->data(), h.raw_size);
  return Status::OK();
}

}  // namespace cellar
