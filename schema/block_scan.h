// Private to schema/ (and to audit/, which checks stored bytes, and bench/): the scan of a room's
// blocks by key and the check of a block record, under the typed calls of building_db.h.
#pragma once

#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "engine/env.h"
#include "schema/building_db.h"
#include "schema/record_format.h"

namespace cellar {

// Checks a block record and returns its items in *items: in place in the map when the payload is
// aligned for T, otherwise copied into *fallback.
template <typename T>
Status DecodeBlock(ByteView value, const RecordFormat& format, const std::string& where,
                   std::vector<T>* fallback, MappedArray<T>* items) {
  DecodeScratch unused;  // blocks are raw; DecodeRecord only fills this for LZ4
  ByteView payload;
  CELLAR_RETURN_IF_ERROR(DecodeRecord(value, format.expect, where, &unused, &payload));
  if (!unused.empty() || payload.size() % sizeof(T) != 0) {
    return Status::Corruption(where + ": " + format.expect.type_name + " of " +
                              std::to_string(payload.size()) + " bytes is not a whole number of " +
                              std::to_string(sizeof(T)) + "-byte items");
  }
  if (MappedArray<T>::FromBytes(payload, items)) return Status::OK();
  fallback->resize(payload.size() / sizeof(T));
  if (!payload.empty()) std::memcpy(fallback->data(), payload.data(), payload.size());
  MappedArray<T>::FromBytes(ByteView(fallback->data(), payload.size()), items);
  return Status::OK();
}

// Visits every block of `room` in `table` in sequence order: fn(seq, raw value, where).
Status ForEachRoomBlock(
    const Transaction& txn, const Table& table, uint32_t room,
    const std::function<Status(uint64_t seq, ByteView value, const std::string& where)>& fn);

}  // namespace cellar
