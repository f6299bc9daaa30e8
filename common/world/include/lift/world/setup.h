// The paper's 8 environment setups (LiFT appendix, target-task table), their
// human instructions and the training world seeds (seed table).
//
// Names are spelled exactly so everywhere (CLI, configs, task ids):
//   milk_cow shear_sheep hunt_chicken collect_logs kill_cow kill_sheep
//   kill_spider kill_zombie
// Task i is evaluated in setup i: a "task" and a "setup" share the enum.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lift::world {

enum class Setup {
  kMilkCow,
  kShearSheep,
  kHuntChicken,
  kCollectLogs,
  kKillCow,
  kKillSheep,
  kKillSpider,
  kKillZombie,
};
inline constexpr int kNumSetups = 8;

// All 8 names in enum order.
const std::vector<std::string>& SetupNames();
// All 8 setups in enum order.
const std::vector<Setup>& AllSetups();
std::string SetupName(Setup setup);
// Throws std::invalid_argument("unknown setup 'x'; valid: milk_cow, ...").
Setup ParseSetup(const std::string& name);
// The paper's human-written target-task description, e.g. "get milk from a cow".
std::string HumanInstruction(Setup setup);

// Biome and time of day of a setup (paper: 7 sunflower plains + 1 forest
// (collect_logs); 6 day + 2 night (kill_spider, kill_zombie)).
enum class Biome { kPlains, kSunflowerPlains, kForest };
std::string BiomeName(Biome biome);  // "plains", "sunflower_plains", "forest"
Biome SetupBiome(Setup setup);
bool SetupIsNight(Setup setup);

// The paper's seed table: 5 world seeds for training seed 1..3 (the same 5
// for every setup). Throws std::invalid_argument on a training seed outside
// 1..3.
const std::vector<uint32_t>& TrainingWorldSeeds(int training_seed, Setup setup);
// True when the seed appears anywhere in the seed table.
bool IsTrainingWorldSeed(uint32_t world_seed);

// One training start state: a setup and a world seed.
struct StartState {
  Setup setup;
  uint32_t world_seed;
};
// 8 setups x 5 seeds = 40 start states, setup-major. Throws like
// TrainingWorldSeeds.
std::vector<StartState> TrainingStartStates(int training_seed);

// `count` deterministic pseudo-random world seeds derived from rng_seed, none
// of them in the training seed table (the paper evaluates on other seeds).
std::vector<uint32_t> EvaluationWorldSeeds(int count, uint64_t rng_seed);

}  // namespace lift::world
