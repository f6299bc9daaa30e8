#include "lift/tasks/tasks.h"

#include <gtest/gtest.h>

#include "run_config.pb.h"

namespace lift::tasks {
namespace {

TEST(Tasks, TrainingStartStatesFollowTheConfig) {
  config::RunConfig cfg;
  EXPECT_EQ(TrainingStartStates(cfg).size(), 40u);
  cfg.mutable_learner()->set_training_seeds_per_setup(2);
  cfg.mutable_world()->add_setups("kill_cow");
  cfg.mutable_world()->add_setups("milk_cow");
  auto states = TrainingStartStates(cfg);
  ASSERT_EQ(states.size(), 4u);
  EXPECT_EQ(states[0].setup, world::Setup::kKillCow);
  EXPECT_EQ(states[2].setup, world::Setup::kMilkCow);
  const auto& seeds = world::TrainingWorldSeeds(1, world::Setup::kMilkCow);
  EXPECT_EQ(TaskId(states[3]), "milk_cow/" + std::to_string(seeds[1]));
  cfg.mutable_world()->add_setups("no_such_setup");
  EXPECT_THROW(TrainingStartStates(cfg), std::invalid_argument);
}

TEST(Tasks, TaskIdsRoundTrip) {
  for (const auto& start : StartStates({}, 1, 5)) {
    auto parsed = ParseTaskId(TaskId(start));
    ASSERT_TRUE(parsed.ok()) << TaskId(start);
    EXPECT_EQ(parsed.value().setup, start.setup);
    EXPECT_EQ(parsed.value().world_seed, start.world_seed);
  }
  EXPECT_EQ(TaskId("kill_cow", 7), "kill_cow/7");
  EXPECT_EQ(TaskId(world::StartState{world::Setup::kKillCow, 7}), "kill_cow/7");
  for (const char* bad : {"", "kill_cow", "kill_cow/", "/7", "no_such_setup/7", "kill_cow/7x", "kill_cow/-1",
                          "kill_cow/4294967296", "kill_cow/99999999999"}) {
    EXPECT_FALSE(ParseTaskId(bad).ok()) << bad;
  }
}

TEST(Tasks, StartStatesAreSetupMajorAndCapped) {
  auto all = StartStates({}, 1, 100);
  ASSERT_EQ(all.size(), 40u);
  EXPECT_EQ(all[0].setup, all[4].setup);
  EXPECT_NE(all[4].setup, all[5].setup);
  EXPECT_EQ(StartStates({"shear_sheep"}, 1, 2).size(), 2u);
  EXPECT_TRUE(StartStates({}, 1, 0).empty());
  EXPECT_THROW(StartStates({"no_such_setup"}, 1, 1), std::invalid_argument);
}

}  // namespace
}  // namespace lift::tasks
