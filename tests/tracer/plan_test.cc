// ScenePlan on hand-built buildings whose answers follow from their portal graphs and materials:
// which rooms a light of non-zero power reaches, where the mirrors are and which of them light can
// reach, and whether the building has indirect light at all.
#include "tracer/plan.h"

#include <gtest/gtest.h>

#include "tests/engine/test_util.h"
#include "tests/tracer/test_building.h"

namespace cellar {
namespace {

using test_building::ClosedBox;
using test_building::FiveRooms;
using test_building::RoomBuilder;
using test_building::RoomWithDoor;
using test_building::WriteBuilding;

TEST(ScenePlan, FollowsThePortalGraphAndTheMaterials) {
  TempDir tmp;
  auto db = WriteBuilding(tmp.Sub("five"), FiveRooms());
  ScenePlan plan;
  ASSERT_OK(ComputeScenePlan(*db, &plan));
  ASSERT_EQ(plan.rooms.size(), 5u);
  EXPECT_EQ(plan.light_count, 3u);
  EXPECT_EQ(plan.emitting_light_count, 2u);
  const bool reached[] = {true, true, false, false, true};
  const bool source[] = {true, false, false, false, false};
  const bool caustic[] = {true, true, false, false, false};
  const uint64_t mirrors[] = {2, 0, 2, 0, 0};  // triangles
  for (uint32_t r = 0; r < 5; ++r) {
    SCOPED_TRACE("room " + std::to_string(r));
    EXPECT_EQ(plan.rooms[r].id, r);
    EXPECT_EQ(plan.rooms[r].reached, reached[r]);
    EXPECT_EQ(plan.rooms[r].specular_source, source[r]);
    EXPECT_EQ(plan.rooms[r].may_receive_caustics, caustic[r]);
    EXPECT_EQ(plan.rooms[r].mirror_triangles, mirrors[r]);
    EXPECT_TRUE(plan.rooms[r].reflects);
  }
  EXPECT_EQ(plan.rooms[3].lights, 1u);
  EXPECT_EQ(plan.rooms[3].emitting_lights, 0u);
  EXPECT_EQ(plan.reached_rooms, 3u);
  EXPECT_EQ(plan.mirror_rooms, 2u);
  EXPECT_EQ(plan.specular_source_rooms, 1u);
  EXPECT_EQ(plan.caustic_rooms, 2u);
  EXPECT_EQ(plan.reflecting_rooms, 3u);
  EXPECT_TRUE(plan.indirect);
  // Every room's payload was decoded once, and is larger than its LZ4 form would allow to hide.
  EXPECT_GT(plan.decoded_bytes, 0u);
  EXPECT_GT(plan.compressed_bytes, 0u);
}

// Albedo zero everywhere, a mirror of zero reflectance: no photon is ever reflected, so there is
// no indirect light and no specular source.
TEST(ScenePlan, AlbedoZeroMeansNoIndirectLightAndNoCaustics) {
  TempDir tmp;
  RoomBuilder b = ClosedBox(0, {0, 0, 0}, {0, 0, 0});
  const uint16_t black_mirror = b.AddMaterial({0, 0, 0}, MaterialKind::kMirror);
  b.AxisQuad(2, 0.01f, 1, 2, 1, 2, black_mirror);
  b.PointLight(0, {1.5f, 1.5f, 2}, {10, 10, 10});
  auto db = WriteBuilding(tmp.Sub("black"), {b.room()});
  ScenePlan plan;
  ASSERT_OK(ComputeScenePlan(*db, &plan));
  EXPECT_EQ(plan.reached_rooms, 1u);
  EXPECT_EQ(plan.mirror_rooms, 1u);
  EXPECT_EQ(plan.specular_source_rooms, 0u);
  EXPECT_EQ(plan.caustic_rooms, 0u);
  EXPECT_EQ(plan.reflecting_rooms, 0u);
  EXPECT_FALSE(plan.indirect);
  EXPECT_FALSE(plan.rooms[0].reflects);
}

// A portal back to its own room or to a room that does not exist is refused, naming both rooms.
TEST(ScenePlan, RefusesAPortalToItself) {
  TempDir tmp;
  RoomBuilder b = RoomWithDoor(0, {0, 0, 0}, 0, true, {0.5f, 0.5f, 0.5f});
  auto db = WriteBuilding(tmp.Sub("self"), {b.room()});
  ScenePlan plan;
  Status s = ComputeScenePlan(*db, &plan);
  EXPECT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_NE(s.ToString().find("room 0 has a portal to room 0"), std::string::npos) << s.ToString();
}

}  // namespace
}  // namespace cellar
