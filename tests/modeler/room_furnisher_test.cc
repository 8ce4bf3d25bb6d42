#include "modeler/room_furnisher.h"

#include <gtest/gtest.h>

namespace cellar {
namespace {

// A 5 x 5 m room whose walls are taken, so that TopUp can only place shelves in the open.
struct OpenFloorOnly {
  RoomBuilder b{0, "test", 0, {0, 0, 0}};
  Palette p = Palette::AddTo(b);
  FloorSpace space{{0, 0, 0}, {5, 5, 3}};
  SplitMix64 rng{7};
  OpenFloorOnly() {
    for (const Box3& wall : {Box3{{0, 0, 0}, {5, 0.9, 3}}, Box3{{0, 4.1, 0}, {5, 5, 3}},
                             Box3{{0, 0, 0}, {0.9, 5, 3}}, Box3{{4.1, 0, 0}, {5, 5, 3}}}) {
      space.Occupy(wall);
    }
  }
};

TEST(Modeler, TopUpEndsWithinOneCarcassOfTheBudget) {
  const BookshelfSpec shelf{1.0, 0.34, 2.2, 6, 0};
  const int carcass = BookshelfFrameTriangles(shelf);
  for (int left : {carcass + 12, carcass + 200, 2 * carcass - 12, 2 * carcass + 600}) {
    SCOPED_TRACE(left);
    OpenFloorOnly room;
    RoomFurnisher furnisher(room.b, room.space, room.p, room.rng);
    const uint64_t target = room.b.surface_triangles() + uint64_t(left);
    furnisher.TopUp(target, shelf, true);
    // A budget that leaves less than a pair of carcasses gets a pair of empty ones, not a pair
    // of full shelves (an unsigned subtraction once wrapped around there).
    EXPECT_LE(room.b.surface_triangles(), target + 2 * carcass);
    EXPECT_GT(room.b.surface_triangles() + 2 * carcass, target);
  }
}

}  // namespace
}  // namespace cellar
