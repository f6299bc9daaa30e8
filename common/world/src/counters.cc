#include <stdexcept>

#include "lift/world/world.h"

namespace lift::world {

int32_t Counters::Get(const std::string& group, const std::string& name) const {
  if (group == "inventory") return inventory[static_cast<int>(ParseItem(name))];
  if (group == "kill_entity") return kill_entity[static_cast<int>(ParseSpecies(name))];
  if (group == "use_item") return use_item[static_cast<int>(ParseItem(name))];
  if (group == "mine_block") return mine_block[static_cast<int>(ParseBlock(name))];
  throw std::invalid_argument("unknown counter group '" + group +
                              "'; valid: inventory, kill_entity, use_item, mine_block");
}

std::vector<int32_t> Counters::Flatten() const {
  std::vector<int32_t> out;
  out.reserve(FlatNames().size());
  for (int i = 1; i < kNumItems; ++i) out.push_back(inventory[i]);
  for (int i = 0; i < kNumSpecies; ++i) out.push_back(kill_entity[i]);
  for (int i = 1; i < kNumItems; ++i) out.push_back(use_item[i]);
  for (int i = 1; i < kNumBlocks; ++i) out.push_back(mine_block[i]);
  return out;
}

const std::vector<std::string>& Counters::FlatNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (int i = 1; i < kNumItems; ++i) v.push_back("inventory." + ItemName(static_cast<Item>(i)));
    for (int i = 0; i < kNumSpecies; ++i) {
      v.push_back("kill_entity." + SpeciesName(static_cast<Species>(i)));
    }
    for (int i = 1; i < kNumItems; ++i) v.push_back("use_item." + ItemName(static_cast<Item>(i)));
    for (int i = 1; i < kNumBlocks; ++i) v.push_back("mine_block." + BlockName(static_cast<Block>(i)));
    return v;
  }();
  return names;
}

bool Counters::operator==(const Counters& o) const {
  return inventory == o.inventory && kill_entity == o.kill_entity && use_item == o.use_item &&
         mine_block == o.mine_block;
}

bool TaskSuccess(Setup task, const Counters& c) {
  switch (task) {
    case Setup::kMilkCow: return c.Inventory(Item::kMilkBucket) > 0;
    case Setup::kShearSheep: return c.Inventory(Item::kWool) > 0;
    case Setup::kHuntChicken: return c.Inventory(Item::kRawChicken) > 0;
    case Setup::kCollectLogs: return c.Inventory(Item::kLog) > 0;
    case Setup::kKillCow: return c.KillEntity(Species::kCow) > 0;
    case Setup::kKillSheep: return c.KillEntity(Species::kSheep) > 0;
    case Setup::kKillSpider: return c.KillEntity(Species::kSpider) > 0;
    case Setup::kKillZombie: return c.KillEntity(Species::kZombie) > 0;
  }
  return false;
}

}  // namespace lift::world
