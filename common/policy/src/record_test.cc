#include "lift/policy/record.h"

#include <vector>

#include <gtest/gtest.h>

#include "lift/policy/testing.h"
#include "lift/world/setup.h"
#include "lift/world/world.h"

namespace lift::policy {
namespace {

namespace w = lift::world;

std::vector<RecordJob> Jobs(int n) {
  std::vector<RecordJob> jobs;
  for (int i = 0; i < n; ++i) {
    const w::Setup s = w::AllSetups()[size_t(i) % w::AllSetups().size()];
    jobs.push_back({s, w::TrainingWorldSeeds(1, s)[size_t(i) % 5], 500 + uint64_t(i)});
  }
  return jobs;
}

TEST(RecordRollouts, EveryEpisodeRunsToItsEndWithEveryFrame) {
  PolicyNet net(testing::TinyConfig());
  net->eval();
  const auto world = testing::TinyWorld(30);
  const auto jobs = Jobs(7);  // more jobs than envs: slots are reused
  const auto out = RecordRollouts(net, jobs, world, /*num_envs=*/3, /*seed=*/11);
  ASSERT_EQ(out.size(), jobs.size());
  for (size_t i = 0; i < out.size(); ++i) {
    const auto& r = out[i];
    EXPECT_EQ(r.job.setup, jobs[i].setup);
    EXPECT_EQ(r.job.episode_seed, jobs[i].episode_seed);
    ASSERT_GE(r.num_frames, 2);
    EXPECT_LE(r.num_frames, world.max_steps + 1);
    EXPECT_EQ(r.frames.size(), size_t(r.num_frames) * 16 * 16 * 3);
    // frames[0] is the reset observation of the job's world.
    w::World fresh(world);
    fresh.Reset(jobs[i].setup, jobs[i].world_seed, jobs[i].episode_seed);
    const auto first = fresh.RenderFrame();
    EXPECT_TRUE(std::equal(first.begin(), first.end(), r.frames.begin())) << i;
    for (const auto& e : r.events) {
      EXPECT_GE(e.step, 1);
      EXPECT_LT(e.step, r.num_frames);
    }
    EXPECT_EQ(r.success, r.first_success_step >= 0);
  }
  // Deterministic for the same seed; another seed samples other actions.
  const auto again = RecordRollouts(net, jobs, world, 3, 11);
  const auto other = RecordRollouts(net, jobs, world, 3, 12);
  bool any_different = false;
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(again[i].frames, out[i].frames) << i;
    EXPECT_EQ(again[i].events, out[i].events) << i;
    any_different = any_different || other[i].frames != out[i].frames;
  }
  EXPECT_TRUE(any_different);
}

TEST(RecordRollouts, RefusesAWorldOfAnotherFrameSize) {
  PolicyNet net(testing::TinyConfig());
  auto world = testing::TinyWorld(10);
  world.height = world.width = 32;
  EXPECT_THROW(RecordRollouts(net, Jobs(1), world, 1, 1), std::invalid_argument);
}

}  // namespace
}  // namespace lift::policy
