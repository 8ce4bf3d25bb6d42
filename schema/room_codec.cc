#include "schema/room_codec.h"

#include <cstring>
#include <span>

#include "engine/coding.h"
#include "schema/payload_coding.h"

namespace cellar {

namespace {

// Room format 2: a room of fewer than 65,536 vertices (nearly every room) stores its vertex indices
// as u16, 6 bytes a triangle instead of 12, which takes about a quarter off the bytes a room load
// decodes (12 + 8 + 2 bytes a triangle on the presets: indices, vertices, material). Format 3
// stores each index as its difference from the one before it (the first from 0), modulo 2^16 or
// 2^32 at the record's width: a mesh's triangles use the vertices near those of the triangle
// before, so the differences are a few small values that LZ4 finds again and again. On Tower's
// rooms that stores 2.4 times fewer bytes than format 2 for the same decoded bytes (LZ4 then
// writes about as fast), so a load hashes and reads fewer cold pages. The arithmetic is modular,
// so every index comes back exactly, 0xFFFF (NarrowIndex) included.
template <typename Index>
void ReadIndices(ByteReader& r, bool differences, std::vector<Triangle>* out) {
  const uint32_t n = r.U32();
  const ByteView bytes = r.View(size_t(n) * 3 * sizeof(Index));
  if (!r.ok()) {
    out->clear();
    return;
  }
  // Resized (zeroed) first, then written through a pointer: appending instead kept the vector's
  // end in memory, a store and a reload per triangle that cost more than the zeroing.
  out->resize(n);
  Triangle* t = out->data();
  const uint8_t* p = bytes.data();
  Index last = 0;
  for (uint32_t i = 0; i < n; ++i, p += 3 * sizeof(Index)) {
    Index v[3];
    std::memcpy(v, p, sizeof v);
    if (differences) {
      v[0] = Index(last + v[0]);
      v[1] = Index(v[0] + v[1]);
      v[2] = Index(v[1] + v[2]);
      last = v[2];
    }
    t[i] = Triangle{{v[0], v[1], v[2]}};
  }
}

// Format 3's index stream: the triangles' indices at width Index, each less the one before.
template <typename Index>
void WriteIndexDifferences(ByteWriter& w, const std::vector<Triangle>& triangles) {
  std::vector<Index> out;
  out.reserve(triangles.size() * 3);
  for (const Triangle& t : triangles) {
    for (uint32_t v : t.v) out.push_back(sizeof(Index) == 2 ? Index(NarrowIndex(v)) : Index(v));
  }
  StoreDifferences(std::span<Index>(out));
  w.U32(uint32_t(triangles.size()));
  w.Raw(out.data(), out.size() * sizeof(Index));
}

// Room format 4 stores the vertices as three columns, every x, then every y, then every z: a
// room's vertices share a few coordinates (a wall's, a shelf's), which lie next to each other in
// a column, so LZ4 stores Tower's vertices in 27 instead of 39 MB a floor.
void WriteVertexColumns(ByteWriter& w, const std::vector<Vec3f>& vertices) {
  std::vector<float> columns(vertices.size() * 3);
  const size_t n = vertices.size();
  for (size_t i = 0; i < n; ++i) {
    columns[i] = vertices[i].x;
    columns[n + i] = vertices[i].y;
    columns[2 * n + i] = vertices[i].z;
  }
  w.U32(uint32_t(n));
  w.Raw(columns.data(), columns.size() * sizeof(float));
}
void ReadVertexColumns(ByteReader& r, std::vector<Vec3f>* out) {
  const uint32_t n = r.U32();
  const ByteView bytes = r.View(size_t(n) * 3 * sizeof(float));
  if (!r.ok()) {
    out->clear();
    return;
  }
  out->resize(n);
  Vec3f* v = out->data();
  const uint8_t* x = bytes.data();
  const uint8_t* y = x + size_t(n) * sizeof(float);
  const uint8_t* z = y + size_t(n) * sizeof(float);
  for (uint32_t i = 0; i < n; ++i) {
    std::memcpy(&v[i].x, x + i * sizeof(float), sizeof(float));
    std::memcpy(&v[i].y, y + i * sizeof(float), sizeof(float));
    std::memcpy(&v[i].z, z + i * sizeof(float), sizeof(float));
  }
}

}  // namespace

void EncodeRoom(const Room& room, std::string* out) {
  ByteWriter w(out);
  w.U32(room.id);
  w.String(room.name);
  w.U32(room.floor);
  PutVec3d(w, room.origin);
  WriteVertexColumns(w, room.vertices);
  if (NarrowVertexIndices(room.vertices.size())) {
    WriteIndexDifferences<uint16_t>(w, room.triangles);
  } else {
    WriteIndexDifferences<uint32_t>(w, room.triangles);
  }
  w.Array(room.triangle_material);
  w.U32(uint32_t(room.materials.size()));
  for (const Material& m : room.materials) {
    w.U8(uint8_t(m.kind));
    PutVec3f(w, m.albedo);
    PutVec3f(w, m.emission);
    w.String(m.name);
  }
  w.Array(room.portals);
  w.U32(uint32_t(room.lights.size()));
  for (const Light& l : room.lights) PutLight(w, l);
}

Status DecodeRoom(ByteView payload, Room* room, uint16_t version) {
  CELLAR_RETURN_IF_ERROR(DecodeRoomFields(payload, room, version));
  return room->Validate();
}

Status DecodeRoomFields(ByteView payload, Room* room, uint16_t version) {
  ByteReader r(payload);
  room->id = r.U32();
  room->name = r.String();
  room->floor = r.U32();
  room->origin = GetVec3d(r);
  if (version >= 4) {
    ReadVertexColumns(r, &room->vertices);
  } else {
    r.Array(&room->vertices);
  }
  const bool differences = version >= 3;
  if (version >= 2 && NarrowVertexIndices(room->vertices.size())) {
    ReadIndices<uint16_t>(r, differences, &room->triangles);
  } else if (differences) {
    ReadIndices<uint32_t>(r, differences, &room->triangles);
  } else {
    r.Array(&room->triangles);
  }
  r.Array(&room->triangle_material);
  uint32_t materials = r.U32();
  if (!r.ok() || materials > r.remaining()) return Malformed("room");
  room->materials.resize(materials);
  bool kinds_ok = true;
  for (Material& m : room->materials) {
    uint8_t kind = r.U8();
    kinds_ok &= kind <= uint8_t(MaterialKind::kOutside);
    m.kind = MaterialKind(kind);
    m.albedo = GetVec3f(r);
    m.emission = GetVec3f(r);
    m.name = r.String();
  }
  r.Array(&room->portals);
  uint32_t lights = r.U32();
  if (!r.ok() || lights > r.remaining()) return Malformed("room");
  room->lights.resize(lights);
  for (Light& l : room->lights) kinds_ok &= GetLight(r, &l, version >= 5);
  if (!r.Done() || !kinds_ok) return Malformed("room");
  return Status::OK();
}

void EncodeRoomFacts(const RoomFacts& f, std::string* out) {
  ByteWriter w(out);
  w.U32(f.id);
  w.String(f.name);
  w.U32(f.lights);
  w.U32(f.emitting_lights);
  w.U64(f.mirror_triangles);
  w.U8(uint8_t((f.reflects ? 1 : 0) | (f.reflecting_mirror ? 2 : 0)));
  w.Array(f.portal_neighbours);
  w.Array(f.light_powers);
}

Status DecodeRoomFacts(ByteView payload, RoomFacts* f, uint16_t version) {
  ByteReader r(payload);
  f->id = r.U32();
  f->name = r.String();
  f->lights = r.U32();
  f->emitting_lights = r.U32();
  f->mirror_triangles = r.U64();
  const uint8_t flags = r.U8();
  f->reflects = (flags & 1) != 0;
  f->reflecting_mirror = (flags & 2) != 0;
  r.Array(&f->portal_neighbours);
  f->light_powers.clear();
  if (version >= 2) r.Array(&f->light_powers);
  if (!r.Done() || flags > 3 || f->emitting_lights > f->lights ||
      (version >= 2 && f->light_powers.size() != f->lights) ||
      (f->reflecting_mirror && (f->mirror_triangles == 0 || !f->reflects))) {
    return Malformed("room facts");
  }
  return Status::OK();
}

}  // namespace cellar
