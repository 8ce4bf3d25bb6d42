#include "schema/meta_records.h"

#include "engine/coding.h"
#include "schema/payload_coding.h"

namespace cellar {

void EncodeBuildingMeta(const BuildingMeta& m, std::string* out) {
  ByteWriter w(out);
  w.U32(m.format_version);
  w.String(m.units);
  PutVec3d(w, m.bounds_lo);
  PutVec3d(w, m.bounds_hi);
  w.U32(m.room_count);
  w.U32(m.light_count);
  w.U32(m.floor_count);
  w.U64(m.triangle_count);
  w.U64(m.largest_room_triangles);
  w.U32(m.largest_room);
  w.U64(m.uncompressed_room_bytes);
  w.U64(m.compressed_room_bytes);
  w.String(m.generator);
  w.String(m.generator_params);
  w.U64(m.seed);
}

Status DecodeBuildingMeta(ByteView payload, BuildingMeta* m) {
  ByteReader r(payload);
  m->format_version = r.U32();
  m->units = r.String();
  m->bounds_lo = GetVec3d(r);
  m->bounds_hi = GetVec3d(r);
  m->room_count = r.U32();
  m->light_count = r.U32();
  m->floor_count = r.U32();
  m->triangle_count = r.U64();
  m->largest_room_triangles = r.U64();
  m->largest_room = r.U32();
  m->uncompressed_room_bytes = r.U64();
  m->compressed_room_bytes = r.U64();
  m->generator = r.String();
  m->generator_params = r.String();
  m->seed = r.U64();
  if (!r.Done()) return Malformed("building meta");
  return Status::OK();
}

void EncodeView(const View& v, std::string* out) {
  ByteWriter w(out);
  w.String(v.name);
  w.U32(v.room);
  PutVec3d(w, v.eye);
  PutVec3d(w, v.target);
  PutVec3f(w, v.up);
  w.F32(v.vertical_fov_degrees);
}

Status DecodeView(ByteView payload, View* v) {
  ByteReader r(payload);
  v->name = r.String();
  v->room = r.U32();
  v->eye = GetVec3d(r);
  v->target = GetVec3d(r);
  v->up = GetVec3f(r);
  v->vertical_fov_degrees = r.F32();
  if (!r.Done()) return Malformed("view");
  return Status::OK();
}

}  // namespace cellar
