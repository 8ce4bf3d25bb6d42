// Impact record layouts: how the photon impacts of an impact block are laid out on disk.
//
// A trace chooses one layout and one codec for all its impact blocks (TraceConfig::impact_layout
// and impact_codec, `cellar trace --impact-layout L --impact-blocks raw|lz4`). Every layout is its
// own versioned record type, drawn in docs/record-format.md:
//
//   cellar24     (type 5, 24 bytes)  the native PhotonImpact: float position, RGBE power, theta/phi
//                                    bytes, kd axis, bounce, octahedral normal (2 x i16). Read in
//                                    place from the map when raw and aligned (zero copy).
//   jensen20     (type 13, 20 bytes) Jensen's photon: float position, RGBE, theta/phi, then the
//                                    bounce and kd-axis bytes (his 16-bit flag). No surface
//                                    normal: decoded impacts carry kNoNormal, and the photon map's
//                                    normal rejection falls back to the direction test (a photon
//                                    counts when it arrived against the query's normal), which
//                                    accepts photons of a nearby surface that faces the same way
//                                    at any angle up to 90 degrees, not 60 (render/photon_map.h).
//   quantized16  (type 14, 16 bytes) positions as 3 x u16 over the block's bounding box (inside the
//                                    room's bounds: the error is at most half of extent / 65535
//                                    per axis, 76 um in a typical 10 m room, 1.2 mm along the
//                                    157 m tower corridor, the largest room generated), RGBE
//                                    power and theta/phi bytes as in cellar24 (lossless), the
//                                    normal octahedral in 2 x i8 (error below 0.0168 rad, about
//                                    1 degree), bounce and kd axis.
//   room16       (type 17, 16 bytes) the default. Positions as 20-bit integers over the room's
//                                    PhotonFrame (RoomImpactFrame: the bounds of the room's
//                                    vertices, stored at the head of every block), packed like a
//                                    map's PhotonNode: the error is at most half of extent /
//                                    1,048,575 per axis (5 um in a 10 m room, 75 um along the
//                                    157 m tower corridor). Power and direction lossless, the
//                                    normal as in quantized16, the bounce saturated at 7, the
//                                    caustic flag kept. The frame depends on the room alone, so a
//                                    block's bytes do not depend on how visits cut the blocks
//                                    (thread count, kills, resumes), which quantized16's per-block
//                                    frame does.
//
// Each may be stored raw or LZ4-compressed (the record header's codec field). Decoding always
// goes through DecodeImpactBlock: it hands out a view of PhotonImpact, in place for raw cellar24,
// and decoded into the caller's scratch for every other layout or codec. No other code reads the
// bytes of an impact block.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/bytes.h"
#include "engine/record.h"
#include "engine/status.h"
#include "schema/photon_packing.h"

namespace cellar {

struct RecordFormat;  // schema/record_format.h, private to schema/

extern const RecordFormat kImpactBlockJensen20Format;     // type 13
extern const RecordFormat kImpactBlockQuantized16Format;  // type 14

// How a trace stores its impacts.
struct ImpactBlockCoding {
  ImpactLayout layout = ImpactLayout::kCellar24;
  Codec codec = Codec::kRaw;
  bool operator==(const ImpactBlockCoding&) const = default;
};

// What a new trace uses unless told otherwise (chosen from bench_storage; docs/storage-layouts.md).
inline constexpr ImpactBlockCoding kDefaultImpactBlockCoding{ImpactLayout::kRoom16, Codec::kRaw};

// "cellar24", "jensen20", "quantized16", "room16".
const char* ImpactLayoutName(ImpactLayout layout);
// False for an unknown name.
bool ParseImpactLayout(std::string_view name, ImpactLayout* layout);
// "raw", "lz4".
const char* ImpactCodecName(Codec codec);
bool ParseImpactCodec(std::string_view name, Codec* codec);
// "quantized16+lz4", "cellar24" (raw is left out).
std::string ImpactBlockCodingName(const ImpactBlockCoding& coding);

// Bytes of one impact in the layout (24, 20, 16, 16) and of the payload header that precedes the
// impacts (0, 0, 24, 24).
size_t ImpactRecordBytes(ImpactLayout layout);
size_t ImpactPayloadHeaderBytes(ImpactLayout layout);
const RecordFormat& ImpactBlockFormat(ImpactLayout layout);

// quantized16's payload header: impact i's coordinate a is lo[a] + q[a] * step[a].
struct QuantizedBlockFrame {
  float lo[3];
  float step[3];  // (hi - lo) / 65535 over the block's impacts; 0 when they share the coordinate
};
static_assert(sizeof(QuantizedBlockFrame) == 24);

// room16's frame for a room whose vertices span `bounds` (an empty box gives the frame at 0): the
// one PhotonFrame every block of the room is written in.
PhotonFrame RoomImpactFrame(const Bounds3f& bounds);

// Appends the payload (no record header) of `count` impacts in `layout` to *out. `room_frame` is
// room16's frame (RoomImpactFrame of the impacts' room; other layouts ignore it, and may be given
// null): positions outside it are clamped to it.
// REQUIRES: finite positions (the tracer's impacts always are); a valid frame for room16.
void EncodeImpactPayload(ImpactLayout layout, const PhotonImpact* impacts, size_t count,
                         const PhotonFrame* room_frame, std::string* out);

// Appends the whole record (header, then the payload raw or LZ4) to *out. An LZ4 block that would
// not shrink is stored raw (engine/record.h); readers follow the header.
void EncodeImpactBlockRecord(const ImpactBlockCoding& coding, const PhotonImpact* impacts,
                             size_t count, const PhotonFrame* room_frame, std::string* out);

// Reusable memory of DecodeImpactBlock. One scratch serves one block at a time.
struct ImpactBlockScratch {
  DecodeScratch payload;              // an LZ4 payload, decompressed
  std::vector<PhotonImpact> impacts;  // impacts decoded from a non-native layout, or misaligned
};

// Checks an impact block record of any layout (type, version, codec, checksum, payload size, a
// quantized or room frame of finite numbers) and gives its impacts as PhotonImpact in *impacts: in place in
// `value` for an aligned raw cellar24 block, otherwise decoded into *scratch. The view lives as
// long as `value` (see engine/bytes.h) and until *scratch is used again. *coding, when not null,
// receives the block's layout and codec. Errors are Corruption or VersionMismatch naming `where`.
Status DecodeImpactBlock(ByteView value, std::string_view where, ImpactBlockScratch* scratch,
                         MappedArray<PhotonImpact>* impacts, ImpactBlockCoding* coding = nullptr);

// The number of impacts a block holds, from its header alone (no checksum, no decoding): lets a
// reader reserve memory before decoding. Corruption when the header is not an impact block's.
Status PeekImpactBlockCount(ByteView value, std::string_view where, uint64_t* count);

}  // namespace cellar
