// The payload codecs of a room's two records: the room (its formats 1 to 5: vertex index width,
// index differences, vertex columns) and its facts. The contract is record_format.h's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "engine/bytes.h"
#include "engine/status.h"
#include "schema/room.h"

namespace cellar {

void EncodeRoom(const Room& r, std::string* out);
// Decodes a room and checks it with Room::Validate. DecodeRoomFields skips the check: only for a
// payload whose bytes are those of a room that passed it (see ValidatedRooms).
// `version` is the record's format version (1 stores every vertex index as u32; 2 as u16 when
// the room has fewer than 65,536 vertices, NarrowVertexIndices; 3 at 2's width, each index as its
// difference from the one before; 4 as 3, with the vertices as three columns: x, y, z; 5 as 4,
// and a light may be kGoniometric, its intensity table after its power: a record of 1 to 4 with
// that kind is refused as malformed).
Status DecodeRoom(ByteView payload, Room* r, uint16_t version = 5);
Status DecodeRoomFields(ByteView payload, Room* r, uint16_t version = 5);
// Strictly fewer than 65,536: an index the encoder cannot narrow (only an invalid room has one)
// is written as 0xFFFF, which is then out of range too, and Validate still refuses the room.
inline bool NarrowVertexIndices(size_t vertex_count) { return vertex_count < 65536; }

void EncodeRoomFacts(const RoomFacts& f, std::string* out);
// `version` 1 has no light powers (light_powers stays empty); 2 has them after the neighbours.
Status DecodeRoomFacts(ByteView payload, RoomFacts* f, uint16_t version = 2);

}  // namespace cellar
