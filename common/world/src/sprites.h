// Pixel-art sprites of entities and items (internal to the renderer).
#pragma once

#include <cstdint>
#include <vector>

#include "lift/world/items.h"

namespace lift::world {

// Texel: 0 = transparent; else 0xAARRGGBB with A = 255 (lit) or 254
// (emissive: not darkened at night, e.g. spider eyes).
struct Sprite {
  int w = 0;
  int h = 0;
  std::vector<uint32_t> px;  // row-major, top row first, facing right
  uint32_t At(int x, int y) const { return px[static_cast<size_t>(y) * w + x]; }
};
inline constexpr uint32_t kEmissiveAlpha = 254;

struct EntityLook {
  const Sprite* side;
  const Sprite* front;
  const Sprite* side_lying;  // side rotated 90 degrees (death)
  const Sprite* front_lying;
  float side_width;   // world size of the side view (blocks)
  float front_width;  // world size of the front view
  float height;
};

const EntityLook& LookOf(Species species, bool sheared);
const Sprite& ItemIcon(Item item);       // 12x12
const Sprite& ItemIconSmall(Item item);  // 6x6 (hotbar at scale 1)
const Sprite& HandSprite();              // empty hand (arm), 12x12
// 8x8 masks for plants (tall grass, flower, wheat) and 8x16 (sunflower).
const Sprite& PlantSprite(Block block);
// 4x4 round mask for particles (drawn in a solid colour).
const Sprite& PuffSprite();
// 8x8 crack overlay of stage 1..4 (texels: 1 = crack).
const Sprite& CrackSprite(int stage);

}  // namespace lift::world
