#include "lift/eval/evaluator.h"

#include <unistd.h>
#include <filesystem>

#include <gtest/gtest.h>

#include "lift/eval/report.h"
#include "lift/world/setup.h"

namespace lift::eval {
namespace {

EvalOptions SmallOptions(int episodes) {
  EvalOptions o;
  o.episodes = episodes;
  o.parallel_envs = 4;
  o.progress = false;
  return o;
}

TEST(EvaluatorTest, ScriptedDemonstratorsSucceedOnEveryTask) {
  auto tasks = DefaultTasks();
  ASSERT_EQ(tasks.size(), 8u);
  auto r = Evaluate(ScriptedDemoFactory(), tasks, SmallOptions(3));
  ASSERT_EQ(r.tasks.size(), 8u);
  ASSERT_EQ(r.episodes.size(), 24u);
  for (const auto& t : r.tasks) {
    EXPECT_EQ(t.episodes, 3);
    EXPECT_GE(t.successes, 2) << t.task;  // demonstrators: success ~1
  }
  EXPECT_GE(r.mean(), 0.9);
  for (const auto& e : r.episodes) {
    if (e.success) {
      EXPECT_LT(e.steps, 200);  // the episode ends at success
    }
  }
}

TEST(EvaluatorTest, NoopNeverSucceeds) {
  auto r = Evaluate(NoopFactory(), DefaultTasks(), SmallOptions(3));
  for (const auto& t : r.tasks) EXPECT_EQ(t.successes, 0) << t.task;
  EXPECT_EQ(r.mean(), 0.0);
  // Noop runs to the time limit unless a hostile mob kills the agent.
  for (const auto& e : r.episodes) {
    if (!e.terminal) {
      EXPECT_EQ(e.steps, 200);
    }
  }
}

TEST(EvaluatorTest, SeedsAreEvaluationSeedsAndRunsAreDeterministic) {
  auto o = SmallOptions(4);
  for (uint32_t s : EvaluationSeeds(o)) EXPECT_FALSE(lift::world::IsTrainingWorldSeed(s));
  auto tasks = DefaultTasks({"milk_cow", "kill_zombie"});
  auto a = Evaluate(ScriptedDemoFactory(), tasks, o);
  o.parallel_envs = 3;  // a different batching gives the same episodes
  auto b = Evaluate(ScriptedDemoFactory(), tasks, o);
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  for (size_t i = 0; i < a.episodes.size(); ++i) {
    EXPECT_EQ(a.episodes[i].world_seed, b.episodes[i].world_seed);
    EXPECT_EQ(a.episodes[i].success, b.episodes[i].success);
    EXPECT_EQ(a.episodes[i].steps, b.episodes[i].steps);
  }
}

TEST(EvaluatorTest, TwoThreadsEvaluateEveryEpisodeOnce) {
  auto o = SmallOptions(3);
  o.threads = 2;
  o.parallel_envs = 2;
  auto r = Evaluate(ScriptedDemoFactory(), DefaultTasks({"hunt_chicken", "collect_logs"}), o);
  ASSERT_EQ(r.episodes.size(), 6u);
  for (size_t i = 0; i < r.episodes.size(); ++i) {
    EXPECT_EQ(r.episodes[i].task, static_cast<int>(i / 3));
    EXPECT_EQ(r.episodes[i].episode, static_cast<int>(i % 3));
  }
}

TEST(EvaluatorTest, RecordsGifs) {
  const auto dir = std::filesystem::temp_directory_path() / ("lift_eval_gif_" + std::to_string(::getpid()));
  auto o = SmallOptions(2);
  o.record = 1;
  o.gif_dir = dir.string();
  o.gif_prefix = "demo_";
  o.max_steps = 30;
  auto r = Evaluate(ScriptedDemoFactory(), DefaultTasks({"shear_sheep"}), o);
  ASSERT_EQ(r.episodes.size(), 2u);
  ASSERT_FALSE(r.episodes[0].gif.empty());
  EXPECT_TRUE(r.episodes[1].gif.empty());
  EXPECT_TRUE(std::filesystem::exists(r.episodes[0].gif));
  EXPECT_GT(std::filesystem::file_size(r.episodes[0].gif), 100u);
  EXPECT_EQ(r.episodes[0].gif.find(dir.string() + "/demo_shear_sheep_0_"), 0u);
  std::filesystem::remove_all(dir);
}

TEST(EvaluatorTest, RejectsBadOptions) {
  auto o = SmallOptions(0);
  EXPECT_THROW(Evaluate(NoopFactory(), DefaultTasks(), o), std::invalid_argument);
  EXPECT_THROW(Evaluate(NoopFactory(), {}, SmallOptions(1)), std::invalid_argument);
}

}  // namespace
}  // namespace lift::eval
