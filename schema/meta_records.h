// The building's meta records: its description ("building", BuildingMeta, with the format
// version of the database) and the named cameras its generator placed ("view/" + name, View),
// each with its payload codec (the contract in record_format.h).
#pragma once

#include <cstdint>
#include <string>

#include "engine/bytes.h"
#include "engine/status.h"
#include "schema/vec.h"

namespace cellar {

// The building format this build writes and reads. A database whose meta says more is refused.
// 2: rooms have facts records (RoomFacts) beside them; a version 1 database has none, and its
// readers decode the rooms instead.
inline constexpr uint32_t kBuildingFormatVersion = 2;

// ---------------------------------------------------------------------------------------------
// meta: "building"

struct BuildingMeta {
  uint32_t format_version = kBuildingFormatVersion;
  std::string units = "metres";
  Vec3d bounds_lo, bounds_hi;  // world coordinates
  uint32_t room_count = 0;
  uint32_t light_count = 0;
  uint32_t floor_count = 0;
  uint64_t triangle_count = 0;          // portal triangles excluded
  uint64_t largest_room_triangles = 0;  // portal triangles excluded
  uint32_t largest_room = 0;
  uint64_t uncompressed_room_bytes = 0;  // sum of room payloads before LZ4
  uint64_t compressed_room_bytes = 0;    // and after
  std::string generator;                 // preset name, e.g. "lshape"
  std::string generator_params;          // JSON object, e.g. {"seed":1,"floors":2}
  uint64_t seed = 0;
};

// ---------------------------------------------------------------------------------------------
// meta: "view/" + name: a named camera placed by the building's generator

struct View {
  std::string name;
  uint32_t room = 0;  // the room the eye is in
  Vec3d eye, target;  // world coordinates
  Vec3f up{0, 0, 1};
  float vertical_fov_degrees = 60.0f;
};

void EncodeBuildingMeta(const BuildingMeta& m, std::string* out);
Status DecodeBuildingMeta(ByteView payload, BuildingMeta* m);

void EncodeView(const View& v, std::string* out);
Status DecodeView(ByteView payload, View* v);

}  // namespace cellar
