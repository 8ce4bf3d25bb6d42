// FloorSpace: where furniture may still go in one box-shaped room.
//
// A room starts empty except for zones that must stay clear (the space in front of each door, the
// stair flight, the line of sight of a view). Each placement finds a spot that keeps the piece
// inside the room, a small gap away from the walls and from every piece already placed, and out
// of every clear zone, then occupies it. Pieces are boxes in their own Frame: local x across the
// piece, local y from its back (0) to its front, z up; the occupied space is the box's world
// bounding box, so a piece never intersects a wall, a portal or another piece.
//
// Thread safety: a FloorSpace is used by one thread.
#pragma once

#include <optional>
#include <vector>

#include "base/split_mix64.h"
#include "modeler/room_builder.h"
#include "schema/vec.h"

namespace cellar {

struct Box3 {
  Vec3d lo, hi;
  // True when the boxes overlap after growing this one by `gap` on every side.
  bool Overlaps(const Box3& o, double gap) const {
    return lo.x - gap < o.hi.x && o.lo.x < hi.x + gap && lo.y - gap < o.hi.y &&
           o.lo.y < hi.y + gap && lo.z - gap < o.hi.z && o.lo.z < hi.z + gap;
  }
};

// The walls of a box room, counter-clockwise seen from above.
enum class RoomWall : uint8_t { kSouth = 0, kEast = 1, kNorth = 2, kWest = 3 };

class FloorSpace {
 public:
  // Gap kept between a piece and the walls, and between two pieces.
  static constexpr double kWallGap = 0.01;
  static constexpr double kPieceGap = 0.02;
  // Pieces stand this far above the floor, so their bases are not coplanar with it.
  static constexpr double kFloorLift = 0.002;

  FloorSpace(Vec3d room_lo, Vec3d room_hi) : lo_(room_lo), hi_(room_hi) {}

  const Vec3d& lo() const { return lo_; }
  const Vec3d& hi() const { return hi_; }

  void KeepClear(const Box3& zone) { clear_zones_.push_back(zone); }
  // Marks space as taken without placing anything there (for example the stairs).
  void Occupy(const Box3& box) { occupied_.push_back(box); }

  // The world box of a piece of local size `size` placed at `frame`.
  static Box3 BoundsOf(const Frame& frame, Vec3d size);
  // True when the box is inside the room (kWallGap from the walls), `gap` from every piece and
  // outside every clear zone.
  bool Fits(const Box3& box, double gap = kPieceGap) const;

  // The frame of the wall's start corner: local x runs along the wall (counter-clockwise), y into
  // the room, z up from `z0` above the floor.
  Frame WallFrame(RoomWall wall, double along, double off_wall, double z0) const;
  double WallLength(RoomWall wall) const;

  // Places a piece with its back `off_wall` from `wall`, scanning along the wall from a random
  // start in steps of 5 cm. On success occupies the space and returns the piece's frame.
  std::optional<Frame> PlaceAgainstWall(RoomWall wall, Vec3d size, double z0, SplitMix64& rng,
                                        double off_wall = kWallGap);
  // Places a piece at exactly `along` on `wall` when it fits there.
  std::optional<Frame> PlaceAt(RoomWall wall, double along, Vec3d size, double z0,
                               double off_wall = kWallGap);
  // The same on every wall, tried in a random order.
  std::optional<Frame> PlaceAgainstAnyWall(Vec3d size, double z0, SplitMix64& rng,
                                           double off_wall = kWallGap);
  // Places a free-standing piece turned by `quarter_turns`, at least `wall_clearance` from the
  // walls and with `clearance` of free floor around it (for chairs and walking), scanning a 10 cm
  // grid from a random start.
  std::optional<Frame> PlaceFree(Vec3d size, int quarter_turns, double clearance,
                                 double wall_clearance, SplitMix64& rng);

 private:
  bool FitsWithClearance(const Box3& box, double clearance) const;

  Vec3d lo_, hi_;
  std::vector<Box3> clear_zones_;
  std::vector<Box3> occupied_;
};

}  // namespace cellar
