// Helpers shared by the accel tests: one Embree device for the process, and a room's grid built
// in memory.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <utility>

#include "accel/room_accel.h"
#include "accel/uniform_grid.h"

namespace cellar {

inline RayDevice& Device() {
  static std::unique_ptr<RayDevice> device = [] {
    std::unique_ptr<RayDevice> d;
    EXPECT_TRUE(RayDevice::Create(&d).ok());
    return d;
  }();
  return *device;
}

// The grid reads `room`'s arrays in place: `room` outlives it, unmodified.
inline std::unique_ptr<RoomAccel> GridOf(const Room& room) {
  RoomGrid grid;
  BuildRoomGrid(room, &grid);
  EXPECT_TRUE(CheckGridMatchesRoom(grid, room).ok());
  return UniformGridAccel::Create(room, std::move(grid));
}

}  // namespace cellar
