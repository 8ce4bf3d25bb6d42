// RoomFurnisher: places furniture pieces in one room through its FloorSpace.
//
// Placement failures are not errors: a piece that does not fit is left out, and TopUp(), which
// fills the room with bookshelves up to its triangle budget, absorbs the difference. Every choice
// (which wall, where along it, colours, book widths) comes from the room's own random stream, so
// two rooms of the same plan are furnished differently and the same seed furnishes them alike.
//
// Thread safety: used by one thread (it holds references to one room's builder and space).
#pragma once

#include <cstdint>
#include <optional>

#include "modeler/floor_space.h"
#include "modeler/furniture.h"
#include "modeler/palette.h"
#include "base/split_mix64.h"
#include "modeler/room_builder.h"

namespace cellar {

class RoomFurnisher {
 public:
  RoomFurnisher(RoomBuilder& b, FloorSpace& space, const Palette& p, SplitMix64& rng)
      : b_(b), space_(space), p_(p), rng_(rng) {}

  RoomBuilder& builder() { return b_; }
  FloorSpace& space() { return space_; }
  const Palette& palette() const { return p_; }
  SplitMix64& rng() { return rng_; }

  // Places a piece of `size` against some wall (see FloorSpace::PlaceAgainstAnyWall) and, when it
  // fits, calls add(frame). Returns whether it was placed.
  template <typename AddFn>
  bool OnWall(Vec3d size, double z0, AddFn add, double off_wall = FloorSpace::kWallGap) {
    std::optional<Frame> f = space_.PlaceAgainstAnyWall(size, z0, rng_, off_wall);
    if (f) add(*f);
    return f.has_value();
  }
  // The same for a free-standing piece (see FloorSpace::PlaceFree).
  template <typename AddFn>
  bool Free(Vec3d size, int quarter_turns, double clearance, double wall_clearance, AddFn add) {
    std::optional<Frame> f = space_.PlaceFree(size, quarter_turns, clearance, wall_clearance, rng_);
    if (f) add(*f);
    return f.has_value();
  }
  // The same at exactly `along` on `wall` (see FloorSpace::PlaceAt).
  template <typename AddFn>
  bool At(RoomWall wall, double along, Vec3d size, double z0, AddFn add) {
    std::optional<Frame> f = space_.PlaceAt(wall, along, size, z0);
    if (f) add(*f);
    return f.has_value();
  }

  void Workstation();
  void Plant();
  void Radiator(double width);
  void FilingCabinet();
  void LowCabinet();
  void CoatStand();
  void TrashBin();
  void Whiteboard();
  void NoticeBoard();
  void Mirror();
  void FloorLamp();
  void FireExtinguisher();
  void Bench();
  // A sofa against a wall and a coffee table in the open.
  void Lounge();

  // Adds bookshelves against the walls (and, when `free_standing`, back-to-back pairs in the
  // open) until the room holds `target` triangles or nothing more fits. The last shelf gets only
  // the books the budget leaves, so the room ends within one shelf carcass of its target.
  void TopUp(uint64_t target, const BookshelfSpec& shelf, bool free_standing);

 private:
  RoomBuilder& b_;
  FloorSpace& space_;
  const Palette& p_;
  SplitMix64& rng_;
};

}  // namespace cellar
