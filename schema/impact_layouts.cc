#include "schema/impact_layouts.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "base/check.h"
#include "engine/coding.h"
#include "schema/record_format.h"

namespace cellar {
namespace {

constexpr RecordFormat MakeImpactFormat(RecordType type, const char* name) {
  return RecordFormat{type, 1, Codec::kRaw, RecordExpectation{uint16_t(type), 1, 1, name}};
}

// The on-disk elements. Plain structs of bytes in little-endian order (like every hot record,
// they are written as laid out in memory on a little-endian machine; see photon_packing.h).
struct Jensen20Impact {
  float position[3];
  uint8_t power[4];  // RGBE
  uint8_t theta, phi;
  uint8_t bounce;
  uint8_t kd_axis;
};
static_assert(sizeof(Jensen20Impact) == 20);

struct Quantized16Impact {
  uint16_t position[3];  // over the block's QuantizedBlockFrame
  uint8_t power[4];      // RGBE
  uint8_t theta, phi;
  int8_t normal[2];  // octahedral, +-127; -128 both: no normal
  uint8_t bounce;
  uint8_t kd_axis;
};
static_assert(sizeof(Quantized16Impact) == 16);

constexpr int8_t kNoNormal8 = INT8_MIN;

// i16 octahedral coordinate (+-32767) to i8 (+-127) and back, rounding to nearest. The octahedral
// map is linear in each coordinate, so rescaling is exact up to the rounding.
int8_t Narrow(int16_t v) {
  const int r = int(std::lround(double(v) * (127.0 / 32767.0)));
  return int8_t(std::clamp(r, -127, 127));
}
int16_t Widen(int8_t v) { return int16_t(std::lround(double(v) * (32767.0 / 127.0))); }

void EncodeJensen20(const PhotonImpact* in, size_t count, uint8_t* out) {
  for (size_t i = 0; i < count; ++i) {
    const PhotonImpact& p = in[i];
    Jensen20Impact j;
    std::memcpy(j.position, p.position, sizeof j.position);
    std::memcpy(j.power, p.power, 4);
    j.theta = p.theta;
    j.phi = p.phi;
    j.bounce = p.bounce;
    j.kd_axis = p.kd_axis;
    std::memcpy(out + i * sizeof j, &j, sizeof j);
  }
}

void DecodeJensen20(const uint8_t* in, size_t count, PhotonImpact* out) {
  for (size_t i = 0; i < count; ++i) {
    Jensen20Impact j;
    std::memcpy(&j, in + i * sizeof j, sizeof j);
    PhotonImpact& p = out[i];
    std::memcpy(p.position, j.position, sizeof j.position);
    std::memcpy(p.power, j.power, 4);
    p.theta = j.theta;
    p.phi = j.phi;
    p.kd_axis = j.kd_axis;
    p.bounce = j.bounce;
    p.normal[0] = p.normal[1] = kNoNormal;
  }
}

QuantizedBlockFrame FrameOf(const PhotonImpact* in, size_t count) {
  QuantizedBlockFrame f{};
  float hi[3] = {0, 0, 0};
  if (count > 0) {
    for (int a = 0; a < 3; ++a) f.lo[a] = hi[a] = in[0].position[a];
  }
  for (size_t i = 1; i < count; ++i) {
    for (int a = 0; a < 3; ++a) {
      f.lo[a] = std::min(f.lo[a], in[i].position[a]);
      hi[a] = std::max(hi[a], in[i].position[a]);
    }
  }
  for (int a = 0; a < 3; ++a) f.step[a] = (hi[a] - f.lo[a]) / 65535.0f;
  return f;
}

void EncodeQuantized16(const QuantizedBlockFrame& f, const PhotonImpact* in, size_t count,
                       uint8_t* out) {
  float inv[3];
  for (int a = 0; a < 3; ++a) inv[a] = f.step[a] > 0 ? 1.0f / f.step[a] : 0.0f;
  for (size_t i = 0; i < count; ++i) {
    const PhotonImpact& p = in[i];
    Quantized16Impact q;
    for (int a = 0; a < 3; ++a) {
      const float t = (p.position[a] - f.lo[a]) * inv[a] + 0.5f;
      q.position[a] = uint16_t(std::clamp(t, 0.0f, 65535.0f));  // truncation of t: rounding
    }
    std::memcpy(q.power, p.power, 4);
    q.theta = p.theta;
    q.phi = p.phi;
    if (HasNormal(p)) {
      q.normal[0] = Narrow(p.normal[0]);
      q.normal[1] = Narrow(p.normal[1]);
    } else {
      q.normal[0] = q.normal[1] = kNoNormal8;
    }
    q.bounce = p.bounce;
    q.kd_axis = p.kd_axis;
    std::memcpy(out + i * sizeof q, &q, sizeof q);
  }
}

void DecodeQuantized16(const QuantizedBlockFrame& f, const uint8_t* in, size_t count,
                       PhotonImpact* out) {
  for (size_t i = 0; i < count; ++i) {
    Quantized16Impact q;
    std::memcpy(&q, in + i * sizeof q, sizeof q);
    PhotonImpact& p = out[i];
    for (int a = 0; a < 3; ++a) p.position[a] = f.lo[a] + float(q.position[a]) * f.step[a];
    std::memcpy(p.power, q.power, 4);
    p.theta = q.theta;
    p.phi = q.phi;
    p.kd_axis = q.kd_axis;
    p.bounce = q.bounce;
    if (q.normal[0] == kNoNormal8) {
      p.normal[0] = p.normal[1] = kNoNormal;
    } else {
      p.normal[0] = Widen(q.normal[0]);
      p.normal[1] = Widen(q.normal[1]);
    }
  }
}

// room16: a PhotonNode in the room's frame whose top four bits, the kd axis and bounce of a map
// node, hold the caustic flag (bit 60 of the word) and the bounce saturated at 7 (bits 61-63)
// instead. A block's impacts are never kd nodes, so nothing else is lost.
constexpr int kRoom16CausticShift = 28;  // in bits[1]
constexpr int kRoom16BounceShift = 29;
constexpr uint8_t kRoom16MaxBounce = 7;

void EncodeRoom16(const PhotonFrame& f, const PhotonImpact* in, size_t count, uint8_t* out) {
  const NodeEncoder encoder(f);
  for (size_t i = 0; i < count; ++i) {
    const PhotonImpact& p = in[i];
    PhotonNode n = encoder.Encode(p);
    const uint32_t caustic = (p.kd_axis & kImpactCausticFlag) ? 1 : 0;
    const uint32_t bounce = std::min(p.bounce, kRoom16MaxBounce);
    n.bits[1] = (n.bits[1] & 0x0FFFFFFFu) | (caustic << kRoom16CausticShift) |
                (bounce << kRoom16BounceShift);
    std::memcpy(out + i * sizeof n, &n, sizeof n);
  }
}

void DecodeRoom16(const PhotonFrame& f, const uint8_t* in, size_t count, PhotonImpact* out) {
  for (size_t i = 0; i < count; ++i) {
    PhotonNode n;
    std::memcpy(&n, in + i * sizeof n, sizeof n);
    PhotonImpact& p = out[i];
    p = DecodeNode(f, n);
    const bool caustic = (n.bits[1] >> kRoom16CausticShift) & 1;
    p.kd_axis = uint8_t(kKdLeaf | (caustic ? kImpactCausticFlag : 0));
    p.bounce = uint8_t(n.bits[1] >> kRoom16BounceShift);
  }
}

bool FormatOfType(uint16_t type, ImpactLayout* layout) {
  switch (RecordType(type)) {
    case RecordType::kImpactBlock:
      *layout = ImpactLayout::kCellar24;
      return true;
    case RecordType::kImpactBlockJensen20:
      *layout = ImpactLayout::kJensen20;
      return true;
    case RecordType::kImpactBlockQuantized16:
      *layout = ImpactLayout::kQuantized16;
      return true;
    case RecordType::kImpactBlockRoom16:
      *layout = ImpactLayout::kRoom16;
      return true;
    default:
      return false;
  }
}

// The layout named by the header's type field; a value too short or of another type is checked
// against cellar24's expectation so that the message says what was expected.
ImpactLayout LayoutOfValue(ByteView value) {
  ImpactLayout layout = ImpactLayout::kCellar24;
  if (value.size() >= 2) {
    uint16_t type;
    std::memcpy(&type, value.data(), 2);
    FormatOfType(type, &layout);
  }
  return layout;
}

Status NotWhole(std::string_view where, const RecordFormat& f, size_t bytes, size_t record) {
  return Status::Corruption(std::string(where) + ": " + f.expect.type_name + " of " +
                            std::to_string(bytes) + " bytes is not a whole number of " +
                            std::to_string(record) + "-byte impacts");
}

}  // namespace

const RecordFormat kImpactBlockJensen20Format =
    MakeImpactFormat(RecordType::kImpactBlockJensen20, "jensen20 impact block");
const RecordFormat kImpactBlockQuantized16Format =
    MakeImpactFormat(RecordType::kImpactBlockQuantized16, "quantized16 impact block");
const RecordFormat kImpactBlockRoom16Format =
    MakeImpactFormat(RecordType::kImpactBlockRoom16, "room16 impact block");

const char* ImpactLayoutName(ImpactLayout layout) {
  switch (layout) {
    case ImpactLayout::kCellar24:
      return "cellar24";
    case ImpactLayout::kJensen20:
      return "jensen20";
    case ImpactLayout::kQuantized16:
      return "quantized16";
    case ImpactLayout::kRoom16:
      return "room16";
  }
  return "unknown";
}

bool ParseImpactLayout(std::string_view name, ImpactLayout* layout) {
  for (uint8_t i = 0; i < kImpactLayoutCount; ++i) {
    if (name == ImpactLayoutName(ImpactLayout(i))) {
      *layout = ImpactLayout(i);
      return true;
    }
  }
  return false;
}

const char* ImpactCodecName(Codec codec) { return codec == Codec::kLz4 ? "lz4" : "raw"; }

bool ParseImpactCodec(std::string_view name, Codec* codec) {
  if (name == "raw") {
    *codec = Codec::kRaw;
  } else if (name == "lz4") {
    *codec = Codec::kLz4;
  } else {
    return false;
  }
  return true;
}

std::string ImpactBlockCodingName(const ImpactBlockCoding& coding) {
  std::string s = ImpactLayoutName(coding.layout);
  if (coding.codec == Codec::kLz4) s += "+lz4";
  return s;
}

size_t ImpactRecordBytes(ImpactLayout layout) {
  switch (layout) {
    case ImpactLayout::kCellar24:
      return sizeof(PhotonImpact);
    case ImpactLayout::kJensen20:
      return sizeof(Jensen20Impact);
    case ImpactLayout::kQuantized16:
      return sizeof(Quantized16Impact);
    case ImpactLayout::kRoom16:
      return sizeof(PhotonNode);
  }
  return sizeof(PhotonImpact);
}

size_t ImpactPayloadHeaderBytes(ImpactLayout layout) {
  switch (layout) {
    case ImpactLayout::kQuantized16:
      return sizeof(QuantizedBlockFrame);
    case ImpactLayout::kRoom16:
      return sizeof(PhotonFrame);
    default:
      return 0;
  }
}

const RecordFormat& ImpactBlockFormat(ImpactLayout layout) {
  switch (layout) {
    case ImpactLayout::kCellar24:
      return kImpactBlockFormat;
    case ImpactLayout::kJensen20:
      return kImpactBlockJensen20Format;
    case ImpactLayout::kQuantized16:
      return kImpactBlockQuantized16Format;
    case ImpactLayout::kRoom16:
      return kImpactBlockRoom16Format;
  }
  return kImpactBlockFormat;
}

PhotonFrame RoomImpactFrame(const Bounds3f& bounds) {
  if (bounds.Empty()) return PhotonFrame{};
  const float lo[3] = {bounds.lo.x, bounds.lo.y, bounds.lo.z};
  const float hi[3] = {bounds.hi.x, bounds.hi.y, bounds.hi.z};
  return FrameOverBounds(lo, hi);
}

void EncodeImpactPayload(ImpactLayout layout, const PhotonImpact* impacts, size_t count,
                         const PhotonFrame* room_frame, std::string* out) {
  const size_t header = ImpactPayloadHeaderBytes(layout);
  const size_t start = out->size();
  out->resize(start + header + count * ImpactRecordBytes(layout));
  uint8_t* dst = reinterpret_cast<uint8_t*>(out->data()) + start;
  switch (layout) {
    case ImpactLayout::kCellar24:
      if (count > 0) std::memcpy(dst, impacts, count * sizeof(PhotonImpact));
      break;
    case ImpactLayout::kJensen20:
      EncodeJensen20(impacts, count, dst);
      break;
    case ImpactLayout::kQuantized16: {
      const QuantizedBlockFrame f = FrameOf(impacts, count);
      std::memcpy(dst, &f, sizeof f);
      EncodeQuantized16(f, impacts, count, dst + header);
      break;
    }
    case ImpactLayout::kRoom16:
      CELLAR_CHECK(room_frame != nullptr && FrameIsValid(*room_frame));
      std::memcpy(dst, room_frame, sizeof *room_frame);
      EncodeRoom16(*room_frame, impacts, count, dst + header);
      break;
  }
}

void EncodeImpactBlockRecord(const ImpactBlockCoding& coding, const PhotonImpact* impacts,
                             size_t count, const PhotonFrame* room_frame, std::string* out) {
  const RecordFormat& f = ImpactBlockFormat(coding.layout);
  if (coding.layout == ImpactLayout::kCellar24 && coding.codec == Codec::kRaw) {
    EncodeRecord(uint16_t(f.type), f.version, Codec::kRaw,
                 ByteView(impacts, count * sizeof(PhotonImpact)), out);
    return;
  }
  std::string payload;
  EncodeImpactPayload(coding.layout, impacts, count, room_frame, &payload);
  EncodeRecord(uint16_t(f.type), f.version, coding.codec, payload, out);
}

Status DecodeImpactBlock(ByteView value, std::string_view where, ImpactBlockScratch* scratch,
                         MappedArray<PhotonImpact>* impacts, ImpactBlockCoding* coding) {
  const ImpactLayout layout = LayoutOfValue(value);
  const RecordFormat& f = ImpactBlockFormat(layout);
  ByteView payload;
  CELLAR_RETURN_IF_ERROR(DecodeRecord(value, f.expect, where, &scratch->payload, &payload));
  if (coding) {  // the checksum held: the header is read again only for its codec
    RecordHeader h;
    CELLAR_RETURN_IF_ERROR(DecodeRecordHeader(value, f.expect, where, &h));
    *coding = ImpactBlockCoding{layout, h.codec};
  }
  const size_t header = ImpactPayloadHeaderBytes(layout);
  const size_t record = ImpactRecordBytes(layout);
  if (payload.size() < header || (payload.size() - header) % record != 0) {
    return NotWhole(where, f, payload.size(), record);
  }
  const size_t count = (payload.size() - header) / record;
  if (layout == ImpactLayout::kCellar24) {
    if (MappedArray<PhotonImpact>::FromBytes(payload, impacts)) return Status::OK();
    scratch->impacts.resize(count);
    if (count > 0) std::memcpy(scratch->impacts.data(), payload.data(), payload.size());
  } else {
    scratch->impacts.resize(count);
    if (layout == ImpactLayout::kJensen20) {
      DecodeJensen20(payload.data(), count, scratch->impacts.data());
    } else if (layout == ImpactLayout::kRoom16) {
      PhotonFrame frame;
      std::memcpy(&frame, payload.data(), sizeof frame);
      if (!FrameIsValid(frame)) {
        return Status::Corruption(std::string(where) + ": " + f.expect.type_name +
                                  " has a non-finite or negative room frame");
      }
      DecodeRoom16(frame, payload.data() + header, count, scratch->impacts.data());
    } else {
      QuantizedBlockFrame frame;
      std::memcpy(&frame, payload.data(), sizeof frame);
      for (int a = 0; a < 3; ++a) {
        if (!std::isfinite(frame.lo[a]) || !(frame.step[a] >= 0) || !std::isfinite(frame.step[a])) {
          return Status::Corruption(std::string(where) + ": " + f.expect.type_name +
                                    " has a non-finite or negative frame (axis " +
                                    std::to_string(a) + ")");
        }
      }
      DecodeQuantized16(frame, payload.data() + header, count, scratch->impacts.data());
    }
  }
  MappedArray<PhotonImpact>::FromBytes(
      ByteView(scratch->impacts.data(), count * sizeof(PhotonImpact)), impacts);
  return Status::OK();
}

Status PeekImpactBlockCount(ByteView value, std::string_view where, uint64_t* count) {
  const ImpactLayout layout = LayoutOfValue(value);
  const RecordFormat& f = ImpactBlockFormat(layout);
  RecordHeader h;
  CELLAR_RETURN_IF_ERROR(DecodeRecordHeader(value, f.expect, where, &h));
  const size_t header = ImpactPayloadHeaderBytes(layout);
  const size_t record = ImpactRecordBytes(layout);
  if (h.raw_size < header || (h.raw_size - header) % record != 0) {
    return NotWhole(where, f, h.raw_size, record);
  }
  *count = (h.raw_size - header) / record;
  return Status::OK();
}

}  // namespace cellar
