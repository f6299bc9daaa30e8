#include "lift/actors/actor_core.h"

#include <chrono>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "lift/actors/testing.h"
#include "lift/common/tensor_blob.h"
#include "lift/policy/policy.h"
#include "lift/policy/testing.h"
#include "lift/tasks/tasks.h"

namespace lift::actors {
namespace {

constexpr char kRun[] = "core-test";
constexpr uint64_t kIncarnation = 42;
constexpr uint64_t kLearner = 77;

config::RunConfig SmallRun(uint32_t max_episodes) { return testing::SmallRun(kRun, max_episodes); }

// Polls `done` until it holds or `until` passes (bounded, for the threads
// that play the learner).
void WaitUntil(std::chrono::steady_clock::time_point until, const std::function<bool()>& done) {
  while (!done() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

// The transport side of one actor: in-memory ports, fed like the learner,
// proposer and reward server would.
struct Harness : testing::ActorTransport {
  explicit Harness(const config::RunConfig& c) : ActorTransport(c) {}

  static policy::PolicyNet Net() {
    policy::PolicyNet net(policy::testing::TinyConfig());
    policy::testing::PerturbAdapters(net, 0.5, 3);
    return net;
  }
  wire::Weights Weights(uint64_t version, uint64_t learner_incarnation, bool last = false) const {
    return MakeWeights(Net(), version, learner_incarnation, last);
  }
  void PushModelAndWeights(uint64_t version) {
    PushModel(Net());
    weights.Push(Weights(version, kLearner));
  }
  void PushTasks() {
    ActorTransport::PushTasks([](const std::string& id) { return id.size(); });
  }
  ActorPorts Ports() {
    return ActorPorts{models,
                      weights,
                      tasks,
                      embeddings,
                      scenes,
                      trajectories,
                      [] { return true; },
                      [this](const std::string& s) { states.push_back(s); },
                      [this] { ++flushes; },
                      counters};
  }
  ActorStats Run() {
    ActorCore core(cfg, 0, kIncarnation, Ports(), stop);
    return core.Run();
  }
  // Episodes written whole at this policy version (their last segment).
  size_t EpisodesAt(uint64_t version) const {
    size_t n = 0;
    for (const auto& s : trajectories.items()) n += s.policy_version == version && s.last_segment;
    return n;
  }

  std::vector<std::string> states;
  int flushes = 0;
};

TEST(ActorCore, WritesEveryEpisodeAsNumberedSegmentsOfOneVersion) {
  Harness h(SmallRun(3));
  h.PushModelAndWeights(3);
  h.PushTasks();
  const ActorStats stats = h.Run();
  EXPECT_EQ(stats.episodes, 3);
  const auto segments = h.trajectories.items();
  ASSERT_FALSE(segments.empty());
  EXPECT_EQ(stats.segments_written, static_cast<int64_t>(segments.size()));
  std::map<uint32_t, uint64_t> next_seq;                         // per env
  std::map<std::pair<uint32_t, uint64_t>, uint32_t> next_index;  // per (env, episode)
  int64_t steps = 0;
  int last_segments = 0;
  for (const auto& s : segments) {
    EXPECT_EQ(s.actor_id, 0u);
    EXPECT_EQ(s.run_id, kRun);
    EXPECT_EQ(s.incarnation, kIncarnation);
    EXPECT_EQ(s.policy_version, 3u);
    EXPECT_EQ(s.seq, next_seq[s.env_id]++) << "env " << s.env_id;
    const std::pair<uint32_t, uint64_t> episode{s.env_id, s.episode_id};
    EXPECT_EQ(s.segment_index, next_index[episode]++);
    EXPECT_EQ(s.frames.size(), (s.num_steps + s.context_frames) * 16u * 16u * 3u);
    EXPECT_FALSE(s.success_counters.empty());
    steps += s.num_steps;
    if (s.last_segment) {
      ++last_segments;
      EXPECT_NE(s.done.back(), 0);
    }
  }
  EXPECT_EQ(last_segments, 3);
  EXPECT_EQ(steps, stats.env_steps);
  EXPECT_EQ(h.scenes.items().size(), 2u + 3u);  // every start state at startup, then every episode
  EXPECT_EQ(h.flushes, 1);
  EXPECT_EQ(h.states.back(), "running");
}

TEST(ActorCore, DropsSamplesOfAnotherRunAndUndecodableWeights) {
  Harness h(SmallRun(2));
  wire::Weights other;
  other.run_id = "another-run";
  other.version = 9;
  h.weights.Push(other);
  wire::Weights garbage;
  garbage.run_id = kRun;
  garbage.version = 8;
  garbage.learner_incarnation = kLearner;
  garbage.blob = {1, 2, 3};
  h.weights.Push(garbage);
  h.PushModelAndWeights(3);
  wire::Task stray;
  stray.task_id = "milk_cow/1";
  stray.run_id = "another-run";
  h.tasks.Push(stray);
  h.PushTasks();
  const ActorStats stats = h.Run();
  EXPECT_EQ(stats.episodes, 2);
  EXPECT_EQ(h.counters.Get("dropped.wrong_run"), 2u);
  EXPECT_EQ(h.counters.Get("dropped.bad_weights"), 1u);
  for (const auto& s : h.trajectories.items()) EXPECT_EQ(s.policy_version, 3u);
}

TEST(ActorCore, AFailedTrajectoryWriteIsCountedAndTheActorGoesOn) {
  Harness h(SmallRun(2));
  h.PushModelAndWeights(1);
  h.PushTasks();
  h.trajectories.FailNext(2, Status::Timeout("reader queue full"));
  const ActorStats stats = h.Run();
  EXPECT_EQ(stats.episodes, 2);
  EXPECT_EQ(stats.segments_dropped, 2);
  EXPECT_EQ(h.counters.Get("dropped.write_timeout"), 2u);
  EXPECT_EQ(stats.segments_written, static_cast<int64_t>(h.trajectories.items().size()));
  EXPECT_GT(stats.segments_written, 0);
}

TEST(ActorCore, SameSamplesAndIncarnationGiveTheSameTrajectories) {
  std::vector<wire::Trajectory> runs[2];
  for (auto& out : runs) {
    Harness h(SmallRun(3));
    h.PushModelAndWeights(2);
    h.PushTasks();
    h.Run();
    out = h.trajectories.items();
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (size_t i = 0; i < runs[0].size(); ++i) {
    EXPECT_EQ(runs[0][i].actions, runs[1][i].actions) << i;
    EXPECT_EQ(runs[0][i].log_probs, runs[1][i].log_probs) << i;
    EXPECT_EQ(runs[0][i].frames, runs[1][i].frames) << i;
    EXPECT_EQ(runs[0][i].bootstrap_value, runs[1][i].bootstrap_value) << i;
  }
}

TEST(ActorCore, ANewLearnerIncarnationIsFollowedAtOnceWhateverItsVersion) {
  Harness h(SmallRun(0));  // no episode limit: the "learner" below stops it
  h.PushModelAndWeights(5);
  h.PushTasks();
  auto written_at = [&](uint64_t version) {
    for (const auto& s : h.trajectories.items()) {
      if (s.policy_version == version) return true;
    }
    return false;
  };
  std::thread learner([&] {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    auto wait = [&](const std::function<bool()>& done) { WaitUntil(until, done); };
    wait([&] { return h.trajectories.items().size() >= 2; });
    h.weights.Push(h.Weights(1, kLearner + 1));  // restarted from scratch: version 1
    wait([&] { return written_at(1); });
    h.stop.Request();
  });
  h.Run();
  learner.join();
  const auto segments = h.trajectories.items();
  size_t first_new = segments.size();
  for (size_t i = 0; i < segments.size(); ++i) {
    if (segments[i].policy_version == 1 && first_new == segments.size()) first_new = i;
    EXPECT_EQ(segments[i].policy_version, i < first_new ? 5u : 1u) << "segment " << i;
  }
  EXPECT_GT(first_new, 0u);
  EXPECT_LT(first_new, segments.size());
}

TEST(ActorCore, SyncActsNoRoundAtTheLearnersLastVersion) {
  config::RunConfig c = SmallRun(0);
  c.mutable_learner()->set_mode(config::SYNC);
  c.mutable_actor()->set_sync_wait_s(0.3);  // would re-run a round quickly
  Harness h(c);
  h.PushModelAndWeights(2);
  h.PushTasks();
  auto count_at = [&](uint64_t version) { return h.EpisodesAt(version); };
  uint64_t timeouts_before_last = 0, timeouts_at_last = 0;
  std::thread learner([&] {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    auto wait = [&](const std::function<bool()>& done) { WaitUntil(until, done); };
    wait([&] { return count_at(2) >= 2; });  // the round at v2: both start states
    timeouts_before_last = h.counters.Get("sync_wait_timeouts");
    h.weights.Push(h.Weights(3, kLearner, /*last=*/true));
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // 5 x sync_wait_s
    timeouts_at_last = h.counters.Get("sync_wait_timeouts");
    h.weights.Push(h.Weights(4, kLearner));  // a learner resumed for more
    wait([&] { return count_at(4) >= 2; });
    h.stop.Request();
  });
  h.Run();
  learner.join();
  EXPECT_EQ(count_at(3), 0u);
  EXPECT_EQ(timeouts_at_last, timeouts_before_last);  // no re-run of the round at v2 either
  EXPECT_GE(count_at(4), 2u);
  bool said_done = false;
  for (const auto& st : h.states) said_done |= st.rfind("done: v3", 0) == 0;
  EXPECT_TRUE(said_done);
}

TEST(ActorCore, SyncRoundsAheadActsOneRoundBeyondItsVersionAndNoMoreThanTheLearnerTakes) {
  config::RunConfig c = SmallRun(0);
  c.mutable_learner()->set_mode(config::SYNC);
  c.mutable_learner()->set_sync_rounds_ahead(1);
  c.mutable_actor()->set_sync_wait_s(60);  // no re-run of a round in this test
  Harness h(c);
  h.PushModelAndWeights(2);
  h.PushTasks();
  auto count_at = [&](uint64_t version) { return h.EpisodesAt(version); };
  size_t at2_settled = 0, at3_settled = 0;
  std::thread learner([&] {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    auto wait = [&](const std::function<bool()>& done) { WaitUntil(until, done); };
    wait([&] { return count_at(2) >= 4; });  // the round at v2 and the one ahead
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    at2_settled = count_at(2);
    h.weights.Push(h.Weights(3, kLearner));
    wait([&] { return count_at(3) >= 2; });
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    at3_settled = count_at(3);
    h.stop.Request();
  });
  h.Run();
  learner.join();
  EXPECT_EQ(at2_settled, 4u);  // 2 start states x (1 + 1 round ahead), then it waits
  // One version later the learner took one episode per task: one more
  // each, not another two rounds.
  EXPECT_EQ(at3_settled, 2u);
  EXPECT_EQ(h.counters.Get("sync_wait_timeouts"), 0u);
  bool waited = false;
  for (const auto& st : h.states) waited |= st == "waiting for weights after v2";
  EXPECT_TRUE(waited);
}

TEST(ActorCore, AStopWhileWaitingForTheModelEndsCleanly) {
  Harness h(SmallRun(0));
  h.stop.Request();
  const ActorStats stats = h.Run();
  EXPECT_EQ(stats.env_steps, 0);
  EXPECT_EQ(h.flushes, 0);  // nothing ran, nothing to flush
  ASSERT_FALSE(h.states.empty());
  EXPECT_EQ(h.states.back(), "waiting for Model");
  EXPECT_EQ(h.scenes.items().size(), 2u);  // the scenes go out first: the proposer needs them
}

TEST(ActorCore, NoModelWithinTheStartupDeadlineThrows) {
  config::RunConfig c = SmallRun(0);
  c.mutable_dds()->set_startup_deadline_s(0.2);
  Harness h(c);
  EXPECT_THROW(h.Run(), std::runtime_error);
}

TEST(ActorCore, RejectsAnIdOutsideTheRun) {
  Harness h(SmallRun(0));
  EXPECT_THROW({ ActorCore core(h.cfg, 1, kIncarnation, h.Ports(), h.stop); }, std::invalid_argument);
}

}  // namespace
}  // namespace lift::actors
