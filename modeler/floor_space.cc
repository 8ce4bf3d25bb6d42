#include "modeler/floor_space.h"

#include <algorithm>
#include <cmath>

namespace cellar {

Box3 FloorSpace::BoundsOf(const Frame& frame, Vec3d size) {
  Box3 b{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  for (int i = 0; i < 8; ++i) {
    const Vec3d p =
        frame.Point({(i & 1) ? size.x : 0.0, (i & 2) ? size.y : 0.0, (i & 4) ? size.z : 0.0});
    b.lo = Min(b.lo, p);
    b.hi = Max(b.hi, p);
  }
  return b;
}

bool FloorSpace::Fits(const Box3& box, double gap) const {
  // A tiny tolerance: pieces placed exactly kWallGap from a wall must fit despite rounding.
  constexpr double kEps = 1e-9;
  if (box.lo.x < lo_.x + kWallGap - kEps || box.lo.y < lo_.y + kWallGap - kEps ||
      box.hi.x > hi_.x - kWallGap + kEps || box.hi.y > hi_.y - kWallGap + kEps ||
      box.lo.z < lo_.z - kEps || box.hi.z > hi_.z - 0.3) {
    return false;
  }
  for (const Box3& z : clear_zones_) {
    if (box.Overlaps(z, 0)) return false;
  }
  for (const Box3& o : occupied_) {
    if (box.Overlaps(o, gap)) return false;
  }
  return true;
}

bool FloorSpace::FitsWithClearance(const Box3& box, double clearance) const {
  if (!Fits(box)) return false;
  // The clearance ring is walking space: it may reach the walls but no piece or clear zone.
  Box3 ring = box;
  ring.lo.x -= clearance;
  ring.lo.y -= clearance;
  ring.hi.x += clearance;
  ring.hi.y += clearance;
  ring.lo.z = lo_.z;
  for (const Box3& o : occupied_) {
    if (ring.Overlaps(o, 0)) return false;
  }
  return true;
}

double FloorSpace::WallLength(RoomWall wall) const {
  return (wall == RoomWall::kSouth || wall == RoomWall::kNorth) ? hi_.x - lo_.x : hi_.y - lo_.y;
}

Frame FloorSpace::WallFrame(RoomWall wall, double along, double off_wall, double z0) const {
  const double z = lo_.z + kFloorLift + z0;
  switch (wall) {
    case RoomWall::kSouth:
      return Frame::At({lo_.x + along, lo_.y + off_wall, z}, 0);
    case RoomWall::kEast:
      return Frame::At({hi_.x - off_wall, lo_.y + along, z}, 1);
    case RoomWall::kNorth:
      return Frame::At({hi_.x - along, hi_.y - off_wall, z}, 2);
    case RoomWall::kWest:
    default:
      return Frame::At({lo_.x + off_wall, hi_.y - along, z}, 3);
  }
}

std::optional<Frame> FloorSpace::PlaceAgainstWall(RoomWall wall, Vec3d size, double z0,
                                                  SplitMix64& rng, double off_wall) {
  constexpr double kStep = 0.05;
  const double length = WallLength(wall);
  const int steps = int(std::floor((length - size.x) / kStep));
  if (steps < 0) return std::nullopt;
  const int start = int(rng.Below(uint32_t(steps + 1)));
  for (int k = 0; k <= steps; ++k) {
    const int s = (start + k) % (steps + 1);
    const Frame f = WallFrame(wall, s * kStep, off_wall, z0);
    const Box3 b = BoundsOf(f, size);
    if (Fits(b)) {
      occupied_.push_back(b);
      return f;
    }
  }
  return std::nullopt;
}

std::optional<Frame> FloorSpace::PlaceAt(RoomWall wall, double along, Vec3d size, double z0,
                                         double off_wall) {
  const Frame f = WallFrame(wall, along, off_wall, z0);
  const Box3 b = BoundsOf(f, size);
  if (!Fits(b)) return std::nullopt;
  occupied_.push_back(b);
  return f;
}

std::optional<Frame> FloorSpace::PlaceAgainstAnyWall(Vec3d size, double z0, SplitMix64& rng,
                                                     double off_wall) {
  const int first = int(rng.Below(4));
  for (int k = 0; k < 4; ++k) {
    if (auto f = PlaceAgainstWall(RoomWall((first + k) % 4), size, z0, rng, off_wall)) return f;
  }
  return std::nullopt;
}

std::optional<Frame> FloorSpace::PlaceFree(Vec3d size, int quarter_turns, double clearance,
                                           double wall_clearance, SplitMix64& rng) {
  constexpr double kStep = 0.1;
  const bool turned = (quarter_turns % 2) != 0;
  const double w = turned ? size.y : size.x, d = turned ? size.x : size.y;
  const double x0 = lo_.x + wall_clearance, y0 = lo_.y + wall_clearance;
  const int nx = int(std::floor((hi_.x - wall_clearance - w - x0) / kStep));
  const int ny = int(std::floor((hi_.y - wall_clearance - d - y0) / kStep));
  if (nx < 0 || ny < 0) return std::nullopt;
  const uint32_t cells = uint32_t((nx + 1) * (ny + 1));
  const uint32_t start = rng.Below(cells);
  const Frame turn = Frame::At({}, quarter_turns);
  for (uint32_t k = 0; k < cells; ++k) {
    const uint32_t c = (start + k) % cells;
    const double bx = x0 + (c % uint32_t(nx + 1)) * kStep, by = y0 + (c / uint32_t(nx + 1)) * kStep;
    // The frame origin is the piece's local (0, 0); find where it goes so that the turned
    // piece's bounding box starts at (bx, by).
    const Box3 at_zero = BoundsOf(turn, size);
    const Frame f =
        Frame::At({bx - at_zero.lo.x, by - at_zero.lo.y, lo_.z + kFloorLift}, quarter_turns);
    const Box3 b = BoundsOf(f, size);
    if (FitsWithClearance(b, clearance)) {
      occupied_.push_back(b);
      return f;
    }
  }
  return std::nullopt;
}

}  // namespace cellar
