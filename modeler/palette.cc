#include "modeler/palette.h"

#include <string>

namespace cellar {
namespace {

uint16_t Diffuse(RoomBuilder& b, const char* name, float r, float g, float bl) {
  Material m;
  m.kind = MaterialKind::kDiffuse;
  m.albedo = {r, g, bl};
  m.name = name;
  return b.AddMaterial(m);
}

}  // namespace

Palette Palette::AddTo(RoomBuilder& b) {
  Palette p;
  p.wall_paint = Diffuse(b, "white paint", 0.88f, 0.87f, 0.84f);
  p.ceiling_paint = Diffuse(b, "ceiling paint", 0.90f, 0.90f, 0.88f);
  p.wood_floor = Diffuse(b, "oak floor", 0.55f, 0.42f, 0.30f);
  p.carpet = Diffuse(b, "grey carpet", 0.40f, 0.42f, 0.45f);
  p.tiles = Diffuse(b, "stone tiles", 0.60f, 0.58f, 0.55f);
  p.wood = Diffuse(b, "walnut", 0.52f, 0.38f, 0.24f);
  p.dark_wood = Diffuse(b, "dark wood", 0.30f, 0.20f, 0.12f);
  p.light_wood = Diffuse(b, "birch", 0.66f, 0.56f, 0.40f);
  p.metal = Diffuse(b, "brushed steel", 0.55f, 0.56f, 0.58f);
  p.chrome = Diffuse(b, "chrome", 0.75f, 0.75f, 0.77f);
  p.black_plastic = Diffuse(b, "black plastic", 0.05f, 0.05f, 0.06f);
  p.grey_plastic = Diffuse(b, "grey plastic", 0.40f, 0.41f, 0.43f);
  p.screen = Diffuse(b, "screen", 0.02f, 0.02f, 0.03f);
  p.fabric_blue = Diffuse(b, "blue fabric", 0.15f, 0.22f, 0.45f);
  p.fabric_red = Diffuse(b, "red fabric", 0.50f, 0.12f, 0.10f);
  p.fabric_green = Diffuse(b, "green fabric", 0.18f, 0.38f, 0.20f);
  p.fabric_grey = Diffuse(b, "grey fabric", 0.35f, 0.35f, 0.37f);
  p.leather = Diffuse(b, "brown leather", 0.30f, 0.16f, 0.09f);
  p.paper = Diffuse(b, "paper", 0.80f, 0.80f, 0.76f);
  p.whiteboard = Diffuse(b, "whiteboard", 0.83f, 0.83f, 0.83f);
  p.cork = Diffuse(b, "cork", 0.55f, 0.40f, 0.25f);
  p.leaf = Diffuse(b, "leaves", 0.12f, 0.35f, 0.10f);
  p.soil = Diffuse(b, "soil", 0.15f, 0.10f, 0.07f);
  p.terracotta = Diffuse(b, "terracotta", 0.55f, 0.28f, 0.18f);
  p.signal_red = Diffuse(b, "signal red", 0.60f, 0.05f, 0.04f);
  p.brass = Diffuse(b, "brass", 0.60f, 0.45f, 0.20f);
  p.ocean = Diffuse(b, "globe ocean", 0.15f, 0.30f, 0.55f);
  Material mirror;
  mirror.kind = MaterialKind::kMirror;
  mirror.albedo = {0.9f, 0.9f, 0.9f};
  mirror.name = "mirror";
  p.mirror = b.AddMaterial(mirror);
  static constexpr float kCovers[8][3] = {
      {0.55f, 0.10f, 0.08f}, {0.10f, 0.20f, 0.45f}, {0.12f, 0.35f, 0.15f}, {0.70f, 0.60f, 0.30f},
      {0.25f, 0.12f, 0.30f}, {0.65f, 0.62f, 0.55f}, {0.08f, 0.08f, 0.09f}, {0.60f, 0.30f, 0.08f}};
  for (int i = 0; i < 8; ++i) {
    const std::string name = "book cover " + std::to_string(i + 1);
    p.book_covers[i] = Diffuse(b, name.c_str(), kCovers[i][0], kCovers[i][1], kCovers[i][2]);
  }
  return p;
}

}  // namespace cellar
