// Only the effects a scene calls for (tracer/plan.h), end to end on hand-built buildings: rooms
// no light reaches are never loaded and get no map; caustic photons (light, mirrors only, then a
// diffuse surface) are flagged by the tracer and get a caustic map of their own exactly where they
// land; the split keeps every photon's power and leaves the image unchanged within its noise; a
// building whose albedos are all zero is rendered without any indirect gather.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "audit/verify.h"
#include "base/math.h"
#include "render/map_builder.h"
#include "render/renderer.h"
#include "tests/support/expect_verifies.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"
#include "tracer/trace.h"

namespace cellar {
namespace {

using test_building::ClosedBox;
using test_building::FiveRooms;
using test_building::RoomBuilder;
using test_building::WriteBuilding;

TraceSummary Trace(BuildingDb& db, uint32_t photons) {
  TraceOptions o;
  o.photons_per_light = photons;
  o.threads = 2;
  TraceSummary sum;
  EXPECT_OK(TraceBuilding(db, o, &sum));
  return sum;
}

MapBuildSummary Maps(BuildingDb& db, bool caustic_map = true, bool rebuild = false) {
  MapBuildOptions o;
  o.threads = 2;
  o.caustic_map = caustic_map;
  o.rebuild = rebuild;
  MapBuildSummary sum;
  EXPECT_OK(BuildPhotonMaps(db, o, &sum));
  return sum;
}

// The nodes of a room's global (caustic = false) or caustic map, decoded; NotFound when it has
// none.
Status MapNodes(BuildingDb& db, uint32_t room, bool caustic, std::vector<PhotonImpact>* out) {
  ReadTransaction rt;
  CELLAR_RETURN_IF_ERROR(db.env().BeginRead(&rt));
  PhotonMapMemory fallback;
  PhotonMapView view;
  CELLAR_RETURN_IF_ERROR(caustic ? ReadCausticMap(rt, db.tables(), room, &fallback, &view)
                                 : ReadPhotonMap(rt, db.tables(), room, &fallback, &view));
  out->clear();
  for (const PhotonNode& n : view.nodes) out->push_back(DecodeNode(view.header.frame, n));
  return Status::OK();
}

std::vector<PhotonImpact> Impacts(BuildingDb& db, uint32_t room) {
  std::vector<PhotonImpact> out;
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  EXPECT_OK(ForEachImpactBlock(
      rt, db.tables(), room, [&](uint64_t, ByteView value, const std::string& where) {
        ImpactBlockScratch scratch;
        MappedArray<PhotonImpact> block;
        CELLAR_RETURN_IF_ERROR(DecodeImpactBlock(value, where, &scratch, &block));
        out.insert(out.end(), block.begin(), block.end());
        return Status::OK();
      }));
  return out;
}

RoomStats Stats(BuildingDb& db, uint32_t room) {
  ReadTransaction rt;
  EXPECT_OK(db.env().BeginRead(&rt));
  RoomStats s;
  EXPECT_OK(ReadRoomStats(rt, db.tables(), room, &s));
  return s;
}

double PowerSum(const std::vector<PhotonImpact>& photons) {
  double sum = 0;
  for (const PhotonImpact& p : photons) sum += DecodeRgbe(p.power).x;
  return sum;
}

// Solid angle of an a x b rectangle seen from a point at distance d above its centre.
double RectangleSolidAngle(double a, double b, double d) {
  return 4 * std::atan(a * b / (2 * d * std::sqrt(4 * d * d + a * a + b * b)));
}

// --- Rooms no light reaches ----------------------------------------------------------------------

// FiveRooms: room 2 (dark, closed) and room 3 (closed, a light of zero power) are reached by no
// light of non-zero power: the trace never loads them, the map builder gives them no map.
TEST(Effects, UnlitRoomsAreNeverLoadedAndGetNoMap) {
  TempDir tmp;
  auto db = WriteBuilding(tmp.Sub("five"), FiveRooms());
  Trace(*db, 20000);
  const MapBuildSummary maps = Maps(*db);
  for (uint32_t r : {2u, 3u}) {
    SCOPED_TRACE("room " + std::to_string(r));
    const RoomStats s = Stats(*db, r);
    EXPECT_EQ(s.loads, 0u);
    EXPECT_EQ(s.emitted_paths, 0u);
    EXPECT_EQ(s.impacts, 0u);
    std::vector<PhotonImpact> nodes;
    EXPECT_TRUE(MapNodes(*db, r, false, &nodes).IsNotFound());
    EXPECT_TRUE(MapNodes(*db, r, true, &nodes).IsNotFound());
  }
  for (uint32_t r : {0u, 1u, 4u}) EXPECT_GT(Stats(*db, r).loads, 0u) << "room " << r;
  EXPECT_EQ(maps.rooms_built, 3u);
  EXPECT_EQ(maps.rooms_without_impacts, 2u);
  ExpectVerifies(*db);
}

// --- Caustic photons and their map ---------------------------------------------------------------

// FiveRooms: the only mirror a light reaches is room 0's 1 x 1 m floor mirror (reflectance 0.9),
// 2.49 m below its 100 W point light. Mirrored rays leave it upwards from the light's image 2.49 m
// below the mirror and hit the ceiling within 1.1 m of the centre (never the door, whose top is at
// 2.1 m): every caustic photon lands on room 0's ceiling after exactly one reflection. A photon
// becomes one when its first hit is the mirror (probability Omega / 4 pi) and it survives the
// mirror's Russian roulette (0.9, power reweighted by albedo / q = 1); the count is binomial.
TEST(Effects, CausticMapOnlyWhereALitMirrorsLightLands) {
  TempDir tmp;
  auto db = WriteBuilding(tmp.Sub("five"), FiveRooms());
  constexpr uint32_t kPhotons = 200000;
  const TraceSummary trace = Trace(*db, kPhotons);
  const size_t impacts = Impacts(*db, 0).size();  // consumed by the maps
  const MapBuildSummary maps = Maps(*db);
  EXPECT_EQ(maps.caustic_maps, 1u);
  std::vector<PhotonImpact> caustic;
  ASSERT_OK(MapNodes(*db, 0, true, &caustic));
  for (uint32_t r = 1; r < 5; ++r) {
    std::vector<PhotonImpact> none;
    EXPECT_TRUE(MapNodes(*db, r, true, &none).IsNotFound()) << "room " << r;
  }
  EXPECT_EQ(caustic.size(), trace.caustic_impacts);
  EXPECT_EQ(caustic.size(), maps.caustic_photons);
  const double p = RectangleSolidAngle(1, 1, 2.49) / (4 * kPi) * 0.9;
  const double mean = kPhotons * p, sigma = std::sqrt(kPhotons * p * (1 - p));
  EXPECT_NEAR(double(caustic.size()), mean, 5 * sigma);
  const double photon_power = 100.0 / kPhotons;
  for (const PhotonImpact& c : caustic) {
    ASSERT_EQ(c.bounce, 1);
    ASSERT_NEAR(c.position[2], 3.0f, 1e-4f);  // the ceiling
    ASSERT_LE(std::fabs(c.position[0] - 2.0f), 1.11f);
    ASSERT_LE(std::fabs(c.position[1] - 2.0f), 1.11f);
    ASSERT_NEAR(DecodeRgbe(c.power).x, photon_power, photon_power / 256);  // RGBE rounding
  }
  // The global map holds the rest: no photon is in both, none is lost.
  std::vector<PhotonImpact> global;
  ASSERT_OK(MapNodes(*db, 0, false, &global));
  EXPECT_EQ(global.size() + caustic.size(), impacts);
  EXPECT_TRUE(Impacts(*db, 0).empty());
  ExpectVerifies(*db);
}

// A lit room without mirrors gets no caustic map, and neither does any room of a building without
// mirrors (L-Shape's mirrors aside, the two-room scene of FiveRooms without its mirror).
TEST(Effects, NoMirrorsNoCausticMap) {
  TempDir tmp;
  std::vector<Room> rooms = FiveRooms();
  rooms.resize(2);
  // Room 0 without its mirror: the mirror's triangles become diffuse floor.
  for (uint16_t& m : rooms[0].triangle_material) {
    if (m != kPortalMaterial) m = 0;
  }
  auto db = WriteBuilding(tmp.Sub("plain"), rooms);
  const TraceSummary trace = Trace(*db, 50000);
  EXPECT_EQ(trace.caustic_impacts, 0u);
  const MapBuildSummary maps = Maps(*db);
  EXPECT_EQ(maps.caustic_maps, 0u);
  EXPECT_EQ(maps.rooms_built, 2u);
  std::vector<PhotonImpact> none;
  EXPECT_TRUE(MapNodes(*db, 0, true, &none).IsNotFound());
  EXPECT_TRUE(MapNodes(*db, 1, true, &none).IsNotFound());
}

// A closed 4 x 4 x 3 m room: black floor and walls, a grey ceiling (0.5), a 1 x 1 m floor mirror
// (0.9) under a 100 W light 0.8 m above the floor. The ceiling's indirect light is nearly all
// caustic (its own reflections fall on black surfaces, or on the mirror and back).
std::vector<Room> CausticRoom() {
  RoomBuilder b(0, {0, 0, 0});
  const uint16_t black = b.AddMaterial({0, 0, 0});
  const uint16_t grey = b.AddMaterial({0.5f, 0.5f, 0.5f});
  const uint16_t mirror = b.AddMaterial({0.9f, 0.9f, 0.9f}, MaterialKind::kMirror);
  b.Box({0, 0, 0}, {4, 4, 3}, black, grey, black);
  b.AxisQuad(2, 0.01f, 1.5f, 2.5f, 1.5f, 2.5f, mirror);
  b.PointLight(0, {2, 2, 0.8f}, {100, 100, 100});
  return {b.room()};
}

Image RenderCeiling(BuildingDb& db, bool direct, RenderSummary* summary) {
  RenderOptions o;
  o.camera.room = 0;
  o.camera.eye = {2, 2, 1.5};
  o.camera.target = {2, 2, 3};
  o.camera.up = {0, 1, 0};
  o.width = o.height = 24;
  o.spp = 1;
  o.threads = 2;
  o.direct = direct;
  Image image;
  EXPECT_OK(RenderImage(db, o, &image, summary));
  return image;
}

double Mean(const Image& image) {
  return std::accumulate(image.rgb.begin(), image.rgb.end(), 0.0) / double(image.rgb.size());
}

// The split is a partition: the impacts' power is in the two maps, each photon once, so the sums
// agree to double rounding; against the statistics (summed before RGBE) within RGBE's relative
// rounding of 2^-8 (grey light: every channel is the largest).
//
// The indirect image (direct light off) of the ceiling with the caustic map equals the one with
// every photon in the global map within its noise. Both estimate the same irradiance from the same
// photons; the mean over the image is a mean of density estimates over the ceiling patch in view,
// whose relative standard deviation is that of the photon count in the patch, 1 / sqrt(N) with N
// the caustic photons in it (the difference of the two is smaller still: they share the photons).
// The kernels' bias differs: over the 0.3 m of the global estimate the irradiance (cos / d^2 from
// the light's image 3.79 m below the ceiling) curves by (0.3 / 3.79)^2 < 1%. So 5 / sqrt(N) + 1%.
TEST(Effects, SplitKeepsPowerAndTheImage) {
  TempDir tmp;
  auto db = WriteBuilding(tmp.Sub("caustic"), CausticRoom());
  Trace(*db, 400000);
  const std::vector<PhotonImpact> impacts = Impacts(*db, 0);
  const double impact_power = PowerSum(impacts);
  const double stats_power = Stats(*db, 0).stored_power[0];

  const MapBuildSummary split = Maps(*db, /*caustic_map=*/true);
  ASSERT_EQ(split.caustic_maps, 1u);
  std::vector<PhotonImpact> global, caustic;
  ASSERT_OK(MapNodes(*db, 0, false, &global));
  ASSERT_OK(MapNodes(*db, 0, true, &caustic));
  EXPECT_EQ(global.size() + caustic.size(), impacts.size());
  EXPECT_NEAR(PowerSum(global) + PowerSum(caustic), impact_power, 1e-9 * impact_power);
  EXPECT_NEAR(impact_power, stats_power, stats_power / 256);
  RenderSummary with_summary;
  const Image with = RenderCeiling(*db, /*direct=*/false, &with_summary);
  EXPECT_GT(with_summary.caustic_gathers, 0u);

  const MapBuildSummary merged = Maps(*db, /*caustic_map=*/false, /*rebuild=*/true);
  EXPECT_EQ(merged.caustic_maps, 0u);
  std::vector<PhotonImpact> all;
  ASSERT_OK(MapNodes(*db, 0, false, &all));
  EXPECT_EQ(all.size(), impacts.size());
  EXPECT_TRUE(MapNodes(*db, 0, true, &caustic).IsNotFound());  // the rebuild dropped it
  RenderSummary without_summary;
  const Image without = RenderCeiling(*db, /*direct=*/false, &without_summary);
  EXPECT_EQ(without_summary.caustic_gathers, 0u);

  // Caustic photons on the ceiling patch in view: the camera 1.5 m below it sees +-1.5 tan(30)
  // = 0.866 m around the centre.
  ASSERT_OK(MapNodes(*db, 0, false, &all));
  uint64_t in_view = 0;
  for (const PhotonImpact& p : impacts) {
    in_view += (p.kd_axis & kImpactCausticFlag) && std::fabs(p.position[0] - 2) < 0.866f &&
               std::fabs(p.position[1] - 2) < 0.866f;
  }
  ASSERT_GT(in_view, 1000u);
  const double mean_with = Mean(with), mean_without = Mean(without);
  ASSERT_GT(mean_without, 0);
  EXPECT_NEAR(mean_with / mean_without, 1.0, 5 / std::sqrt(double(in_view)) + 0.01)
      << "with " << mean_with << ", without " << mean_without << ", " << in_view
      << " caustic photons in view";
}

// --- No indirect pass where albedos are all zero -------------------------------------------------

// Every surface black: photons are absorbed at their first hit (bounce 0, direct light, which the
// shadow rays account for), so the global map holds no reflected photon and the renderer makes no
// indirect gather; the image equals the direct-only one bit for bit. A grey box is the control.
TEST(Effects, AlbedoZeroRendersWithoutIndirectGather) {
  TempDir tmp;
  for (const float albedo : {0.0f, 0.5f}) {
    SCOPED_TRACE("albedo " + std::to_string(albedo));
    RoomBuilder b = ClosedBox(0, {0, 0, 0}, {albedo, albedo, albedo});
    b.PointLight(0, {1.5f, 1.5f, 2}, {10, 10, 10});
    auto db = WriteBuilding(tmp.Sub("box" + std::to_string(int(albedo * 10))), {b.room()});
    Trace(*db, 20000);
    Maps(*db);
    RenderOptions o;
    o.camera.room = 0;
    o.camera.eye = {1.5, 0.5, 1.5};
    o.camera.target = {1.5, 2.5, 1};
    o.width = o.height = 16;
    o.threads = 2;
    Image full, direct_only;
    RenderSummary full_summary, direct_summary;
    ASSERT_OK(RenderImage(*db, o, &full, &full_summary));
    o.indirect = false;
    ASSERT_OK(RenderImage(*db, o, &direct_only, &direct_summary));
    EXPECT_EQ(direct_summary.indirect_gathers, 0u);
    if (albedo == 0) {
      EXPECT_EQ(full_summary.indirect_gathers, 0u);
      EXPECT_EQ(full.rgb, direct_only.rgb);
    } else {
      EXPECT_GT(full_summary.indirect_gathers, 0u);
      EXPECT_GT(Mean(full), Mean(direct_only));
    }
  }
}

}  // namespace
}  // namespace cellar
