// Impact layouts (schema/impact_layouts.h): round trips within each layout's stated bound, traces
// that agree across layouts, and damaged blocks refused naming their key by every reader.
#include "schema/impact_layouts.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include "audit/verify.h"
#include "modeler/generate.h"
#include "render/map_builder.h"
#include "render/photon_map.h"
#include "schema/building_db.h"
#include "schema/digest.h"
#include "schema/block_scan.h"
#include "schema/keys.h"
#include "schema/record_format.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

const ImpactBlockCoding kAllCodings[] = {
    {ImpactLayout::kCellar24, Codec::kRaw},    {ImpactLayout::kCellar24, Codec::kLz4},
    {ImpactLayout::kJensen20, Codec::kRaw},    {ImpactLayout::kJensen20, Codec::kLz4},
    {ImpactLayout::kQuantized16, Codec::kRaw}, {ImpactLayout::kQuantized16, Codec::kLz4},
    {ImpactLayout::kRoom16, Codec::kRaw},      {ImpactLayout::kRoom16, Codec::kLz4},
};

// The quantized16 normal bound. Its octahedral coordinates (u, v) in [-1, 1] are off by at most
// h = 0.5/127 (narrowing i16 -> i8) + 0.5/32767 (widening back). The octahedral point
// p = (u, v, 1 - |u| - |v|) (or its fold, which moves the same way) then moves by at most
// sqrt(h^2 + h^2 + (2h)^2) = sqrt(6) h, and |p| >= 1/sqrt(3); the unit vectors differ by at most
// 2 |dp| / (|p| + |p'|) <= sqrt(3) sqrt(6) h = sqrt(18) h (Dunkl-Williams), 0.01677.
const double kNormalChordBound = std::sqrt(18.0) * (0.5 / 127 + 0.5 / 32767);

// Random impacts as the tracer makes them: a position inside an extent x extent x 3 m room, any
// power, direction and normal.
std::vector<PhotonImpact> RandomImpacts(size_t n, float extent, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f), sym(-1.0f, 1.0f);
  std::vector<PhotonImpact> out(n);
  for (PhotonImpact& p : out) {
    p.position[0] = unit(rng) * extent;
    p.position[1] = unit(rng) * extent * 0.5f;
    p.position[2] = unit(rng) * 3.0f;
    EncodeRgbe({unit(rng) * 1e-3f, unit(rng) * 1e-3f, unit(rng) * 1e-3f}, p.power);
    Vec3f d{sym(rng), sym(rng), sym(rng)}, m{sym(rng), sym(rng), sym(rng)};
    EncodeDirection(Normalize(d), &p.theta, &p.phi);
    EncodeOctahedral(Normalize(m), p.normal);
    p.kd_axis = uint8_t(rng() % 4);
    p.bounce = uint8_t(rng() % 256);
  }
  return out;
}

// Half a quantization step of a block whose coordinates span `span`, plus the float rounding of
// lo + q * step (a few units in the last place of the coordinate).
float PositionBound(float span, float magnitude) {
  return 0.5f * span / 65535.0f * (1.0f + 1e-5f) + 4.0f * FLT_EPSILON * magnitude;
}

// room16's bound in a frame: half a step, widened by the relative error of the double-precision
// rounding, plus the float rounding of lo + q * step.
float Room16PositionBound(const PhotonFrame& f, int a, float magnitude) {
  return 0.5f * f.step[a] * (1.0f + 1e-5f) + 4.0f * FLT_EPSILON * magnitude;
}

// Checks that `got` decodes `want` stored in `layout`, within the layout's bounds; `span` is the
// extent of the block's positions along each axis, `room_frame` the frame room16 was written in.
void ExpectWithinBounds(ImpactLayout layout, const PhotonImpact& want, const PhotonImpact& got,
                        const float span[3], const PhotonFrame& room_frame, size_t i) {
  SCOPED_TRACE("impact " + std::to_string(i) + " in " + ImpactLayoutName(layout));
  // Power and direction are kept bit for bit by every layout; bounce and kd axis by every layout
  // but room16, which keeps the bounce up to 7 and of the kd byte only the caustic flag (a block
  // never holds kd nodes).
  EXPECT_EQ(0, std::memcmp(want.power, got.power, 4));
  EXPECT_EQ(want.theta, got.theta);
  EXPECT_EQ(want.phi, got.phi);
  if (layout == ImpactLayout::kRoom16) {
    EXPECT_EQ(std::min<int>(want.bounce, 7), got.bounce);
    EXPECT_EQ(kKdLeaf | (want.kd_axis & kImpactCausticFlag), got.kd_axis);
  } else {
    EXPECT_EQ(want.bounce, got.bounce);
    EXPECT_EQ(want.kd_axis, got.kd_axis);
  }
  switch (layout) {
    case ImpactLayout::kCellar24:
      EXPECT_EQ(0, std::memcmp(&want, &got, sizeof want));
      break;
    case ImpactLayout::kJensen20:
      for (int a = 0; a < 3; ++a) EXPECT_EQ(want.position[a], got.position[a]);
      EXPECT_FALSE(HasNormal(got));
      break;
    case ImpactLayout::kQuantized16: {
      for (int a = 0; a < 3; ++a) {
        EXPECT_LE(std::abs(want.position[a] - got.position[a]),
                  PositionBound(span[a], std::abs(want.position[a])))
            << "axis " << a;
      }
      ASSERT_TRUE(HasNormal(got));
      const Vec3f a = DecodeOctahedral(want.normal), b = DecodeOctahedral(got.normal);
      EXPECT_LE(Length(a - b), kNormalChordBound);
      break;
    }
    case ImpactLayout::kRoom16: {
      for (int a = 0; a < 3; ++a) {
        EXPECT_LE(std::abs(want.position[a] - got.position[a]),
                  Room16PositionBound(room_frame, a, std::abs(want.position[a])))
            << "axis " << a;
      }
      ASSERT_TRUE(HasNormal(got));
      const Vec3f a = DecodeOctahedral(want.normal), b = DecodeOctahedral(got.normal);
      EXPECT_LE(Length(a - b), kNormalChordBound);
      break;
    }
  }
}

// The frame room16 writes a room spanning lo..hi in.
PhotonFrame FrameOf(const float lo[3], const float hi[3]) {
  Bounds3f b;
  b.Extend({lo[0], lo[1], lo[2]});
  b.Extend({hi[0], hi[1], hi[2]});
  return RoomImpactFrame(b);
}

TEST(ImpactLayouts, RoundTripWithinEachLayoutsBound) {
  // A 157 m corridor (the tower's corridor A): quantized16's coarsest case among the generated
  // buildings.
  const std::vector<PhotonImpact> impacts = RandomImpacts(20000, 157.0f, 7);
  float lo[3], hi[3], span[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = impacts[0].position[a];
  for (const PhotonImpact& p : impacts) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p.position[a]);
      hi[a] = std::max(hi[a], p.position[a]);
    }
  }
  for (int a = 0; a < 3; ++a) span[a] = hi[a] - lo[a];
  const PhotonFrame room_frame = FrameOf(lo, hi);
  for (const ImpactBlockCoding& coding : kAllCodings) {
    SCOPED_TRACE(ImpactBlockCodingName(coding));
    std::string record;
    EncodeImpactBlockRecord(coding, impacts.data(), impacts.size(), &room_frame, &record);
    const size_t stored_payload = record.size() - kRecordHeaderSize;
    if (coding.codec == Codec::kRaw) {
      EXPECT_EQ(stored_payload, ImpactPayloadHeaderBytes(coding.layout) +
                                    impacts.size() * ImpactRecordBytes(coding.layout));
    }
    uint64_t peeked = 0;
    ASSERT_OK(PeekImpactBlockCount(record, "impacts key t", &peeked));
    EXPECT_EQ(peeked, impacts.size());
    ImpactBlockScratch scratch;
    MappedArray<PhotonImpact> view;
    ImpactBlockCoding read;
    ASSERT_OK(DecodeImpactBlock(record, "impacts key t", &scratch, &view, &read));
    EXPECT_EQ(read.layout, coding.layout);
    ASSERT_EQ(view.size(), impacts.size());
    for (size_t i = 0; i < impacts.size(); ++i) {
      ExpectWithinBounds(coding.layout, impacts[i], view[i], span, room_frame, i);
      if (HasFailure()) return;
    }
  }
}

TEST(ImpactLayouts, Room16BytesDoNotDependOnHowImpactsAreCutIntoBlocks) {
  // What makes room16 the default: one block of 1,000 impacts and the same impacts cut 1+499+500
  // hold the same 16 bytes per impact, so a digest does not depend on where visits cut blocks.
  // quantized16, framed per block, differs.
  const std::vector<PhotonImpact> impacts = RandomImpacts(1000, 12.0f, 17);
  const float lo[3] = {0, 0, 0}, hi[3] = {12, 6, 3};
  const PhotonFrame frame = FrameOf(lo, hi);
  auto elements = [&](ImpactLayout layout, std::initializer_list<size_t> cuts) {
    std::string all;
    size_t first = 0;
    for (size_t n : cuts) {
      std::string payload;
      EncodeImpactPayload(layout, impacts.data() + first, n, &frame, &payload);
      all += payload.substr(ImpactPayloadHeaderBytes(layout));
      first += n;
    }
    return all;
  };
  EXPECT_EQ(elements(ImpactLayout::kRoom16, {1000}), elements(ImpactLayout::kRoom16, {1, 499, 500}));
  EXPECT_NE(elements(ImpactLayout::kQuantized16, {1000}),
            elements(ImpactLayout::kQuantized16, {1, 499, 500}));
  // A position outside the room's frame (a hit rounded just past a wall) is clamped to it.
  PhotonImpact outside = impacts[0];
  outside.position[0] = -0.001f;
  outside.position[1] = 6.001f;
  std::string record;
  EncodeImpactBlockRecord({ImpactLayout::kRoom16, Codec::kRaw}, &outside, 1, &frame, &record);
  ImpactBlockScratch scratch;
  MappedArray<PhotonImpact> view;
  ASSERT_OK(DecodeImpactBlock(record, "k", &scratch, &view));
  ASSERT_EQ(view.size(), 1u);
  EXPECT_EQ(view[0].position[0], 0.0f);
  EXPECT_NEAR(view[0].position[1], 6.0f, 0.5f * frame.step[1] + 4 * FLT_EPSILON * 6);
}

TEST(ImpactLayouts, RawCellar24IsReadInPlaceAndMisalignedCopiesAreEqual) {
  const std::vector<PhotonImpact> impacts = RandomImpacts(100, 5.0f, 3);
  std::string record;
  EncodeImpactBlockRecord({}, impacts.data(), impacts.size(), nullptr, &record);
  std::vector<uint64_t> aligned((record.size() + 7) / 8 + 1);
  std::memcpy(aligned.data(), record.data(), record.size());
  ImpactBlockScratch scratch;
  MappedArray<PhotonImpact> view;
  ASSERT_OK(DecodeImpactBlock(ByteView(aligned.data(), record.size()), "k", &scratch, &view));
  EXPECT_EQ(reinterpret_cast<const uint8_t*>(view.data()),
            reinterpret_cast<const uint8_t*>(aligned.data()) + kRecordHeaderSize);  // zero copy
  // Two bytes off, as a small value inside an LMDB leaf page can be.
  uint8_t* odd = reinterpret_cast<uint8_t*>(aligned.data()) + 2;
  std::memmove(odd, aligned.data(), record.size());
  ASSERT_OK(DecodeImpactBlock(ByteView(odd, record.size()), "k", &scratch, &view));
  ASSERT_EQ(view.size(), impacts.size());
  EXPECT_EQ(0, std::memcmp(view.data(), impacts.data(), impacts.size() * sizeof(PhotonImpact)));
}

TEST(ImpactLayouts, QuantizedCornerCasesStayFiniteAndInsideTheBlock) {
  // One impact, and impacts sharing a coordinate: a zero step must decode exactly.
  std::vector<PhotonImpact> impacts = RandomImpacts(3, 4.0f, 5);
  for (PhotonImpact& p : impacts) p.position[2] = 2.5f;
  for (size_t n : {size_t(0), size_t(1), size_t(3)}) {
    std::string record;
    EncodeImpactBlockRecord({ImpactLayout::kQuantized16, Codec::kRaw}, impacts.data(), n, nullptr,
                            &record);
    ImpactBlockScratch scratch;
    MappedArray<PhotonImpact> view;
    ASSERT_OK(DecodeImpactBlock(record, "k", &scratch, &view));
    ASSERT_EQ(view.size(), n);
    for (size_t i = 0; i < n; ++i) EXPECT_EQ(view[i].position[2], 2.5f);
    if (n == 1) {
      for (int a = 0; a < 3; ++a) EXPECT_EQ(view[0].position[a], impacts[0].position[a]);
    }
  }
}

// Flips one payload byte of a framed record (the checksum then fails).
std::string Damaged(std::string record) {
  record[kRecordHeaderSize + (record.size() - kRecordHeaderSize) / 2] ^= 0x5a;
  return record;
}

TEST(ImpactLayouts, DamagedOrUnknownBlocksAreRefusedNamingTheirKey) {
  const std::vector<PhotonImpact> impacts = RandomImpacts(1000, 5.0f, 11);
  const float lo[3] = {0, 0, 0}, hi[3] = {5, 2.5f, 3};
  const PhotonFrame room_frame = FrameOf(lo, hi);
  for (const ImpactBlockCoding& coding : kAllCodings) {
    SCOPED_TRACE(ImpactBlockCodingName(coding));
    std::string record;
    EncodeImpactBlockRecord(coding, impacts.data(), impacts.size(), &room_frame, &record);
    ImpactBlockScratch scratch;
    MappedArray<PhotonImpact> view;
    Status s = DecodeImpactBlock(Damaged(record), "impacts key 00000004.0000000000000002", &scratch,
                                 &view);
    EXPECT_TRUE(s.IsCorruption()) << s.ToString();
    EXPECT_NE(s.ToString().find("impacts key 00000004.0000000000000002"), std::string::npos);
    EXPECT_NE(s.ToString().find("checksum"), std::string::npos) << s.ToString();
    // Cut short.
    s = DecodeImpactBlock(ByteView(record.data(), record.size() - 3), "impacts key x", &scratch,
                          &view);
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.ToString().find("impacts key x"), std::string::npos);
  }
  // A well-framed payload that is not a whole number of impacts, and a NaN quantized frame.
  std::string odd;
  EncodeRecord(uint16_t(RecordType::kImpactBlockJensen20), 1, Codec::kRaw, std::string(30, '\0'),
               &odd);
  ImpactBlockScratch scratch;
  MappedArray<PhotonImpact> view;
  Status s = DecodeImpactBlock(odd, "impacts key y", &scratch, &view);
  EXPECT_TRUE(s.IsCorruption());
  EXPECT_NE(s.ToString().find("impacts key y: jensen20 impact block of 30 bytes"),
            std::string::npos)
      << s.ToString();
  QuantizedBlockFrame frame{{NAN, 0, 0}, {0, 0, 0}};
  std::string nan_payload(reinterpret_cast<const char*>(&frame), sizeof frame), nan_record;
  EncodeRecord(uint16_t(RecordType::kImpactBlockQuantized16), 1, Codec::kRaw, nan_payload,
               &nan_record);
  s = DecodeImpactBlock(nan_record, "impacts key z", &scratch, &view);
  EXPECT_TRUE(s.IsCorruption());
  EXPECT_NE(s.ToString().find("impacts key z"), std::string::npos) << s.ToString();
  PhotonFrame room_nan;
  room_nan.step[1] = NAN;
  std::string room_nan_record;
  EncodeRecord(uint16_t(RecordType::kImpactBlockRoom16), 1, Codec::kRaw,
               std::string(reinterpret_cast<const char*>(&room_nan), sizeof room_nan),
               &room_nan_record);
  s = DecodeImpactBlock(room_nan_record, "impacts key v", &scratch, &view);
  EXPECT_TRUE(s.IsCorruption());
  EXPECT_NE(s.ToString().find("impacts key v: room16 impact block has a non-finite"),
            std::string::npos)
      << s.ToString();
  // A newer version of a layout asks for an upgrade.
  std::string newer;
  EncodeRecord(uint16_t(RecordType::kImpactBlockQuantized16), 2, Codec::kRaw, nan_payload, &newer);
  s = DecodeImpactBlock(newer, "impacts key w", &scratch, &view);
  EXPECT_TRUE(s.code() == StatusCode::kVersionMismatch) << s.ToString();
}

TEST(ImpactLayouts, PhotonsWithoutNormalFallBackToTheDirectionTest) {
  // Four photons at the same spot of a floor (query normal +z), stored in jensen20: the ones that
  // travelled downwards (arrived from above) count, the ones that travelled upwards (from under
  // the floor) do not, however grazing.
  std::vector<PhotonImpact> photons(4);
  const Vec3f dirs[4] = {Normalize({0, 0, -1}), Normalize({1, 0, -0.05f}), Normalize({0, 0, 1}),
                         Normalize({0, 1, 0.05f})};
  for (int i = 0; i < 4; ++i) {
    PhotonImpact& p = photons[i];
    p.position[0] = 1.0f + 0.001f * i;
    p.position[1] = p.position[2] = 1.0f;
    EncodeRgbe({1, 1, 1}, p.power);
    EncodeDirection(dirs[i], &p.theta, &p.phi);
    EncodeOctahedral({0, 0, 1}, p.normal);
    p.kd_axis = kKdLeaf;
    p.bounce = 1;
  }
  std::string record;
  EncodeImpactBlockRecord({ImpactLayout::kJensen20, Codec::kRaw}, photons.data(), 4, nullptr,
                          &record);
  ImpactBlockScratch scratch;
  MappedArray<PhotonImpact> view;
  ASSERT_OK(DecodeImpactBlock(record, "k", &scratch, &view));
  const std::vector<PhotonImpact> decoded(view.begin(), view.end());
  std::vector<PhotonNode> tree;
  PhotonMapHeader header;
  BuildLeftBalancedKdTree(decoded, &tree, &header);
  PhotonMap map(tree.data(), tree.size(), header.frame);
  PhotonQuery q;
  q.position = {1, 1, 1};
  q.normal = {0, 0, 1};
  q.k = 10;
  FoundPhoton found[10];
  float r2;
  ASSERT_EQ(map.FindNearest(q, found, &r2), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_LT(DecodeDirection(tree[found[i].index].theta, tree[found[i].index].phi).z, 0.0f);
  }
}

TEST(ImpactLayouts, NamesRoundTrip) {
  for (const ImpactBlockCoding& c : kAllCodings) {
    ImpactLayout l;
    Codec k;
    ASSERT_TRUE(ParseImpactLayout(ImpactLayoutName(c.layout), &l));
    ASSERT_TRUE(ParseImpactCodec(ImpactCodecName(c.codec), &k));
    EXPECT_EQ(l, c.layout);
    EXPECT_EQ(k, c.codec);
  }
  ImpactLayout l;
  EXPECT_FALSE(ParseImpactLayout("jensen", &l));
}

TEST(ImpactLayouts, TraceConfigVersion1ReadsAsCellar24Raw) {
  TraceConfig c;
  c.photons_per_light = 10;
  c.impact_layout = ImpactLayout::kQuantized16;
  c.impact_codec = Codec::kLz4;
  std::string v2;
  EncodeTraceConfig(c, &v2);
  TraceConfig back;
  ASSERT_OK(DecodeTraceConfig(v2, &back, 2));
  EXPECT_EQ(back.impact_layout, ImpactLayout::kQuantized16);
  EXPECT_EQ(back.impact_codec, Codec::kLz4);
  // Version 1 is the same bytes without the last four.
  ASSERT_OK(DecodeTraceConfig(ByteView(v2.data(), v2.size() - 4), &back, 1));
  EXPECT_EQ(back.impact_layout, ImpactLayout::kCellar24);
  EXPECT_EQ(back.impact_codec, Codec::kRaw);
  EXPECT_EQ(back.photons_per_light, 10u);
  v2[v2.size() - 4] = 9;  // no such layout
  EXPECT_TRUE(DecodeTraceConfig(v2, &back, 2).IsCorruption());
}

// --- Traces --------------------------------------------------------------------------------------

struct TracedLayout {
  std::vector<std::vector<PhotonImpact>> impacts;  // per room, in block order
  std::vector<RoomStats> stats;
  std::vector<PhotonFrame> frames;  // per room, room16's: RoomImpactFrame of its vertex bounds
  BuildingDigest digest;
};

void CollectRoomImpacts(BuildingDb& db, TracedLayout* out) {
  ReadTransaction rt;
  ASSERT_OK(db.env().BeginRead(&rt));
  ImpactBlockScratch scratch;
  for (uint32_t r = 0; r < db.meta().room_count; ++r) {
    out->impacts.emplace_back();
    RoomStats st;
    ASSERT_OK(ReadRoomStats(rt, db.tables(), r, &st));
    out->stats.push_back(st);
    Room room;
    ASSERT_OK(ReadRoom(rt, db.tables(), r, &room));
    Bounds3f bounds;
    for (const Vec3f& v : room.vertices) bounds.Extend(v);
    out->frames.push_back(RoomImpactFrame(bounds));
    ASSERT_OK(ForEachRoomBlock(
        rt, db.tables().impacts, r, [&](uint64_t, ByteView value, const std::string& where) {
          MappedArray<PhotonImpact> block;
          CELLAR_RETURN_IF_ERROR(DecodeImpactBlock(value, where, &scratch, &block));
          out->impacts.back().insert(out->impacts.back().end(), block.begin(), block.end());
          return Status::OK();
        }));
  }
}

class ImpactLayoutTrace : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    ASSERT_NE(GeneratedBuilding(dir_->Sub("generated"), "two-rooms"), nullptr);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  // A copy of the generated building traced with `coding`, its maps built, verified clean.
  static void TraceWith(const ImpactBlockCoding& coding, const std::string& name,
                        TracedLayout* out) {
    const std::string path = dir_->Sub(name);
    std::filesystem::copy(dir_->Sub("generated"), path);
    std::unique_ptr<BuildingDb> db;
    ASSERT_OK(BuildingDb::Open(path, BuildingOpenOptions(), &db));
    TraceOptions o;
    // 40,000 photons, a few hundred thousand impacts: more than one 65,536-impact block per
    // visit, so multi-block rooms are covered.
    o.photons_per_light = 40000;
    o.threads = 2;
    o.impact_blocks = coding;
    TraceSummary sum;
    ASSERT_OK(TraceBuilding(*db, o, &sum));
    // The impacts as traced (the maps consume them).
    ASSERT_OK(ComputeDigest(*db, &out->digest));
    CollectRoomImpacts(*db, out);
    MapBuildSummary ms;
    ASSERT_OK(BuildPhotonMaps(*db, MapBuildOptions{.threads = 2}, &ms));
    VerifyReport report;
    ASSERT_OK(VerifyBuilding(*db, &report));
    for (const VerifyProblem& p : report.problems) ADD_FAILURE() << p.ToString();
    EXPECT_EQ(report.impacts, sum.impacts);
    EXPECT_EQ(report.map_photons, sum.impacts);
    // Resuming with another layout is refused; with none given, the trace's own is kept.
    TraceOptions other = o;
    other.impact_blocks =
        ImpactBlockCoding{coding.layout == ImpactLayout::kJensen20 ? ImpactLayout::kCellar24
                                                                   : ImpactLayout::kJensen20,
                          coding.codec};
    Status s = TraceBuilding(*db, other, &sum);
    EXPECT_TRUE(s.code() == StatusCode::kInvalidArgument) << s.ToString();
    other.impact_blocks.reset();
    ASSERT_OK(TraceBuilding(*db, other, &sum));
    EXPECT_TRUE(sum.already_complete);
  }

  static TempDir* dir_;
};
TempDir* ImpactLayoutTrace::dir_ = nullptr;

TEST_F(ImpactLayoutTrace, EveryLayoutStoresTheSameImpactsWithinItsBound) {
  TracedLayout native;
  ASSERT_NO_FATAL_FAILURE(TraceWith({}, "cellar24", &native));
  uint64_t total = 0;
  for (size_t r = 0; r < native.impacts.size(); ++r) {
    ASSERT_EQ(native.impacts[r].size(), native.stats[r].impacts) << "room " << r;
    total += native.impacts[r].size();
    // The stored (RGBE) power against the statistics' power summed before RGBE: each impact's
    // largest channel is within 2^-8 relative, the others within 2^-8 of the largest, so the sum
    // of a channel is within 2^-8 of the sum of the impacts' largest channels.
    double stored[3] = {0, 0, 0}, largest = 0;
    for (const PhotonImpact& p : native.impacts[r]) {
      const Vec3f w = DecodeRgbe(p.power);
      stored[0] += w.x;
      stored[1] += w.y;
      stored[2] += w.z;
      largest += std::max({w.x, w.y, w.z});
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(stored[k], native.stats[r].stored_power[k], largest * 0x1p-8 * 1.01)
          << "room " << r << " channel " << k;
    }
  }
  ASSERT_GT(total, 100000u);

  for (const ImpactBlockCoding& coding : kAllCodings) {
    if (coding == ImpactBlockCoding()) continue;
    const std::string name = ImpactBlockCodingName(coding);
    SCOPED_TRACE(name);
    TracedLayout got;
    ASSERT_NO_FATAL_FAILURE(TraceWith(coding, name, &got));
    ASSERT_EQ(got.impacts.size(), native.impacts.size());
    for (size_t r = 0; r < native.impacts.size(); ++r) {
      // The same paths are traced (the layout does not touch propagation): the same impacts
      // per room in the same order, and the same statistics.
      ASSERT_EQ(got.impacts[r].size(), native.impacts[r].size()) << "room " << r;
      EXPECT_EQ(got.stats[r].impacts, native.stats[r].impacts);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(got.stats[r].stored_power[k], native.stats[r].stored_power[k]);
      }
      // A block's positions span at most the room's impacts' extent.
      float lo[3], hi[3], span[3];
      for (int a = 0; a < 3; ++a) {
        lo[a] = FLT_MAX;
        hi[a] = -FLT_MAX;
      }
      for (const PhotonImpact& p : native.impacts[r]) {
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], p.position[a]);
          hi[a] = std::max(hi[a], p.position[a]);
        }
      }
      for (int a = 0; a < 3; ++a) span[a] = hi[a] - lo[a];
      for (size_t i = 0; i < native.impacts[r].size(); ++i) {
        ExpectWithinBounds(coding.layout, native.impacts[r][i], got.impacts[r][i], span,
                           got.frames[r], i);
        if (HasFailure()) return;
      }
    }
    // The codec changes the bytes on disk, never what is read back.
    if (coding.codec == Codec::kLz4) {
      TracedLayout raw;
      ASSERT_NO_FATAL_FAILURE(TraceWith({coding.layout, Codec::kRaw}, name + "-again-raw", &raw));
      EXPECT_EQ(raw.digest.ToString(), got.digest.ToString());
    }
  }
}

TEST_F(ImpactLayoutTrace, DamagedBlockOfEachLayoutIsRefusedByEveryReader) {
  for (ImpactLayout layout :
       {ImpactLayout::kCellar24, ImpactLayout::kJensen20, ImpactLayout::kQuantized16,
        ImpactLayout::kRoom16}) {
    const ImpactBlockCoding coding{layout, Codec::kLz4};
    const std::string name = std::string("damaged-") + ImpactLayoutName(layout);
    SCOPED_TRACE(name);
    const std::string path = dir_->Sub(name);
    std::filesystem::copy(dir_->Sub("generated"), path);
    std::unique_ptr<BuildingDb> db;
    ASSERT_OK(BuildingDb::Open(path, BuildingOpenOptions(), &db));
    TraceOptions o;
    o.photons_per_light = 2000;
    o.threads = 1;
    o.impact_blocks = coding;
    TraceSummary sum;
    ASSERT_OK(TraceBuilding(*db, o, &sum));
    // Damage the first block of room 1.
    std::string key, damaged;
    {
      ReadTransaction rt;
      ASSERT_OK(db->env().BeginRead(&rt));
      ASSERT_OK(ForEachRoomBlock(
          rt, db->tables().impacts, 1, [&](uint64_t seq, ByteView value, const std::string&) {
            if (key.empty()) {
              key = RoomSeqKey(1, seq);
              damaged =
                  Damaged(std::string(reinterpret_cast<const char*>(value.data()), value.size()));
            }
            return Status::OK();
          }));
    }
    ASSERT_FALSE(key.empty());
    ASSERT_OK(db->env().Update(
        [&](WriteTransaction& txn) { return txn.Put(db->tables().impacts, key, damaged); }));
    const std::string where = Transaction::Where(db->tables().impacts, key);

    VerifyReport report;
    ASSERT_OK(VerifyBuilding(*db, &report));
    ASSERT_FALSE(report.ok());
    bool named = false;  // the statistics then disagree with the blocks too: more problems follow
    for (const VerifyProblem& p : report.problems) {
      named |= p.where == where && p.what.find("checksum") != std::string::npos;
    }
    EXPECT_TRUE(named) << report.problems[0].ToString();

    BuildingDigest digest;
    Status s = ComputeDigest(*db, &digest);
    EXPECT_TRUE(s.IsCorruption()) << s.ToString();
    EXPECT_NE(s.ToString().find(where), std::string::npos) << s.ToString();

    MapBuildSummary ms;
    s = BuildPhotonMaps(*db, MapBuildOptions{.threads = 1}, &ms);
    EXPECT_TRUE(s.IsCorruption()) << s.ToString();
    EXPECT_NE(s.ToString().find(where), std::string::npos) << s.ToString();
  }
}

}  // namespace
}  // namespace cellar
