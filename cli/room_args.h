// A room as the command line names it, by number or by name (`--room 12`, `--room "F0 library"`),
// resolved in one place for every command that asks for a room.
//
// A word of decimal digits only is a room number (a room whose name is all digits is reached by
// its number); anything else is a name, matched exactly first, then ignoring case. A name no room
// has, or one that several rooms share, is an error naming the word; an unknown name suggests
// the nearest names (edit distance, ignoring case), each with its number.
#pragma once

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/status.h"
#include "schema/building_db.h"

namespace cellar {

namespace room_args_internal {

inline std::string Lower(const std::string& s) {
  std::string out = s;
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return out;
}

// Levenshtein distance, one row of the table at a time.
inline size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace room_args_internal

// Resolves `word` against the building's room names (names[i] is room i's). `option` names the
// option in errors ("--room"). Errors: NotFound "room N does not exist (the building has M rooms)"
// for a number out of range; NotFound "--room 'WORD': no room has that name; near names: 'A' (3),
// 'B' (7)" (or "...; the rooms are numbered 0 to M-1" with no near name); InvalidArgument for an
// empty word, a number too large for 32 bits, or a name that several rooms share (their numbers
// listed).
inline Status ResolveRoomName(const std::string& word, const std::vector<std::string>& names,
                              const std::string& option, uint32_t* room) {
  using namespace room_args_internal;
  if (word.empty()) return Status::InvalidArgument(option + ": empty room name");
  const uint32_t count = uint32_t(names.size());
  if (std::all_of(word.begin(), word.end(), [](unsigned char c) { return std::isdigit(c); })) {
    if (word.size() > 10 || std::stoull(word) > UINT32_MAX) {
      return Status::InvalidArgument(option + " " + word + ": not a room number");
    }
    const uint64_t n = std::stoull(word);
    if (n >= count) {
      return Status::NotFound("room " + word + " does not exist (the building has " +
                              std::to_string(count) + " rooms)");
    }
    *room = uint32_t(n);
    return Status::OK();
  }
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<uint32_t> found;
    const std::string key = pass == 0 ? word : Lower(word);
    for (uint32_t i = 0; i < count; ++i) {
      if ((pass == 0 ? names[i] : Lower(names[i])) == key) found.push_back(i);
    }
    if (found.size() == 1) {
      *room = found[0];
      return Status::OK();
    }
    if (found.size() > 1) {
      std::string list;
      for (size_t k = 0; k < found.size() && k < 8; ++k) {
        list += (k ? ", " : "") + std::to_string(found[k]);
      }
      if (found.size() > 8) list += ", ...";
      return Status::InvalidArgument(option + " '" + word + "': " + std::to_string(found.size()) +
                                     " rooms have that name (numbers " + list +
                                     "); give the number");
    }
  }
  // The nearest names: within a third of the word's length (at least 2 edits), or containing it.
  const std::string key = Lower(word);
  std::vector<std::pair<size_t, uint32_t>> near;
  for (uint32_t i = 0; i < count; ++i) {
    const std::string name = Lower(names[i]);
    size_t d = EditDistance(key, name);
    if (name.find(key) != std::string::npos || key.find(name) != std::string::npos) {
      d = std::min<size_t>(d, 1);
    }
    if (!name.empty() && d <= std::max<size_t>(2, key.size() / 3)) near.push_back({d, i});
  }
  std::stable_sort(near.begin(), near.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::string hint;
  for (size_t k = 0; k < near.size() && k < 3; ++k) {
    hint += std::string(k ? ", " : "") + "'" + names[near[k].second] + "' (" +
            std::to_string(near[k].second) + ")";
  }
  return Status::NotFound(
      option + " '" + word + "': no room has that name; " +
      (hint.empty() ? "the rooms are numbered 0 to " + std::to_string(count == 0 ? 0 : count - 1)
                    : "near names: " + hint));
}

// Every room's name, in room order (names[i] is room i's), from the rooms' facts records (the
// rooms' own records in a database that has none).
inline Status ReadRoomNames(BuildingDb& db, std::vector<std::string>* names) {
  ReadTransaction txn;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&txn));
  names->assign(db.meta().room_count, std::string());
  for (uint32_t i = 0; i < db.meta().room_count; ++i) {
    RoomFacts facts;
    Status s = ReadRoomFacts(txn, db.tables(), i, &facts);
    if (s.IsNotFound()) {  // a database older than the facts records: the room's own record
      Room r;
      CELLAR_RETURN_IF_ERROR(ReadRoom(txn, db.tables(), i, &r));
      facts.name = r.name;
    } else if (!s.ok()) {
      return s;
    }
    (*names)[i] = facts.name;
  }
  return Status::OK();
}

// ResolveRoomName against `db`'s rooms.
inline Status ResolveRoom(BuildingDb& db, const std::string& word, const std::string& option,
                          uint32_t* room) {
  std::vector<std::string> names;
  CELLAR_RETURN_IF_ERROR(ReadRoomNames(db, &names));
  return ResolveRoomName(word, names, option, room);
}

}  // namespace cellar
