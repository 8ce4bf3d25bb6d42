#include "schema/trace_records.h"

#include "engine/coding.h"
#include "schema/payload_coding.h"

namespace cellar {

void EncodeLightVisibility(const std::vector<VisibleLight>& v, std::string* out) {
  ByteWriter w(out);
  w.U32(uint32_t(v.size()));
  for (const VisibleLight& l : v) {
    w.U32(l.room);
    PutVec3d(w, l.room_origin);
    PutLight(w, l.light);
  }
}

Status DecodeLightVisibility(ByteView payload, std::vector<VisibleLight>* v, uint16_t version) {
  ByteReader r(payload);
  uint32_t n = r.U32();
  if (!r.ok() || n > r.remaining()) return Malformed("light visibility");
  v->resize(n);
  bool ok = true;
  for (VisibleLight& l : *v) {
    l.room = r.U32();
    l.room_origin = GetVec3d(r);
    ok &= GetLight(r, &l.light, version >= 2);
  }
  if (!r.Done() || !ok) return Malformed("light visibility");
  return Status::OK();
}

void EncodeLightRayProgress(const LightRayProgress& p, std::string* out) {
  ByteWriter w(out);
  w.U32(p.samples_per_portal);
  w.U32(p.next_room);
}

Status DecodeLightRayProgress(ByteView payload, LightRayProgress* p) {
  ByteReader r(payload);
  p->samples_per_portal = r.U32();
  p->next_room = r.U32();
  if (!r.Done() || p->samples_per_portal == 0) return Malformed("light ray progress");
  return Status::OK();
}

void EncodeTraceConfig(const TraceConfig& c, std::string* out) {
  ByteWriter w(out);
  w.U64(c.seed);
  w.U32(c.photons_per_light);
  w.U32(c.max_bounces);
  w.U32(c.pending_block_photons);
  w.U32(c.portal_rows);
  w.U64(c.next_sequence);
  w.U8(uint8_t(c.impact_layout));
  w.U8(uint8_t(c.impact_codec));
  w.U16(0);
}

Status DecodeTraceConfig(ByteView payload, TraceConfig* c, uint16_t version) {
  ByteReader r(payload);
  c->seed = r.U64();
  c->photons_per_light = r.U32();
  c->max_bounces = r.U32();
  c->pending_block_photons = r.U32();
  c->portal_rows = r.U32();
  c->next_sequence = r.U64();
  c->impact_layout = ImpactLayout::kCellar24;
  c->impact_codec = Codec::kRaw;
  if (version >= 2) {
    const uint8_t layout = r.U8(), codec = r.U8();
    const uint16_t zero = r.U16();
    if (layout >= kImpactLayoutCount || codec > uint8_t(Codec::kLz4) || zero != 0) {
      return Status::Corruption("trace configuration names impact layout " +
                                std::to_string(layout) + " and codec " + std::to_string(codec) +
                                ", which this build does not know");
    }
    c->impact_layout = ImpactLayout(layout);
    c->impact_codec = Codec(codec);
  }
  if (!r.Done()) return Malformed("trace configuration");
  return Status::OK();
}

void EncodeEmissionProgress(const EmissionProgress& e, std::string* out) {
  ByteWriter(out).Array(e.emitted);
}

Status DecodeEmissionProgress(ByteView payload, EmissionProgress* e) {
  ByteReader r(payload);
  r.Array(&e->emitted);
  if (!r.Done()) return Malformed("emission progress");
  return Status::OK();
}

}  // namespace cellar
