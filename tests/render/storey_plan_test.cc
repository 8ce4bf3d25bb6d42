// Storey plans (render/storey_plan.h): a storey of one room is that room's plan view bit for bit,
// and a storey of two rooms shows each room's floor where the storey's box puts it.
#include "render/storey_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "render/camera.h"
#include "render/work_plane.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_buildings.h"

namespace cellar {
namespace {

RenderOptions DirectOnly(int w, int h) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.spp = 4;
  o.indirect = false;
  o.preview = true;  // untraced: the rooms' own lights by shadow rays
  return o;
}

TEST(StoreyPlan, OneRoomStoreyIsTheRoomsPlanView) {
  TempDir dir;
  auto db = GeneratedBuilding(dir.Sub("box"), "box");
  ASSERT_NE(db, nullptr);
  Room room;
  {
    ReadTransaction txn;
    ASSERT_OK(db->env().BeginRead(&txn));
    ASSERT_OK(ReadRoom(txn, db->tables(), 0, &room));
  }
  Bounds3f b;
  for (const Vec3f& v : room.vertices) b.Extend(v);
  RenderOptions o = DirectOnly(21, 21);  // the box's square footprint fills a square image
  Image storey;
  RenderSummary s;
  ASSERT_OK(RenderStoreyPlan(*db, 0, o, &storey, &s));
  o.camera = PlanCamera(0, room.origin + Vec3d(b.lo), room.origin + Vec3d(b.hi), o.width, o.height);
  Image plan;
  ASSERT_OK(RenderImage(*db, o, &plan, &s));
  ASSERT_EQ(storey.rgb.size(), plan.rgb.size());
  EXPECT_EQ(std::memcmp(storey.rgb.data(), plan.rgb.data(), plan.rgb.size() * sizeof(float)), 0);
  EXPECT_GT(*std::max_element(plan.rgb.begin(), plan.rgb.end()), 0.0f);
  // A storey with no room: one error naming the storeys there are.
  const Status none = RenderStoreyPlan(*db, 3, o, &storey, &s);
  EXPECT_TRUE(none.IsNotFound());
  EXPECT_NE(none.message().find("storeys are 0 to 0"), std::string::npos) << none.message();
}

// two-rooms: each room's floor shows, lit, at the pixel its floor's centre maps to (the storey's
// box centred, its longer side filling the image, north up); a pixel over neither floor is black.
TEST(StoreyPlan, EachRoomShowsWhereItsFloorIs) {
  TempDir dir;
  auto db = GeneratedBuilding(dir.Sub("two"), "two-rooms");
  ASSERT_NE(db, nullptr);
  std::vector<RoomFloor> floors;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  {
    ReadTransaction txn;
    ASSERT_OK(db->env().BeginRead(&txn));
    for (uint32_t i = 0; i < db->meta().room_count; ++i) {
      Room r;
      ASSERT_OK(ReadRoom(txn, db->tables(), i, &r));
      ASSERT_EQ(r.floor, 0u);
      floors.push_back(FloorOf(r));
      for (const Vec3f& v : r.vertices) {
        x0 = std::min(x0, r.origin.x + v.x);
        y0 = std::min(y0, r.origin.y + v.y);
        x1 = std::max(x1, r.origin.x + v.x);
        y1 = std::max(y1, r.origin.y + v.y);
      }
    }
  }
  ASSERT_EQ(floors.size(), 2u);
  const RenderOptions o = DirectOnly(64, 32);
  Image image;
  RenderSummary s;
  ASSERT_OK(RenderStoreyPlan(*db, 0, o, &image, &s));
  const double p = std::max((x1 - x0) / 64, (y1 - y0) / 32);
  const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  int lit_over_floor = 0, over_floor = 0;
  for (int j = 0; j < 32; ++j) {
    for (int i = 0; i < 64; ++i) {
      const double x = cx + (i + 0.5 - 32) * p, y = cy - (j + 0.5 - 16) * p;
      const float* px = &image.rgb[3 * (size_t(j) * 64 + size_t(i))];
      const bool over = floors[0].Covers(x, y) || floors[1].Covers(x, y);
      if (!over) {
        EXPECT_EQ(px[0] + px[1] + px[2], 0.0f) << i << " " << j;
        continue;
      }
      ++over_floor;
      lit_over_floor += px[0] + px[1] + px[2] > 0;
    }
  }
  EXPECT_GT(over_floor, 64 * 32 / 2);
  // The room without the light is lit through the door only: some of its floor is in shadow.
  EXPECT_GT(lit_over_floor, over_floor / 4);
}

}  // namespace
}  // namespace cellar
