#include "lift/world/items.h"

#include <stdexcept>

namespace lift::world {
namespace {

const std::vector<std::string>& BlockNames() {
  static const std::vector<std::string> v = {"air", "grass_block", "dirt",   "stone",      "sand",  "water",
                                             "log", "leaves",      "flower", "tall_grass", "wheat", "sunflower"};
  return v;
}
const std::vector<std::string>& BlockDisplayNames() {
  static const std::vector<std::string> v = {"air",  "grass block", "dirt",   "stone", "sand",  "water",
                                             "wood", "leaves",      "flower", "grass", "wheat", "sunflower"};
  return v;
}
const std::vector<std::string>& ItemNames() {
  static const std::vector<std::string> v = {
      "none",         "bucket", "milk_bucket", "water_bucket", "shears",   "diamond_sword", "wool",   "raw_chicken",
      "feather",      "beef",   "leather",     "mutton",       "porkchop", "log",           "string", "spider_eye",
      "rotten_flesh", "dirt",   "sand",        "wheat",        "flower",   "wheat_seeds"};
  return v;
}
const std::vector<std::string>& ItemDisplayNames() {
  static const std::vector<std::string> v = {
      "nothing",      "bucket", "milk bucket", "water bucket", "shears",   "diamond sword", "wool",   "raw chicken",
      "feather",      "beef",   "leather",     "mutton",       "porkchop", "log",           "string", "spider eye",
      "rotten flesh", "dirt",   "sand",        "wheat",        "flower",   "wheat seeds"};
  return v;
}
const std::vector<std::string>& SpeciesNames() {
  static const std::vector<std::string> v = {"cow", "sheep", "chicken", "pig", "horse", "spider", "zombie"};
  return v;
}

template <typename E>
E ParseName(const std::vector<std::string>& names, const std::string& name, const char* what) {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<E>(i);
  }
  std::string valid;
  for (const auto& n : names) valid += (valid.empty() ? "" : ", ") + n;
  throw std::invalid_argument(std::string("unknown ") + what + " '" + name + "'; valid: " + valid);
}

template <typename E>
const std::string& At(const std::vector<std::string>& names, E e) {
  const size_t i = static_cast<size_t>(e);
  if (i >= names.size()) throw std::invalid_argument("bad enum value " + std::to_string(i));
  return names[i];
}

}  // namespace

const std::string& BlockName(Block b) { return At(BlockNames(), b); }
const std::string& ItemName(Item i) { return At(ItemNames(), i); }
const std::string& SpeciesName(Species s) { return At(SpeciesNames(), s); }
const std::string& BlockDisplayName(Block b) { return At(BlockDisplayNames(), b); }
const std::string& ItemDisplayName(Item i) { return At(ItemDisplayNames(), i); }
Block ParseBlock(const std::string& name) { return ParseName<Block>(BlockNames(), name, "block"); }
Item ParseItem(const std::string& name) { return ParseName<Item>(ItemNames(), name, "item"); }
Species ParseSpecies(const std::string& name) { return ParseName<Species>(SpeciesNames(), name, "species"); }

bool IsSolid(Block b) {
  switch (b) {
    case Block::kGrassBlock:
    case Block::kDirt:
    case Block::kStone:
    case Block::kSand:
    case Block::kLog:
    case Block::kLeaves: return true;
    default: return false;
  }
}

bool IsPlant(Block b) {
  return b == Block::kFlower || b == Block::kTallGrass || b == Block::kWheat || b == Block::kSunflower;
}

bool IsHostile(Species s) { return s == Species::kSpider || s == Species::kZombie; }

}  // namespace lift::world
