// Cellar's data model: the records stored in a building database, their versions and codecs.
//
// Each record type has a plain C++ form here and an encoder/decoder pair in records.cc; the byte
// layouts are drawn in docs/record-format.md. Hot records (photon impacts, pending photons, queued
// rays) are fixed-size plain structs stored as arrays and read in place through MappedArray; the
// static_asserts below pin their layout. Coordinates inside a room are float, relative to the
// room's double-precision origin; pending photons and queued rays carry world coordinates in
// double so that crossing a portal loses no precision.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/bytes.h"
#include "engine/record.h"
#include "engine/status.h"
#include "schema/vec.h"

namespace cellar {

// Record type numbers (the header's first field). Never reuse a number.
enum class RecordType : uint16_t {
  kBuildingMeta = 1,
  kRoom = 2,
  kGrid = 3,
  kPendingBlock = 4,
  kImpactBlock = 5,
  kPhotonMap = 6,
  kRayBlock = 7,
  kLightVisibility = 8,
  kRoomStats = 9,
  kTraceConfig = 10,
  kEmissionProgress = 11,
  kView = 12,
  kImpactBlockJensen20 = 13,     // impact block, 20-byte Jensen layout (schema/impact_layouts.h)
  kImpactBlockQuantized16 = 14,  // impact block, 16-byte quantized layout
  kRoomFacts = 15,
};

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
// rooms: one per room

enum class MaterialKind : uint8_t {
  kDiffuse = 0,  // Lambertian with albedo
  kMirror = 1,   // perfect specular with reflectance `albedo`
};

struct Material {
  MaterialKind kind = MaterialKind::kDiffuse;
  Vec3f albedo{0.5f, 0.5f, 0.5f};  // diffuse albedo or mirror reflectance, each in [0, 1)
  Vec3f emission{0, 0, 0};         // emitted radiance (W / m^2 / sr) of a light's visible panel
  std::string name;
};

enum class LightKind : uint8_t {
  kPoint = 0,  // isotropic point at `position`
  kRect = 1,   // one-sided rectangle: corner `position`, edges `edge_u`, `edge_v`; it emits
               // towards Cross(edge_u, edge_v) with a cosine (Lambertian) distribution
};

struct Light {
  uint32_t id = 0;  // building-wide light number, 0..light_count-1
  LightKind kind = LightKind::kPoint;
  Vec3f position;  // room-local
  Vec3f edge_u, edge_v;
  Vec3f power;  // RGB watts emitted in all
};

struct Triangle {
  uint32_t v[3];
};
static_assert(sizeof(Triangle) == 12);

// Portal triangles carry this material number; Room::portals says where they lead.
inline constexpr uint16_t kPortalMaterial = 0xFFFF;

// A door or opening: triangles [first_triangle, first_triangle + triangle_count) lead to
// `neighbour`. The building's adjacency graph exists only through these.
struct Portal {
  uint32_t neighbour = 0;
  uint32_t first_triangle = 0;
  uint32_t triangle_count = 0;
};
static_assert(sizeof(Portal) == 12);

struct Room {
  uint32_t id = 0;
  std::string name;
  uint32_t floor = 0;
  Vec3d origin;                 // world position of the local frame's origin
  std::vector<Vec3f> vertices;  // room-local
  std::vector<Triangle> triangles;
  std::vector<uint16_t> triangle_material;  // index into materials, or kPortalMaterial
  std::vector<Material> materials;
  std::vector<Portal> portals;
  std::vector<Light> lights;

  // Triangles that are not portals.
  uint64_t SurfaceTriangleCount() const;
  // The portal a triangle belongs to, or -1.
  int PortalOfTriangle(uint32_t triangle) const;
  // Checks indices, materials and portal ranges; names the first problem.
  Status Validate() const;
};

// What a grid is checked against (accel's CheckGridMatchesRoom): the XXH3-64 of the room's vertex
// array bytes then its triangle array bytes (the grid record's geometry_hash), and the bounds of
// its vertices (all 0 for a room without vertices).
struct RoomFingerprint {
  uint64_t geometry_hash = 0;
  Bounds3f bounds;
};
RoomFingerprint FingerprintOf(const Room& room);

// ---------------------------------------------------------------------------------------------
// rooms, beside each room's record: what the scene plan (tracer/plan.h) needs of the room, so
// that planning a trace reads a few bytes per room instead of decoding its geometry. Written with
// the room's record, in the same transaction, from the same Room (FactsOfRoom).

struct RoomFacts {
  uint32_t id = 0;
  std::string name;
  uint32_t lights = 0;
  uint32_t emitting_lights = 0;    // lights with a non-zero power
  uint64_t mirror_triangles = 0;   // surface triangles whose material is a mirror
  bool reflects = false;           // some surface triangle's material has a non-zero albedo
  bool reflecting_mirror = false;  // some mirror triangle has a non-zero albedo
  std::vector<uint32_t> portal_neighbours;  // Room::portals[i].neighbour, in portal order

  bool operator==(const RoomFacts&) const = default;
};

// The facts of `room` (which need not be valid: the caller validates).
RoomFacts FactsOfRoom(const Room& room);

// ---------------------------------------------------------------------------------------------
// impacts and maps: photon impacts, 24 bytes each (Jensen's compact photon plus what the renderer
// needs). Positions are room-local.

struct PhotonImpact {
  float position[3];
  uint8_t power[4];   // RGBE (shared exponent), watts
  uint8_t theta;      // incoming direction, polar angle: theta * 256 / pi
  uint8_t phi;        // azimuth: (phi + pi) * 256 / (2 pi)
  uint8_t kd_axis;    // split axis of this node in a photon map (0, 1, 2), 3 for a leaf
  uint8_t bounce;     // reflections before this impact: 0 = straight from the light (saturates)
  int16_t normal[2];  // surface normal, octahedral, signed 16-bit
};
static_assert(sizeof(PhotonImpact) == 24 && alignof(PhotonImpact) == 4);

// PhotonImpact::normal of an impact stored without a normal (the jensen20 layout): both
// components. EncodeOctahedral never produces it (it clamps to +-32767).
inline constexpr int16_t kNoNormal = INT16_MIN;
inline bool HasNormal(const PhotonImpact& p) { return p.normal[0] != kNoNormal; }

// The on-disk layouts of impact blocks (schema/impact_layouts.h). The numbers are stored in
// TraceConfig: never reuse one.
enum class ImpactLayout : uint8_t {
  kCellar24 = 0,     // PhotonImpact as is
  kJensen20 = 1,     // no normal
  kQuantized16 = 2,  // 16-bit positions over the block's bounds, 8-bit octahedral normal
};
inline constexpr uint8_t kImpactLayoutCount = 3;

// RGBE after Ward: three 8-bit mantissas sharing one exponent. Rounds to nearest, so the relative
// error of the largest component is below 2^-8 (half a unit of a mantissa that can be as small as
// 128); every other component is off by at most 2^-8 times the largest.
void EncodeRgbe(Vec3f rgb, uint8_t out[4]);
Vec3f DecodeRgbe(const uint8_t in[4]);

// Incoming direction quantized to (theta, phi) bytes, and back.
void EncodeDirection(Vec3f dir, uint8_t* theta, uint8_t* phi);
Vec3f DecodeDirection(uint8_t theta, uint8_t phi);

// Unit normal in two signed 16-bit octahedral coordinates (Cigolle et al. 2014), and back.
void EncodeOctahedral(Vec3f n, int16_t out[2]);
Vec3f DecodeOctahedral(const int16_t in[2]);

inline constexpr uint8_t kKdLeaf = 3;
// In an impact block (never in a photon map) the kd byte is kKdLeaf, with this bit set when the
// impact is a caustic photon: its path went from the light through one or more mirror reflections
// and nothing else to this diffuse surface. `cellar maps` puts those photons into the room's
// caustic map and the others into its global map; the kd-tree build overwrites the byte.
inline constexpr uint8_t kImpactCausticFlag = 0x80;

// The header of a photon map record; the left-balanced kd-tree of `count` PhotonImpact follows,
// in heap order (node i has children 2i+1 and 2i+2).
struct PhotonMapHeader {
  uint64_t count = 0;
  float bounds_lo[3] = {0, 0, 0};
  float bounds_hi[3] = {0, 0, 0};
};
static_assert(sizeof(PhotonMapHeader) == 32);

// ---------------------------------------------------------------------------------------------
// pending: photons waiting to enter a room through a portal, 64 bytes each

struct PendingPhoton {
  double position[3];  // world coordinates, on the portal
  float direction[3];  // unit
  float power[3];      // RGB watts
  uint64_t path_id;    // (light id << 32) | photon index: the path's random stream
  uint16_t bounce;     // reflections so far
  uint16_t flags;      // kPendingPrimary when the photon has not been reflected yet
  uint32_t from_room;
};
static_assert(sizeof(PendingPhoton) == 64 && alignof(PendingPhoton) == 8);
inline constexpr uint16_t kPendingPrimary = 1;
// The photon has been reflected, and only by mirrors: its next diffuse impact is a caustic photon.
inline constexpr uint16_t kPendingCaustic = 2;

inline uint64_t MakePathId(uint32_t light, uint32_t photon) {
  return (uint64_t(light) << 32) | photon;
}

// ---------------------------------------------------------------------------------------------
// rays: camera and shadow rays waiting to enter a room (rendering), 64 bytes each

enum class RayKind : uint16_t { kCamera = 0, kShadow = 1 };

struct QueuedRay {
  double origin[3];    // world coordinates
  float direction[3];  // unit
  float weight[3];     // camera: path throughput; shadow: radiance to add when unoccluded
  uint32_t pixel;      // y * width + x
  float t_max;         // distance still to cover (shadow rays); infinity for camera rays
  uint16_t kind;       // RayKind
  uint16_t depth;      // portal crossings and mirror bounces so far
  uint32_t from_room;
};
static_assert(sizeof(QueuedRay) == 64 && alignof(QueuedRay) == 8);

// ---------------------------------------------------------------------------------------------
// lightvis: the lights of other rooms whose photons reached this room without a reflection

struct VisibleLight {
  uint32_t room = 0;  // the light's own room
  Vec3d room_origin;  // so the light can be placed in world coordinates without loading its room
  Light light;
};

// ---------------------------------------------------------------------------------------------
// stats: per-room counters, accumulated over every visit

inline constexpr int kBounceHistogramSize = 32;  // the last bin counts that many and more
inline constexpr int kPathHitsHistogramSize = 64;  // the last bin counts that many and more

struct NeighbourFlow {
  uint32_t room = 0;
  uint32_t reserved = 0;     // explicit padding: records never hold indeterminate bytes
  uint64_t photons_in = 0;   // photons that entered this room from `room`
  uint64_t photons_out = 0;  // photons that left this room for `room`
};
static_assert(sizeof(NeighbourFlow) == 24);

struct RoomStats {
  uint64_t loads = 0;                  // room visits of the tracer
  // Visits that read the room from disk (the others found it in the room cache). Version 3;
  // older records read it as `loads` (there was no cache).
  uint64_t disk_loads = 0;
  uint64_t emitted_paths = 0;          // photons emitted by this room's lights
  uint64_t photons_in = 0;             // entered through portals
  uint64_t photons_out = 0;            // left through portals
  uint64_t impacts = 0;                // impacts stored in this room
  uint64_t absorbed_paths = 0;         // paths ended here by Russian roulette
  uint64_t escaped_paths = 0;          // paths that left the geometry (hit nothing)
  uint64_t capped_paths = 0;           // paths ended here by the reflection limit
  double stored_power[3] = {0, 0, 0};  // sum of the stored impacts' power (before RGBE), watts
  uint64_t bounce_histogram[kBounceHistogramSize] = {};  // impacts by reflection count
  // Paths that ended in this room, by the number of surfaces they hit in all (mirrors included,
  // portals not): the paper's "reflected a minimum of 1 time, a maximum of 59 times". Version 2.
  uint64_t path_hits_histogram[kPathHitsHistogramSize] = {};
  std::vector<NeighbourFlow> neighbours;                 // sorted by room

  NeighbourFlow& Neighbour(uint32_t room);  // finds or inserts, keeping the order
  void Add(const RoomStats& other);         // sums every counter (loads included)
};

// ---------------------------------------------------------------------------------------------
// run: the trace's configuration and per-room emission progress

struct TraceConfig {
  uint64_t seed = 1;
  uint32_t photons_per_light = 0;
  uint32_t max_bounces = 0;
  uint32_t pending_block_photons = 0;  // MAX_TMP_PHOTONS
  uint32_t portal_rows = 0;            // rows of the write-combining table
  uint64_t next_sequence = 0;          // unused by v1 readers; kept for layout stability
  // Version 2: how the trace stores its impact blocks. Version 1 records read as cellar24, raw.
  ImpactLayout impact_layout = ImpactLayout::kCellar24;
  Codec impact_codec = Codec::kRaw;
};

struct EmissionProgress {
  std::vector<uint32_t> emitted;  // photons emitted so far, one entry per light of the room
};

// ---------------------------------------------------------------------------------------------
// grids: the paper's per-room uniform grid (Section 4.1), built once after generation

// Cells of the grid in x-fastest order: cell (x, y, z) is x + res[0] * (y + res[1] * z); its
// triangles are triangle_indices<Index>()[cell_offsets()[c], cell_offsets()[c + 1]).
// `triangle_count` and `geometry_hash` say which room geometry the grid was built for, so a stale
// grid is refused.
//
// The two cell arrays lie in one buffer of the grid's own. A decoded grid keeps the record's
// payload where the LZ4 decoder wrote it (DecodeRoomGrid(DecodeScratch*, ...)): a grid read at a
// room load was 37 bytes per triangle on the Tower's rooms (at density 1.5; about 13 at 0.75),
// and copying it out was a large part of a tail visit of a few photons. A built grid is laid out
// into it once (SetCells).
inline constexpr uint32_t kMaxGridResolution = 512;  // cells per axis a reader accepts
struct RoomGrid {
  uint32_t room = 0;
  uint32_t triangle_count = 0;  // every triangle of the room, portals included
  uint64_t geometry_hash = 0;   // XXH3-64 of the room's vertex and triangle arrays
  Vec3f bounds_lo, bounds_hi;   // room-local bounds of the room's vertices
  uint32_t resolution[3] = {1, 1, 1};

  // cells + 1 entries, non-decreasing, first 0.
  std::span<uint32_t> cell_offsets() { return Elements<uint32_t>(offsets_at_, offsets_count_); }
  std::span<const uint32_t> cell_offsets() const {
    return Elements<uint32_t>(offsets_at_, offsets_count_);
  }
  // Into Room::triangles, ascending within a cell, each index_bytes() wide: 2 (u16) for a room of
  // fewer than 65,536 triangles (NarrowGridIndices), 4 (u32) otherwise; read through
  // triangle_indices<uint16_t>() or <uint32_t>(), whichever index_bytes() says.
  size_t index_bytes() const { return index_bytes_; }
  size_t reference_count() const { return indices_count_; }
  template <typename Index>
  std::span<Index> triangle_indices() {
    static_assert(sizeof(Index) == 2 || sizeof(Index) == 4);
    if (sizeof(Index) != index_bytes_) return {};
    return Elements<Index>(indices_at_, indices_count_);
  }
  template <typename Index>
  std::span<const Index> triangle_indices() const {
    static_assert(sizeof(Index) == 2 || sizeof(Index) == 4);
    if (sizeof(Index) != index_bytes_) return {};
    return Elements<Index>(indices_at_, indices_count_);
  }
  uint32_t triangle_index(size_t i) const {
    return index_bytes_ == 2 ? triangle_indices<uint16_t>()[i] : triangle_indices<uint32_t>()[i];
  }

  // Copies `offsets` and `indices` in as the grid's cells, at the width NarrowGridIndices
  // gives `triangle_count` (set first).
  void SetCells(const std::vector<uint32_t>& offsets, const std::vector<uint32_t>& indices);
  // Hands the buffer of the cells to a reader that keeps them (UniformGridAccel), leaving the
  // grid without cells. Spans taken before stay valid: the buffer moves, its bytes do not.
  DecodeScratch ReleaseCells();

 private:
  friend Status DecodeRoomGrid(DecodeScratch* payload, RoomGrid* g, uint16_t version);
  // Reads the payload that lies in bytes_ (the header into the fields, the cells where they lie)
  // and checks it; `version` is the record's format version.
  Status Parse(uint16_t version);
  template <typename T>
  std::span<T> Elements(size_t byte_at, size_t count) {
    return {reinterpret_cast<T*>(bytes_.data() + byte_at), count};
  }
  template <typename T>
  std::span<const T> Elements(size_t byte_at, size_t count) const {
    return {reinterpret_cast<const T*>(bytes_.data() + byte_at), count};
  }
  DecodeScratch bytes_;  // 4-byte aligned (operator new)
  size_t offsets_at_ = 0, offsets_count_ = 0, indices_at_ = 0, indices_count_ = 0;  // at: bytes
  size_t index_bytes_ = 4;
};

// Grid format 2 stores a grid's triangle indices as u16 when its room has fewer than 65,536
// triangles (about four rooms in five on Tower), which halves the largest part of a grid load.
// Strictly fewer: an index no u16 holds (only an invalid grid has one) is written as 0xFFFF,
// which is then out of range too.
inline bool NarrowGridIndices(uint32_t triangle_count) { return triangle_count < 65536; }

// ---------------------------------------------------------------------------------------------
// meta: "view/" + name: a named camera placed by the building's generator

struct View {
  std::string name;
  uint32_t room = 0;  // the room the eye is in
  Vec3d eye, target;  // world coordinates
  Vec3f up{0, 0, 1};
  float vertical_fov_degrees = 60.0f;
};

// ---------------------------------------------------------------------------------------------
// Encoders append the payload (no record header) to *out; decoders check that every byte was
// consumed and name the record type on failure. Record headers are added by the engine.

struct RecordFormat {
  RecordType type;
  uint16_t version;
  Codec codec;
  RecordExpectation expect;  // what readers of this build accept
};
extern const RecordFormat kBuildingMetaFormat;
extern const RecordFormat kRoomFormat;
extern const RecordFormat kPendingBlockFormat;
extern const RecordFormat kImpactBlockFormat;
extern const RecordFormat kPhotonMapFormat;
extern const RecordFormat kRayBlockFormat;
extern const RecordFormat kLightVisibilityFormat;
extern const RecordFormat kRoomStatsFormat;
extern const RecordFormat kTraceConfigFormat;
extern const RecordFormat kEmissionProgressFormat;
extern const RecordFormat kViewFormat;
extern const RecordFormat kGridFormat;
extern const RecordFormat kRoomFactsFormat;

void EncodeBuildingMeta(const BuildingMeta& m, std::string* out);
Status DecodeBuildingMeta(ByteView payload, BuildingMeta* m);
void EncodeRoom(const Room& r, std::string* out);
// Decodes a room and checks it with Room::Validate. DecodeRoomFields skips the check: only for a
// payload whose bytes are those of a room that passed it (see ValidatedRooms).
// `version` is the record's format version (1 stores every vertex index as u32; 2 as u16 when
// the room has fewer than 65,536 vertices, NarrowVertexIndices; 3 at 2's width, each index as its
// difference from the one before; 4 as 3, with the vertices as three columns: x, y, z).
Status DecodeRoom(ByteView payload, Room* r, uint16_t version = 4);
Status DecodeRoomFields(ByteView payload, Room* r, uint16_t version = 4);
// Strictly fewer than 65,536: an index the encoder cannot narrow (only an invalid room has one)
// is written as 0xFFFF, which is then out of range too, and Validate still refuses the room.
inline bool NarrowVertexIndices(size_t vertex_count) { return vertex_count < 65536; }
void EncodeLightVisibility(const std::vector<VisibleLight>& v, std::string* out);
Status DecodeLightVisibility(ByteView payload, std::vector<VisibleLight>* v);
void EncodeRoomStats(const RoomStats& s, std::string* out);
// `version` is the record's format version (1 has no path_hits_histogram, 1 and 2 no
// disk_loads).
Status DecodeRoomStats(ByteView payload, RoomStats* s, uint16_t version = 3);
void EncodeTraceConfig(const TraceConfig& c, std::string* out);
// `version` is the record's format version (1 has no impact layout and codec).
Status DecodeTraceConfig(ByteView payload, TraceConfig* c, uint16_t version = 2);
void EncodeEmissionProgress(const EmissionProgress& e, std::string* out);
Status DecodeEmissionProgress(ByteView payload, EmissionProgress* e);

void EncodeRoomFacts(const RoomFacts& f, std::string* out);
Status DecodeRoomFacts(ByteView payload, RoomFacts* f);

void EncodeView(const View& v, std::string* out);
Status DecodeView(ByteView payload, View* v);

// Checks the grid's own consistency (resolution, offsets, indices below triangle_count); whether
// it matches its room is the loader's business (accel/).
void EncodeRoomGrid(const RoomGrid& g, std::string* out);
// Decodes a copy of `payload`. `version` is the record's format version (1: every triangle
// index u32; 2: u16 when NarrowGridIndices; 3: at 2's widths, offsets and indices each stored as
// its difference from the one before).
Status DecodeRoomGrid(ByteView payload, RoomGrid* g, uint16_t version = 3);
// Decodes the payload in *payload (as DecodeRecord left it), which the grid takes as its
// buffer: nothing is copied. *payload is left empty.
Status DecodeRoomGrid(DecodeScratch* payload, RoomGrid* g, uint16_t version = 3);

// Photon map payload: the 32-byte header (so the nodes behind it stay 8-byte aligned), then the
// nodes. PhotonMapPayload gives the same bytes as two parts, for a writer that frames them in
// place (WriteTransaction::PutRawRecord) instead of joining them first.
void EncodePhotonMap(const PhotonMapHeader& h, const PhotonImpact* nodes, std::string* out);
std::array<ByteView, 2> PhotonMapPayload(const PhotonMapHeader& h, const PhotonImpact* nodes);

}  // namespace cellar
