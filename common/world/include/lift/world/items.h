// Blocks, items and entity species of the embedded world, with their
// machine names (snake_case, MineDojo-like: used in counters and events) and
// display names (the words of the paper's prompt: used in the scene
// description).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lift::world {

enum class Block : uint8_t {
  kAir = 0,
  kGrassBlock,
  kDirt,
  kStone,
  kSand,
  kWater,
  kLog,
  kLeaves,
  kFlower,     // plant (non-solid)
  kTallGrass,  // plant (non-solid), "grass" in the prompt
  kWheat,      // plant (non-solid)
  kSunflower,  // plant (non-solid), two blocks tall
};
inline constexpr int kNumBlocks = 12;

enum class Item : uint8_t {
  kNone = 0,
  kBucket,
  kMilkBucket,
  kWaterBucket,
  kShears,
  kDiamondSword,
  kWool,
  kRawChicken,
  kFeather,
  kBeef,
  kLeather,
  kMutton,
  kPorkchop,
  kLog,
  kString,
  kSpiderEye,
  kRottenFlesh,
  kDirt,
  kSand,
  kWheat,
  kFlower,
  kWheatSeeds,
};
inline constexpr int kNumItems = 22;

enum class Species : uint8_t {
  kCow = 0,
  kSheep,
  kChicken,
  kPig,
  kHorse,
  kSpider,
  kZombie,
};
inline constexpr int kNumSpecies = 7;

// Machine names: "grass_block", "log", "milk_bucket", "raw_chicken",
// "diamond_sword", "cow", ... ("none" for Item::kNone, "air" for kAir).
const std::string& BlockName(Block block);
const std::string& ItemName(Item item);
const std::string& SpeciesName(Species species);
// Display names (the paper prompt's words): "grass block", "wood" (log),
// "grass" (tall grass), "milk bucket", "diamond sword", "raw chicken", ...
const std::string& BlockDisplayName(Block block);
const std::string& ItemDisplayName(Item item);

// Inverse of the machine names; throw std::invalid_argument listing valid names.
Block ParseBlock(const std::string& name);
Item ParseItem(const std::string& name);
Species ParseSpecies(const std::string& name);

// Solid blocks stop movement and rays; plants and water do not stop movement.
bool IsSolid(Block block);
bool IsPlant(Block block);
bool IsHostile(Species species);  // spider, zombie

}  // namespace lift::world
