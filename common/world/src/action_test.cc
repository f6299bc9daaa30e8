// Action space, setups, seeds and names.
#include <gtest/gtest.h>

#include <set>
#include <stdexcept>

#include "lift/world/action.h"
#include "lift/world/items.h"
#include "lift/world/setup.h"

namespace lift::world {
namespace {

TEST(Action, HeadSizesAndCount) {
  EXPECT_EQ(ActionHeadSizes(), (std::vector<int>{5, 2, 3, 3, 3}));
  EXPECT_EQ(NumActions(), 270);
  EXPECT_EQ(ActionHeadNames().size(), ActionHeadSizes().size());
}

TEST(Action, EncodeDecodeRoundTripsEveryIndex) {
  std::set<uint16_t> seen;
  for (int flat = 0; flat < NumActions(); ++flat) {
    Result<Action> a = DecodeAction(static_cast<uint16_t>(flat));
    ASSERT_TRUE(a.ok()) << flat;
    EXPECT_EQ(EncodeAction(*a), flat);
    seen.insert(EncodeAction(*a));
  }
  EXPECT_EQ(seen.size(), 270u);
  EXPECT_EQ(EncodeAction(Action{}), kNoopAction);
  // The documented mixed radix: move most significant, functional least.
  EXPECT_EQ(EncodeAction(Action{1, 0, 0, 0, 1}), 54 + 1);
}

TEST(Action, BadComponentsAndIndicesAreErrors) {
  EXPECT_THROW(EncodeAction(Action{5, 0, 0, 0, 0}), std::out_of_range);
  EXPECT_THROW(EncodeAction(Action{0, 2, 0, 0, 0}), std::out_of_range);
  EXPECT_THROW(EncodeAction(Action{0, 0, 3, 0, 0}), std::out_of_range);
  EXPECT_THROW(EncodeAction(Action{0, 0, 0, 3, 0}), std::out_of_range);
  EXPECT_THROW(EncodeAction(Action{0, 0, 0, 0, 3}), std::out_of_range);
  try {
    EncodeAction(Action{0, 0, 0, 0, 9});
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("functional"), std::string::npos) << e.what();
  }
  Result<Action> bad = DecodeAction(270);
  EXPECT_FALSE(bad.ok());
  EXPECT_TRUE(bad.status().IsInvalidArgument());
  EXPECT_FALSE(DecodeAction(65535).ok());
}

TEST(Action, ToString) {
  EXPECT_EQ(ActionToString(Action{1, 1, 2, 0, 1}), "move=forward jump=1 yaw=right pitch=none functional=attack");
}

TEST(Setups, NamesRoundTripAndInstructions) {
  ASSERT_EQ(SetupNames().size(), 8u);
  const std::vector<std::string> expected = {"milk_cow", "shear_sheep", "hunt_chicken", "collect_logs",
                                             "kill_cow", "kill_sheep",  "kill_spider",  "kill_zombie"};
  EXPECT_EQ(SetupNames(), expected);
  for (world::Setup s : AllSetups()) EXPECT_EQ(ParseSetup(SetupName(s)), s);
  EXPECT_EQ(HumanInstruction(Setup::kMilkCow), "get milk from a cow");
  EXPECT_EQ(HumanInstruction(Setup::kShearSheep), "shear a sheep and get some wool");
  EXPECT_EQ(HumanInstruction(Setup::kHuntChicken), "hunt a chicken and get its meat");
  EXPECT_EQ(HumanInstruction(Setup::kCollectLogs), "collect logs");
  EXPECT_EQ(HumanInstruction(Setup::kKillCow), "kill a cow");
  EXPECT_EQ(HumanInstruction(Setup::kKillSheep), "kill a sheep");
  EXPECT_EQ(HumanInstruction(Setup::kKillSpider), "kill a spider");
  EXPECT_EQ(HumanInstruction(Setup::kKillZombie), "kill a zombie");
}

TEST(Setups, UnknownNameListsTheValidOnes) {
  try {
    ParseSetup("milk_a_cow");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("milk_a_cow"), std::string::npos);
    for (const auto& n : SetupNames()) EXPECT_NE(msg.find(n), std::string::npos) << msg;
  }
}

TEST(Setups, BiomesAndTimeOfDayFollowThePaper) {
  int night = 0, sunflower = 0, forest = 0;
  for (world::Setup s : AllSetups()) {
    night += SetupIsNight(s);
    sunflower += SetupBiome(s) == Biome::kSunflowerPlains;
    forest += SetupBiome(s) == Biome::kForest;
  }
  EXPECT_EQ(night, 2);
  EXPECT_EQ(sunflower, 7);
  EXPECT_EQ(forest, 1);
  EXPECT_TRUE(SetupIsNight(Setup::kKillSpider));
  EXPECT_TRUE(SetupIsNight(Setup::kKillZombie));
  EXPECT_EQ(SetupBiome(Setup::kCollectLogs), Biome::kForest);
}

TEST(Setups, SeedTable) {
  EXPECT_EQ(TrainingWorldSeeds(1, Setup::kMilkCow), (std::vector<uint32_t>{171529, 167223, 177048, 159010, 148055}));
  EXPECT_EQ(TrainingWorldSeeds(2, Setup::kKillZombie), (std::vector<uint32_t>{189255, 172172, 195815, 144565, 131018}));
  EXPECT_EQ(TrainingWorldSeeds(3, Setup::kCollectLogs),
            (std::vector<uint32_t>{168267, 143566, 142612, 145890, 121242}));
  EXPECT_THROW(TrainingWorldSeeds(0, Setup::kMilkCow), std::invalid_argument);
  EXPECT_THROW(TrainingWorldSeeds(4, Setup::kMilkCow), std::invalid_argument);
  const auto states = TrainingStartStates(2);
  ASSERT_EQ(states.size(), 40u);
  EXPECT_EQ(states[0].setup, Setup::kMilkCow);
  EXPECT_EQ(states[39].setup, Setup::kKillZombie);
  EXPECT_EQ(states[39].world_seed, 131018u);
}

TEST(Setups, EvaluationSeedsAvoidTheTrainingTable) {
  const auto a = EvaluationWorldSeeds(200, 3);
  const auto b = EvaluationWorldSeeds(200, 3);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, EvaluationWorldSeeds(200, 4));
  std::set<uint32_t> unique(a.begin(), a.end());
  EXPECT_EQ(unique.size(), a.size());
  for (uint32_t s : a) EXPECT_FALSE(IsTrainingWorldSeed(s));
  EXPECT_TRUE(IsTrainingWorldSeed(142612));
}

TEST(Items, NamesParse) {
  for (int i = 0; i < kNumItems; ++i) EXPECT_EQ(ParseItem(ItemName(static_cast<Item>(i))), static_cast<Item>(i));
  for (int i = 0; i < kNumBlocks; ++i) {
    EXPECT_EQ(ParseBlock(BlockName(static_cast<Block>(i))), static_cast<Block>(i));
  }
  for (int i = 0; i < kNumSpecies; ++i) {
    EXPECT_EQ(ParseSpecies(SpeciesName(static_cast<Species>(i))), static_cast<Species>(i));
  }
  EXPECT_EQ(ItemDisplayName(Item::kDiamondSword), "diamond sword");
  EXPECT_EQ(BlockDisplayName(Block::kLog), "wood");
  EXPECT_THROW(ParseSpecies("dragon"), std::invalid_argument);
}

}  // namespace
}  // namespace lift::world
