#include "lift/world/setup.h"

#include <algorithm>
#include <stdexcept>

namespace lift::world {
namespace {

std::string JoinNames() {
  std::string out;
  for (const auto& n : SetupNames()) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

const std::vector<std::vector<uint32_t>>& SeedTable() {
  // Paper appendix, table "world seeds": one row per training seed.
  static const std::vector<std::vector<uint32_t>> table = {
      {171529, 167223, 177048, 159010, 148055},
      {189255, 172172, 195815, 144565, 131018},
      {168267, 143566, 142612, 145890, 121242},
  };
  return table;
}

}  // namespace

const std::vector<std::string>& SetupNames() {
  static const std::vector<std::string> names = {"milk_cow", "shear_sheep", "hunt_chicken", "collect_logs",
                                                 "kill_cow", "kill_sheep",  "kill_spider",  "kill_zombie"};
  return names;
}

const std::vector<Setup>& AllSetups() {
  static const std::vector<Setup> all = {Setup::kMilkCow, Setup::kShearSheep, Setup::kHuntChicken, Setup::kCollectLogs,
                                         Setup::kKillCow, Setup::kKillSheep,  Setup::kKillSpider,  Setup::kKillZombie};
  return all;
}

std::string SetupName(Setup setup) {
  const int i = static_cast<int>(setup);
  if (i < 0 || i >= kNumSetups) throw std::invalid_argument("bad Setup value " + std::to_string(i));
  return SetupNames()[i];
}

Setup ParseSetup(const std::string& name) {
  const auto& names = SetupNames();
  auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) {
    throw std::invalid_argument("unknown setup '" + name + "'; valid: " + JoinNames());
  }
  return static_cast<Setup>(it - names.begin());
}

std::string HumanInstruction(Setup setup) {
  switch (setup) {
    case Setup::kMilkCow: return "get milk from a cow";
    case Setup::kShearSheep: return "shear a sheep and get some wool";
    case Setup::kHuntChicken: return "hunt a chicken and get its meat";
    case Setup::kCollectLogs: return "collect logs";
    case Setup::kKillCow: return "kill a cow";
    case Setup::kKillSheep: return "kill a sheep";
    case Setup::kKillSpider: return "kill a spider";
    case Setup::kKillZombie: return "kill a zombie";
  }
  throw std::invalid_argument("bad Setup value");
}

std::string BiomeName(Biome biome) {
  switch (biome) {
    case Biome::kPlains: return "plains";
    case Biome::kSunflowerPlains: return "sunflower_plains";
    case Biome::kForest: return "forest";
  }
  return "unknown";
}

Biome SetupBiome(Setup setup) { return setup == Setup::kCollectLogs ? Biome::kForest : Biome::kSunflowerPlains; }

bool SetupIsNight(Setup setup) { return setup == Setup::kKillSpider || setup == Setup::kKillZombie; }

const std::vector<uint32_t>& TrainingWorldSeeds(int training_seed, Setup setup) {
  (void)SetupName(setup);  // validates the enum value
  if (training_seed < 1 || training_seed > 3) {
    throw std::invalid_argument("training seed must be 1, 2 or 3, got " + std::to_string(training_seed));
  }
  return SeedTable()[training_seed - 1];
}

bool IsTrainingWorldSeed(uint32_t world_seed) {
  for (const auto& row : SeedTable()) {
    if (std::find(row.begin(), row.end(), world_seed) != row.end()) return true;
  }
  return false;
}

std::vector<StartState> TrainingStartStates(int training_seed) {
  std::vector<StartState> out;
  for (Setup s : AllSetups()) {
    for (uint32_t seed : TrainingWorldSeeds(training_seed, s)) out.push_back({s, seed});
  }
  return out;
}

std::vector<uint32_t> EvaluationWorldSeeds(int count, uint64_t rng_seed) {
  if (count < 0) throw std::invalid_argument("negative seed count");
  std::vector<uint32_t> out;
  uint64_t x = rng_seed ^ 0x5eed5eed5eedULL;
  while (static_cast<int>(out.size()) < count) {
    // splitmix64
    x += 0x9e3779b97f4a7c15ULL;
    uint64_t z = x;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    const uint32_t seed = static_cast<uint32_t>(z % 1000000u);
    if (IsTrainingWorldSeed(seed)) continue;
    if (std::find(out.begin(), out.end(), seed) != out.end()) continue;
    out.push_back(seed);
  }
  return out;
}

}  // namespace lift::world
