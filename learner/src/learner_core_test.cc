// LearnerCore on in-memory ports: what lift-learner does between its DDS
// readers and writers (learner_core.h's contract), without DDS.
#include "lift/learner/learner_core.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lift.h"
#include "lift/common/tensor_blob.h"
#include "lift/policy/testing.h"
#include "lift/tasks/tasks.h"
#include "lift/world/action.h"
#include "lift/world/world.h"

namespace lift::learner {
namespace {

using namespace std::chrono_literals;

constexpr uint64_t kIncarnation = 0xfeed;
constexpr uint32_t kSteps = 6;

// Waits (bounded) until pred holds; false at the deadline.
bool WaitUntil(const std::function<bool()>& pred, std::chrono::milliseconds deadline = 20s) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

class LearnerCoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (std::filesystem::temp_directory_path() / ("lift_learner_core_test_" + std::to_string(getpid()) + "_" +
                                                      ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    std::filesystem::remove_all(dir_);
    cfg_.set_run_id("r");
    cfg_.set_run_dir(dir_);
    cfg_.set_torch_threads(1);
    cfg_.mutable_world()->set_height(16);
    cfg_.mutable_world()->set_width(16);
    cfg_.mutable_world()->add_setups("milk_cow");
    cfg_.mutable_world()->add_setups("shear_sheep");
    auto* l = cfg_.mutable_learner();
    l->set_iterations(2);
    l->set_training_seeds_per_setup(1);
    l->set_random_prior(true);
    *l->mutable_policy() = policy::testing::TinyConfig();
    l->mutable_ppo()->set_max_epochs(1);
    l->mutable_ppo()->set_minibatch(kSteps);
    l->mutable_ppo()->set_segment(kSteps);
    l->set_checkpoint_every(1);
    l->set_weights_match_wait_s(0.01);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::vector<std::string> Tasks() const { return tasks::TrainingTaskIds(cfg_); }

  // One whole episode of a task (one segment) made by `version`, with its
  // reward; episode ids are unique per call.
  void PushEpisode(const std::string& task, uint64_t version, bool reward_first = false) {
    Segment s;
    s.key = {1, 0, 7, next_seq_++};
    s.task_id = task;
    s.episode_id = s.key.seq;
    s.last_segment = true;
    s.num_steps = kSteps;
    s.height = s.width = 16;
    s.observations.assign(kSteps * 16 * 16 * 3, 40);
    for (uint32_t t = 0; t < kSteps; ++t) {
      s.actions.push_back(static_cast<uint16_t>(t % world::NumActions()));
      s.log_probs.push_back(-1.0f);
      s.values.push_back(0.0f);
      s.done.push_back(t + 1 == kSteps ? lift_msgs_kStepTruncated : lift_msgs_kStepContinues);
    }
    s.policy_version = version;
    s.success_counters = world::Counters{}.Flatten();
    SegmentReward r;
    r.key = s.key;
    r.episode_id = s.episode_id;
    r.scores.assign(kSteps, 0.5f);
    if (reward_first) rewards_.Push(r);
    segments_.Push(std::move(s));
    if (!reward_first) rewards_.Push(std::move(r));
  }
  void PushEmbedding(const std::string& task, int dims = 8) {
    wire::TaskEmbedding e;
    e.task_id = task;
    e.run_id = "r";
    e.embedding.assign(static_cast<size_t>(dims), 0.25f);
    embeddings_.Push(std::move(e));
  }
  LearnerPorts Ports() {
    return LearnerPorts{segments_, rewards_, embeddings_, models_, weights_, counters_, {}, {}, {}};
  }
  // The versions written to the Weights sink, in order.
  std::vector<uint64_t> Versions() const {
    std::vector<uint64_t> v;
    for (const wire::Weights& w : weights_.items()) v.push_back(w.version);
    return v;
  }
  bool Published(uint64_t version) const {
    for (uint64_t v : Versions()) {
      if (v == version) return true;
    }
    return false;
  }
  // Runs `core` on a thread; the result once it returned.
  struct Running {
    std::thread thread;
    std::optional<LearnerResult> result;
    std::exception_ptr error;
  };
  void Start(LearnerCore& core, Running* r) {
    r->thread = std::thread([&core, r, this] {
      try {
        r->result = core.Run(stop_);
      } catch (...) {
        r->error = std::current_exception();
      }
    });
  }
  void Finish(Running* r, std::chrono::milliseconds deadline = 60s) {
    // Bounded: a core that does not end is stopped, and the test fails.
    if (!WaitUntil([&] { return r->result.has_value() || r->error != nullptr; }, deadline)) {
      ADD_FAILURE() << "the core did not end within the deadline; stopping it";
      stop_.Request();
    }
    r->thread.join();
    if (r->error) std::rethrow_exception(r->error);
  }
  std::string dir_;
  config::RunConfig cfg_;
  Counters counters_;
  MemorySource<Segment> segments_;
  MemorySource<SegmentReward> rewards_;
  MemorySource<wire::TaskEmbedding> embeddings_;
  MemorySink<wire::Model> models_;
  MemorySink<wire::Weights> weights_;
  StopToken stop_;
  uint64_t next_seq_ = 0;
};

TEST_F(LearnerCoreTest, TrainsOneEpisodePerTaskAndPublishesEveryVersionTheLastMarked) {
  LearnerCore core(cfg_, {}, kIncarnation, Ports());
  Running run;
  Start(core, &run);
  for (const std::string& task : Tasks()) PushEmbedding(task);
  for (uint64_t v = 0; v < 2; ++v) {
    ASSERT_TRUE(WaitUntil([&] { return Published(v); })) << "weights v" << v;
    for (const std::string& task : Tasks()) PushEpisode(task, v, /*reward_first=*/v == 1);
  }
  Finish(&run);
  ASSERT_TRUE(run.result);
  EXPECT_EQ(run.result->iterations, 2u);
  EXPECT_EQ(run.result->policy_version, 2u);
  EXPECT_EQ(models_.items().size(), 1u);
  EXPECT_EQ(Versions(), (std::vector<uint64_t>{0, 1, 2}));
  for (const wire::Weights& w : weights_.items()) {
    EXPECT_EQ(w.learner_incarnation, kIncarnation);
    std::map<std::string, std::string> meta;
    ASSERT_TRUE(DecodeTensors(w.blob.data(), w.blob.size(), &meta).ok());
    EXPECT_EQ(meta.count(wire::kLastWeightsKey), w.version == 2 ? 1u : 0u) << "v" << w.version;
  }
  // Every segment used, none dropped; a checkpoint per iteration; a metrics row each.
  EXPECT_EQ(counters_.Get(kReceived), 4u);
  EXPECT_EQ(counters_.Get(kUsed), 4u);
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/checkpoints/iter_000002"));
  std::ifstream csv(dir_ + "/metrics/learner.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 3);  // header + 2 iterations
}

TEST_F(LearnerCoreTest, BadEmbeddingsMissingEmbeddingsAndStaleEpisodesAreCountedAndTheRunGoesOn) {
  cfg_.mutable_learner()->set_iterations(1);
  const std::vector<std::string> tasks = Tasks();
  LearnerCore core(cfg_, {}, kIncarnation, Ports());
  Running run;
  Start(core, &run);
  ASSERT_TRUE(WaitUntil([&] { return Published(0); }));
  PushEmbedding(tasks[0], 5);  // the policy's instruction width is 8
  PushEpisode(tasks[0], 0);    // no usable embedding yet
  ASSERT_TRUE(WaitUntil([&] { return counters_.Get(DroppedCounter("no_embedding")) == 1; }));
  EXPECT_EQ(counters_.Get("ignored.bad_embedding"), 1u);
  for (const std::string& task : tasks) PushEmbedding(task);
  PushEpisode(tasks[0], 5);  // made by a version this learner never published
  ASSERT_TRUE(WaitUntil([&] { return counters_.Get(DroppedCounter("version_ahead")) == 1; }));
  for (const std::string& task : tasks) PushEpisode(task, 0);
  Finish(&run);
  ASSERT_TRUE(run.result);
  EXPECT_EQ(run.result->iterations, 1u);
  EXPECT_EQ(counters_.Get(kReceived), 4u);
  EXPECT_EQ(counters_.Get(kUsed), 2u);
}

TEST_F(LearnerCoreTest, TheIterationDeadlineTrainsOnTheEpisodesThatCame) {
  cfg_.mutable_learner()->set_iterations(1);
  cfg_.mutable_learner()->set_iteration_deadline_s(0.3);
  const std::vector<std::string> tasks = Tasks();
  LearnerCore core(cfg_, {}, kIncarnation, Ports());
  Running run;
  Start(core, &run);
  for (const std::string& task : tasks) PushEmbedding(task);
  PushEpisode(tasks[0], 0);  // the other task's episode never comes
  Finish(&run);
  ASSERT_TRUE(run.result);
  EXPECT_EQ(run.result->iterations, 1u);
  EXPECT_EQ(counters_.Get("iterations.partial"), 1u);
  EXPECT_EQ(counters_.Get(kUsed), 1u);
}

TEST_F(LearnerCoreTest, StopEndsAWaitingRunPromptly) {
  LearnerCore core(cfg_, {}, kIncarnation, Ports());
  Running run;
  Start(core, &run);
  ASSERT_TRUE(WaitUntil([&] { return Published(0); }));
  const auto asked = std::chrono::steady_clock::now();
  stop_.Request();
  Finish(&run, 5s);
  EXPECT_LT(std::chrono::steady_clock::now() - asked, 2s);
  ASSERT_TRUE(run.result);
  EXPECT_EQ(run.result->iterations, 0u);
}

TEST_F(LearnerCoreTest, ARestartResumesAtItsCheckpointAndPublishesFromThatVersion) {
  const std::vector<std::string> tasks = Tasks();
  cfg_.mutable_learner()->set_stop_after(1);
  {
    LearnerCore core(cfg_, {}, kIncarnation, Ports());
    Running run;
    Start(core, &run);
    for (const std::string& task : tasks) PushEmbedding(task);
    ASSERT_TRUE(WaitUntil([&] { return Published(0); }));
    for (const std::string& task : tasks) PushEpisode(task, 0);
    Finish(&run);
    ASSERT_TRUE(run.result);
    EXPECT_EQ(run.result->iterations, 1u);
  }
  cfg_.mutable_learner()->set_stop_after(0);
  MemorySink<wire::Weights> second;
  LearnerPorts ports = Ports();
  LearnerPorts resumed_ports{
      ports.segments, ports.rewards, ports.embeddings, ports.models, second, counters_, {}, {}, {}};
  LearnerCore core(cfg_, {/*resume=*/true}, kIncarnation + 1, resumed_ports);
  Running run;
  Start(core, &run);
  ASSERT_TRUE(WaitUntil([&] { return !second.items().empty(); }));
  EXPECT_EQ(second.items()[0].version, 1u);
  EXPECT_EQ(second.items()[0].learner_incarnation, kIncarnation + 1);
  // The new learner gets the embeddings again (transient-local in DDS).
  for (const std::string& task : tasks) PushEmbedding(task);
  for (const std::string& task : tasks) PushEpisode(task, 1);
  Finish(&run);
  ASSERT_TRUE(run.result);
  EXPECT_EQ(run.result->iterations, 2u);
  EXPECT_EQ(run.result->policy_version, 2u);
  EXPECT_EQ(second.items().back().version, 2u);
}

TEST_F(LearnerCoreTest, AFailedWeightsWriteIsCountedAndTheNextVersionGoesOut) {
  weights_.FailNext(1, Status::Unavailable("transport down"));  // the first Weights (v0)
  cfg_.mutable_learner()->set_iterations(1);
  const std::vector<std::string> tasks = Tasks();
  LearnerCore core(cfg_, {}, kIncarnation, Ports());
  Running run;
  Start(core, &run);
  for (const std::string& task : tasks) PushEmbedding(task);
  ASSERT_TRUE(WaitUntil([&] { return counters_.Get("weights_write_errors") == 1; }));
  for (const std::string& task : tasks) PushEpisode(task, 0);
  Finish(&run);
  ASSERT_TRUE(run.result);
  EXPECT_EQ(Versions(), (std::vector<uint64_t>{1}));
}

// A transport that fails past its own handling: the receive thread's
// exception stops the run and Run rethrows it (the exit code says so).
class ThrowingSource : public Source<Segment> {
 public:
  Result<int> Take(const std::function<void(Segment&&)>&, std::chrono::nanoseconds, int) override {
    throw std::runtime_error("the transport broke");
  }
};

TEST_F(LearnerCoreTest, AFailingReceiveThreadStopsTheRunAndRunRethrowsIt) {
  ThrowingSource broken;
  LearnerCore core(cfg_, {}, kIncarnation,
                   LearnerPorts{broken, rewards_, embeddings_, models_, weights_, counters_, {}, {}, {}});
  Running run;
  Start(core, &run);
  EXPECT_THROW(Finish(&run, 10s), std::runtime_error);
  EXPECT_FALSE(run.result.has_value());
}

}  // namespace
}  // namespace lift::learner
