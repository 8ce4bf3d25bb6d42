// Private to schema/: the pieces of payload coding that several record codecs share (vectors,
// lights, narrowed indices, stored differences). Bytes themselves go through engine/coding.h.
#pragma once

#include <algorithm>
#include <cstring>
#include <cstdint>
#include <span>
#include <string>

#include "engine/coding.h"
#include "engine/status.h"
#include "schema/room.h"
#include "schema/vec.h"

namespace cellar {

inline Status Malformed(const char* what) {
  return Status::Corruption(std::string(what) + " record payload is malformed or truncated");
}

inline void PutVec3f(ByteWriter& w, Vec3f v) {
  w.F32(v.x);
  w.F32(v.y);
  w.F32(v.z);
}
inline Vec3f GetVec3f(ByteReader& r) {
  Vec3f v;
  v.x = r.F32();
  v.y = r.F32();
  v.z = r.F32();
  return v;
}
inline void PutVec3d(ByteWriter& w, Vec3d v) {
  w.F64(v.x);
  w.F64(v.y);
  w.F64(v.z);
}
inline Vec3d GetVec3d(ByteReader& r) {
  Vec3d v;
  v.x = r.F64();
  v.y = r.F64();
  v.z = r.F64();
  return v;
}

inline void PutLight(ByteWriter& w, const Light& l) {
  w.U32(l.id);
  w.U8(uint8_t(l.kind));
  PutVec3f(w, l.position);
  PutVec3f(w, l.edge_u);
  PutVec3f(w, l.edge_v);
  PutVec3f(w, l.power);
  if (l.kind == LightKind::kGoniometric) {
    // The intensity table: u32 counts, then the angles and the values (IntensityTable::Make's).
    const IntensityTable* t = l.intensity.get();
    const uint32_t nt = t ? uint32_t(t->theta_deg().size()) : 0;
    const uint32_t np = t ? uint32_t(t->phi_deg().size()) : 0;
    w.U32(nt);
    w.U32(np);
    if (t) {
      w.Raw(t->theta_deg().data(), nt * sizeof(float));
      w.Raw(t->phi_deg().data(), np * sizeof(float));
      w.Raw(t->candela().data(), size_t(nt) * np * sizeof(float));
    }
  }
}
// `goniometric`: whether the record's version may hold kGoniometric lights (room format 5,
// light visibility 2); a reader of an older version refuses the kind.
inline bool GetLight(ByteReader& r, Light* l, bool goniometric = true) {
  l->id = r.U32();
  uint8_t kind = r.U8();
  l->kind = LightKind(kind);
  l->position = GetVec3f(r);
  l->edge_u = GetVec3f(r);
  l->edge_v = GetVec3f(r);
  l->power = GetVec3f(r);
  l->intensity.reset();
  if (kind == uint8_t(LightKind::kGoniometric) && goniometric) {
    const uint32_t nt = r.U32(), np = r.U32();
    if (!r.ok() || nt > IntensityTable::kMaxAngles || np > IntensityTable::kMaxAngles ||
        (uint64_t(nt) + np + uint64_t(nt) * np) * sizeof(float) > r.remaining()) {
      return false;  // also what keeps a corrupt count from allocating
    }
    auto floats = [&](size_t n) {
      std::vector<float> v(n);
      const ByteView b = r.View(n * sizeof(float));
      if (r.ok() && n > 0) std::memcpy(v.data(), b.data(), n * sizeof(float));
      return v;
    };
    std::vector<float> theta = floats(nt), phi = floats(np), candela = floats(size_t(nt) * np);
    if (!r.ok()) return false;
    return IntensityTable::Make(std::move(theta), std::move(phi), std::move(candela),
                                &l->intensity)
        .ok();
  }
  return kind <= uint8_t(LightKind::kRect);
}

// An index written as u16 (room and grid format 2, where every valid index fits): one that does
// not fit, which only an invalid room or grid holds, becomes 0xFFFF, out of range in turn, so the
// reader still refuses it instead of reading another, valid index.
inline uint16_t NarrowIndex(uint32_t index) { return uint16_t(std::min<uint32_t>(index, 0xFFFF)); }

// Grid format 3 stores its cell offsets and triangle indices as differences: each value less
// the one before it (the first less 0), modulo 2^(8 sizeof(T)). Offsets grow by a cell's few
// references and a cell's indices ascend by small steps, so the differences are small values
// that repeat, which LZ4 stores in about a third of the bytes (Tower: 20.8 instead of 67.2 MB of
// grids a floor). Modular, so restoring gives back every value exactly, a wild one included.
template <typename T>
void StoreDifferences(std::span<T> values) {
  T last = 0;
  for (T& v : values) {
    const T value = v;
    v = T(value - last);
    last = value;
  }
}
template <typename T>
void RestoreDifferences(std::span<T> values) {
  T last = 0;
  for (T& v : values) {
    last = T(last + v);
    v = last;
  }
}

}  // namespace cellar
