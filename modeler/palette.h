// Palette: the materials furnished rooms are made of, added to one room.
//
// Albedos are plausible measured-ish values (white paint ~0.7, floors ~0.35, wood ~0.45); all are
// inside [0, 1) as Room::Validate requires. Every room gets the whole palette, so a material has
// the same name and value in every room (the OBJ writer relies on names to share materials).
#pragma once

#include <array>
#include <cstdint>

#include "modeler/room_builder.h"

namespace cellar {

struct Palette {
  uint16_t wall_paint, ceiling_paint, wood_floor, carpet, tiles;
  uint16_t wood, dark_wood, light_wood, metal, chrome, black_plastic, grey_plastic, screen;
  uint16_t fabric_blue, fabric_red, fabric_green, fabric_grey, leather;
  uint16_t paper, whiteboard, cork, leaf, soil, terracotta, signal_red, brass, ocean;
  uint16_t mirror;
  std::array<uint16_t, 8> book_covers;

  // Adds every material to `builder` and returns their indices.
  static Palette AddTo(RoomBuilder& builder);
};

}  // namespace cellar
