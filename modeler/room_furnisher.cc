#include "modeler/room_furnisher.h"

#include <algorithm>

namespace cellar {

void RoomFurnisher::Workstation() {
  auto add = [&](const Frame& f) { AddWorkstation(b_, f, p_, rng_); };
  if (!OnWall(kWorkstationSize, 0, add)) Free(kWorkstationSize, int(rng_.Below(4)), 0.3, 0.6, add);
}

void RoomFurnisher::Plant() {
  OnWall(kPlantSize, 0, [&](const Frame& f) { AddPlant(b_, f, p_, rng_); });
}

void RoomFurnisher::Radiator(double width) {
  OnWall(
      RadiatorSize(width), 0.12, [&](const Frame& f) { AddRadiator(b_, f, width, p_); }, 0.05);
}

void RoomFurnisher::FilingCabinet() {
  OnWall(kFilingCabinetSize, 0, [&](const Frame& f) { AddFilingCabinet(b_, f, p_); });
}

void RoomFurnisher::LowCabinet() {
  OnWall(kLowCabinetSize, 0, [&](const Frame& f) { AddLowCabinet(b_, f, p_); });
}

void RoomFurnisher::CoatStand() {
  OnWall(kCoatStandSize, 0, [&](const Frame& f) { AddCoatStand(b_, f, p_); });
}

void RoomFurnisher::TrashBin() {
  OnWall(kTrashBinSize, 0, [&](const Frame& f) { AddTrashBin(b_, f, p_); });
}

void RoomFurnisher::Whiteboard() {
  OnWall(kWhiteboardSize, 0.9, [&](const Frame& f) { AddWhiteboard(b_, f, p_); });
}

void RoomFurnisher::NoticeBoard() {
  OnWall(kNoticeBoardSize, 1.1, [&](const Frame& f) { AddNoticeBoard(b_, f, p_, rng_); });
}

void RoomFurnisher::Mirror() {
  OnWall(kMirrorSize, 1.0, [&](const Frame& f) { AddMirror(b_, f, p_); });
}

void RoomFurnisher::FloorLamp() {
  OnWall(kFloorLampSize, 0, [&](const Frame& f) { AddFloorLamp(b_, f, p_); });
}

void RoomFurnisher::FireExtinguisher() {
  OnWall(kFireExtinguisherSize, 0, [&](const Frame& f) { AddFireExtinguisher(b_, f, p_); });
}

void RoomFurnisher::Bench() {
  OnWall(kBenchSize, 0, [&](const Frame& f) { AddBench(b_, f, p_, rng_); });
}

void RoomFurnisher::Lounge() {
  OnWall(kSofaSize, 0, [&](const Frame& f) { AddSofa(b_, f, p_, rng_); });
  Free(kCoffeeTableSize, int(rng_.Below(2)), 0.4, 0.9,
       [&](const Frame& f) { AddCoffeeTable(b_, f, p_, rng_); });
}

void RoomFurnisher::TopUp(uint64_t target, const BookshelfSpec& shelf, bool free_standing) {
  const int frame = BookshelfFrameTriangles(shelf);
  for (;;) {
    const uint64_t have = b_.surface_triangles();
    if (have + frame + 12 > target) return;
    const int wanted = int((target - have - frame) / 12);
    bool placed = false;
    for (double width : {shelf.width, 0.6}) {
      BookshelfSpec s = shelf;
      s.width = width;
      s.books = std::min(wanted, BookshelfCapacity(s));
      if (OnWall({s.width, s.depth, s.height}, 0,
                 [&](const Frame& f) { AddBookshelf(b_, f, s, p_, rng_); })) {
        placed = true;
        break;
      }
    }
    if (!placed && free_standing) {
      BookshelfSpec s = shelf;
      // Signed: a budget with less than two carcasses left gets a pair of empty ones, not an
      // unsigned wrap-around's worth of books.
      const int64_t left = int64_t(target) - int64_t(have) - 2 * int64_t(frame);
      const int both = int(std::max<int64_t>(0, left / 12));
      const int books = std::min(both, 2 * BookshelfCapacity(s));
      placed = Free({s.width, 2 * s.depth + 0.01, s.height}, int(rng_.Below(2)), 0.8, 1.0,
                    [&](const Frame& f) {
                      s.books = (books + 1) / 2;
                      AddBookshelf(b_, f.Child({s.width, s.depth, 0}, 2), s, p_, rng_);
                      s.books = books / 2;
                      AddBookshelf(b_, f.Child({0, s.depth + 0.01, 0}), s, p_, rng_);
                    });
    }
    if (!placed) return;
  }
}

}  // namespace cellar
