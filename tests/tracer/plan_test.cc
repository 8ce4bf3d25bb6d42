// ScenePlan on hand-built buildings whose answers follow from their portal graphs and materials:
// which rooms a light of non-zero power reaches, where the mirrors are and which of them light can
// reach, and whether the building has indirect light at all.
#include "tracer/plan.h"

#include <gtest/gtest.h>

#include "schema/keys.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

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
  // Every room has its facts record: no room was decoded.
  EXPECT_EQ(plan.decoded_rooms, 0u);
  EXPECT_EQ(plan.decoded_bytes, 0u);
}

// A database written before rooms had facts records: the plan decodes those rooms and comes to
// the same answers as from the facts.
TEST(ScenePlan, RoomsWithoutFactsAreDecodedToTheSamePlan) {
  TempDir tmp;
  auto db = WriteBuilding(tmp.Sub("five"), FiveRooms());
  ScenePlan from_facts;
  ASSERT_OK(ComputeScenePlan(*db, &from_facts));
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) -> Status {
    for (uint32_t r : {0u, 2u, 3u}) {
      CELLAR_RETURN_IF_ERROR(txn.Delete(db->tables().rooms, RoomFactsKey(r)));
    }
    return Status::OK();
  }));
  ScenePlan mixed;
  ASSERT_OK(ComputeScenePlan(*db, &mixed));
  EXPECT_EQ(mixed.decoded_rooms, 3u);
  EXPECT_GT(mixed.decoded_bytes, 0u);
  EXPECT_GT(mixed.compressed_bytes, 0u);
  ASSERT_EQ(mixed.rooms.size(), from_facts.rooms.size());
  for (size_t r = 0; r < mixed.rooms.size(); ++r) {
    SCOPED_TRACE("room " + std::to_string(r));
    const RoomPlan &a = from_facts.rooms[r], &b = mixed.rooms[r];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.lights, b.lights);
    EXPECT_EQ(a.emitting_lights, b.emitting_lights);
    EXPECT_EQ(a.portals, b.portals);
    EXPECT_EQ(a.mirror_triangles, b.mirror_triangles);
    EXPECT_EQ(a.reflects, b.reflects);
    EXPECT_EQ(a.reached, b.reached);
    EXPECT_EQ(a.specular_source, b.specular_source);
    EXPECT_EQ(a.may_receive_caustics, b.may_receive_caustics);
  }
  EXPECT_EQ(mixed.light_count, from_facts.light_count);
  EXPECT_EQ(mixed.emitting_light_count, from_facts.emitting_light_count);
  EXPECT_EQ(mixed.caustic_rooms, from_facts.caustic_rooms);
  EXPECT_EQ(mixed.indirect, from_facts.indirect);
}

// Facts stored under another room's key are refused, naming the record.
TEST(ScenePlan, RefusesTheFactsOfAnotherRoom) {
  TempDir tmp;
  auto db = WriteBuilding(tmp.Sub("five"), FiveRooms());
  ASSERT_OK(db->env().Update([&](WriteTransaction& txn) -> Status {
    MappedBytes facts;
    CELLAR_RETURN_IF_ERROR(txn.Get(db->tables().rooms, RoomFactsKey(1), &facts));
    const std::string copy(reinterpret_cast<const char*>(facts.bytes().data()), facts.size());
    return txn.Put(db->tables().rooms, RoomFactsKey(2), copy);
  }));
  ScenePlan plan;
  Status s = ComputeScenePlan(*db, &plan);
  EXPECT_TRUE(s.IsCorruption()) << s.ToString();
  EXPECT_NE(s.ToString().find("the facts of room 1"), std::string::npos) << s.ToString();
  EXPECT_NE(s.ToString().find("rooms key 00000002"), std::string::npos) << s.ToString();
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
