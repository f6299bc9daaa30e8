#include "lift/proposer/training_scenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "lift/proposer/builtin.h"
#include "lift/proposer/parser.h"
#include "lift/tasks/tasks.h"
#include "lift/world/items.h"
#include "lift/world/setup.h"

namespace lift::proposer {
namespace {

bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(TrainingScenesTest, FortyDeterministicStartStates) {
  ProposerSettings s;
  const auto a = TrainingScenes(s);
  ASSERT_EQ(a.size(), 40u);
  std::set<std::string> keys;
  for (const auto& x : a) {
    keys.insert(x.start_state);
    EXPECT_EQ(x.start_state, tasks::TaskId(x.setup, x.world_seed));
  }
  EXPECT_EQ(keys.size(), 40u);
  const auto b = TrainingScenes(s);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].scene, b[i].scene) << a[i].start_state;
  s.setups = {"kill_zombie"};
  s.training_seed = 2;
  const auto z = TrainingScenes(s);
  ASSERT_EQ(z.size(), 5u);
  EXPECT_EQ(z[0].world_seed, lift::world::TrainingWorldSeeds(2, lift::world::Setup::kKillZombie)[0]);
  s.setups = {"fly_to_the_moon"};
  EXPECT_THROW(TrainingScenes(s), std::invalid_argument);
}

TEST(TrainingScenesTest, BuiltinGivesAValidDeterministicTaskForEverySetupAndSeed) {
  for (int training_seed = 1; training_seed <= 3; ++training_seed) {
    ProposerSettings s;
    s.training_seed = training_seed;
    BuiltinOptions o;
    o.seed = 5;
    BuiltinProposer builtin(o);
    for (const auto& x : TrainingScenes(s)) {
      const std::string reply = builtin.Reply(x.scene, x.start_state, 0);
      EXPECT_EQ(reply, BuiltinProposer(o).Reply(x.scene, x.start_state, 0));
      Result<ParsedReply> r = ParseReply(reply);
      ASSERT_TRUE(r.ok()) << x.start_state << " [" << SceneSpec(x.scene) << "]: " << reply;
      EXPECT_NE(r->target, "") << x.start_state;
    }
  }
}

TEST(TrainingScenesTest, AffordanceTableCoversTheWholeWorld) {
  for (int b = 1; b < lift::world::kNumBlocks; ++b) {  // all but air
    const std::string name = lift::world::BlockDisplayName(static_cast<lift::world::Block>(b));
    EXPECT_TRUE(Contains(BuiltinObjects(), name)) << "block '" << name << "' has no affordance";
  }
  for (int i = 1; i < lift::world::kNumItems; ++i) {  // all but none
    const std::string name = lift::world::ItemDisplayName(static_cast<lift::world::Item>(i));
    EXPECT_TRUE(Contains(BuiltinItems(), name)) << "item '" << name << "' has no affordance";
  }
  for (int e = 0; e < lift::world::kNumSpecies; ++e) {
    const std::string name = lift::world::SpeciesName(static_cast<lift::world::Species>(e));
    EXPECT_TRUE(Contains(BuiltinEntities(), name)) << "entity '" << name << "' has no affordance";
  }
}

}  // namespace
}  // namespace lift::proposer
