// RewardCore on in-memory ports: what lift-reward does between DDS and DDS.
#include "lift/reward/reward_core.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include <gtest/gtest.h>

namespace lift::reward {
namespace {

using std::chrono::milliseconds;

constexpr int kWindow = 4;
constexpr int kSize = 16;

config::RunConfig SmallConfig() {
  config::RunConfig c;
  c.set_run_id("r");
  auto* r = c.mutable_reward();
  r->set_window(kWindow);
  auto* a = r->mutable_architecture();
  a->set_frame_height(kSize);
  a->set_frame_width(kSize);
  a->set_base_channels(4);
  a->set_frame_features(16);
  a->set_embed_dim(8);
  a->set_text_dim(8);
  a->set_text_buckets(512);
  a->set_ff_dim(16);
  a->set_attention_heads(2);
  a->set_temporal_frames(4);
  auto* s = r->mutable_server();
  s->set_max_batch_segments(4);
  s->set_max_wait_ms(5);
  s->set_queue_segments(16);
  s->set_unknown_task_deadline_s(1.0);
  s->set_write_deadline_s(0.2);
  return c;
}

wire::Task MakeTask(const std::string& id, const std::string& instruction, uint32_t revision = 1,
                    const std::string& run = "r") {
  wire::Task t;
  t.task_id = id;
  t.run_id = run;
  t.instruction = instruction;
  t.revision = revision;
  return t;
}

ReceivedSegment MakeSegment(const std::string& task_id, uint64_t seq, int steps = 6, int context = kWindow - 1,
                            int size = kSize) {
  wire::Trajectory t;
  t.actor_id = 3;
  t.env_id = static_cast<uint32_t>(seq % 2);
  t.run_id = "r";
  t.incarnation = 77;
  t.seq = seq;
  t.task_id = task_id;
  t.episode_id = 100 + seq;
  t.segment_index = static_cast<uint32_t>(seq);
  t.num_steps = static_cast<uint32_t>(steps);
  t.context_frames = static_cast<uint32_t>(context);
  t.height = static_cast<uint16_t>(size);
  t.width = static_cast<uint16_t>(size);
  std::mt19937 rng(static_cast<uint32_t>(seq));
  t.frames.resize(static_cast<size_t>(steps + context) * size * size * 3);
  for (auto& v : t.frames) v = static_cast<uint8_t>(rng() & 0xff);
  t.actions.assign(static_cast<size_t>(steps), 0);
  t.log_probs.assign(static_cast<size_t>(steps), -1.f);
  t.values.assign(static_cast<size_t>(steps), 0.f);
  t.done.assign(static_cast<size_t>(steps), 0);
  const int64_t now_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  return {t, now_ns};  // written just now (the latency figures start there)
}

// A Sink whose writes wait while it is held (a reader that does not take).
template <typename T>
class GateSink : public MemorySink<T> {
 public:
  void Hold() {
    std::lock_guard<std::mutex> lock(mutex_);
    held_ = true;
  }
  void Release() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      held_ = false;
    }
    cv_.notify_all();
  }
  Status Write(const T& item, std::chrono::nanoseconds deadline) override {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, std::chrono::seconds(10), [&] { return !held_; });
    }
    return MemorySink<T>::Write(item, deadline);
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool held_ = false;
};

// The core on its own thread with in-memory ports, stopped at the end.
struct Harness {
  explicit Harness(const config::RunConfig& cfg = SmallConfig())
      : core(cfg, /*shard=*/0,
             std::make_unique<TinyClip>(cfg.reward().architecture(), static_cast<int>(cfg.reward().window()), 5),
             RewardPorts{trajectories, tasks, rewards, embeddings, counters}) {}
  ~Harness() { Stop(); }
  void Start() {
    thread = std::thread([this] {
      try {
        core.Run(stop);
      } catch (const std::exception& e) {
        failure = e.what();
      }
    });
  }
  void Stop() {
    stop.Request();
    if (thread.joinable()) thread.join();
  }
  // Waits (at most 20 s) until pred holds.
  bool WaitFor(const std::function<bool()>& pred) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!pred()) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(milliseconds(10));
    }
    return true;
  }

  MemorySource<ReceivedSegment> trajectories;
  MemorySource<wire::Task> tasks;
  GateSink<wire::Reward> rewards;
  MemorySink<wire::TaskEmbedding> embeddings;
  Counters counters;
  StopToken stop;
  RewardCore core;
  std::thread thread;
  std::string failure;
};

TEST(RewardCore, ScoresEverySegmentOfAKnownTaskAndPublishesItsEmbeddingOnce) {
  Harness h;
  h.tasks.Push(MakeTask("milk/1", "milk a cow"));
  for (uint64_t s = 0; s < 6; ++s) h.trajectories.Push(MakeSegment("milk/1", s));
  h.Start();
  ASSERT_TRUE(h.WaitFor([&] { return h.rewards.items().size() == 6; }));
  h.Stop();
  EXPECT_EQ(h.failure, "");
  std::set<uint64_t> seqs;
  for (const wire::Reward& r : h.rewards.items()) {
    seqs.insert(r.seq);
    EXPECT_EQ(r.run_id, "r");
    EXPECT_EQ(r.actor_id, 3u);
    EXPECT_EQ(r.incarnation, 77u);
    EXPECT_EQ(r.episode_id, 100 + r.seq);
    EXPECT_EQ(r.segment_index, r.seq);
    EXPECT_EQ(r.reward_model_hash, h.core.model_hash());
    ASSERT_EQ(r.scores.size(), 6u);  // one score per step
    for (float x : r.scores) EXPECT_TRUE(std::isfinite(x));
  }
  EXPECT_EQ(seqs.size(), 6u);
  ASSERT_EQ(h.embeddings.items().size(), 1u);
  const wire::TaskEmbedding e = h.embeddings.items()[0];
  EXPECT_EQ(e.task_id, "milk/1");
  EXPECT_EQ(e.instruction, "milk a cow");
  EXPECT_EQ(static_cast<int>(e.embedding.size()), h.core.model().embed_dim());
  const ServerStats st = h.core.Stats();
  EXPECT_EQ(st.segments_scored, 6u);
  EXPECT_EQ(st.steps_scored, 36u);
  EXPECT_EQ(st.embeddings_published, 1u);
  EXPECT_GT(st.latency_p50_ms, 0);
  EXPECT_LT(st.latency_p99_ms, 20000);  // wall clock against the source timestamp
  EXPECT_EQ(h.counters.SumPrefix("dropped."), 0u);
}

TEST(RewardCore, BatchesUpToMaxBatchSegments) {
  auto cfg = SmallConfig();
  cfg.mutable_reward()->mutable_server()->set_max_wait_ms(10000);  // only full batches are due
  Harness h(cfg);
  h.tasks.Push(MakeTask("milk/1", "milk a cow"));
  h.Start();
  ASSERT_TRUE(h.WaitFor([&] { return h.embeddings.items().size() == 1; }));
  for (uint64_t s = 0; s < 8; ++s) h.trajectories.Push(MakeSegment("milk/1", s));
  ASSERT_TRUE(h.WaitFor([&] { return h.rewards.items().size() == 8; }));
  const ServerStats st = h.core.Stats();
  EXPECT_EQ(st.batches, 2u);
  EXPECT_DOUBLE_EQ(st.mean_batch_fill, 1.0);
  // A partial batch waits for max_wait: 3 more segments are not scored yet.
  for (uint64_t s = 8; s < 11; ++s) h.trajectories.Push(MakeSegment("milk/1", s));
  std::this_thread::sleep_for(milliseconds(500));
  EXPECT_EQ(h.rewards.items().size(), 8u);
  EXPECT_EQ(h.core.Stats().queue_depth, 3);
}

TEST(RewardCore, MalformedSegmentsAreDroppedAndCountedAndTheServerGoesOn) {
  Harness h;
  h.tasks.Push(MakeTask("milk/1", "milk a cow"));
  h.trajectories.Push(MakeSegment("milk/1", 0, 6, /*context=*/kWindow));  // one context frame too many
  h.trajectories.Push(MakeSegment("milk/1", 1, 6, kWindow - 1, /*size=*/kSize * 2));
  h.trajectories.Push(MakeSegment("milk/1", 2));
  h.Start();
  ASSERT_TRUE(h.WaitFor([&] { return h.rewards.items().size() == 1; }));
  EXPECT_TRUE(h.WaitFor([&] { return h.counters.SumPrefix("dropped.") == 2; }));
  EXPECT_EQ(h.counters.Get("dropped.bad_window"), 1u);
  EXPECT_EQ(h.counters.Get("dropped.bad_frame_size"), 1u);
  EXPECT_EQ(h.rewards.items()[0].seq, 2u);
}

TEST(RewardCore, SegmentsWaitForTheirTaskUntilTheDeadline) {
  Harness h;  // unknown_task_deadline_s 1
  h.trajectories.Push(MakeSegment("milk/1", 0));
  h.trajectories.Push(MakeSegment("nobody/1", 1));
  h.Start();
  std::this_thread::sleep_for(milliseconds(100));
  h.tasks.Push(MakeTask("milk/1", "milk a cow"));  // in time
  ASSERT_TRUE(h.WaitFor([&] { return h.counters.Get("dropped.unknown_task") == 1; }));
  ASSERT_TRUE(h.WaitFor([&] { return h.rewards.items().size() == 1; }));
  EXPECT_EQ(h.rewards.items()[0].seq, 0u);
  // The depth is published after the drop is counted: wait for it, bounded.
  EXPECT_TRUE(h.WaitFor([&] { return h.core.Stats().queue_depth == 0; }));
}

TEST(RewardCore, TaskReplaysChangeNothingNewRevisionsRepublishOtherRunsAreIgnored) {
  Harness h;
  h.tasks.Push(MakeTask("milk/1", "milk a cow"));
  h.tasks.Push(MakeTask("milk/1", "milk a cow"));  // a transient-local replay
  h.tasks.Push(MakeTask("shear/1", "shear a sheep", 1, "another-run"));
  h.Start();
  ASSERT_TRUE(h.WaitFor([&] { return h.embeddings.items().size() == 1; }));
  std::this_thread::sleep_for(milliseconds(300));
  EXPECT_EQ(h.embeddings.items().size(), 1u);
  h.tasks.Push(MakeTask("milk/1", "get milk from a cow", 2));
  ASSERT_TRUE(h.WaitFor([&] { return h.embeddings.items().size() == 2; }));
  EXPECT_EQ(h.embeddings.items()[1].instruction, "get milk from a cow");
  EXPECT_NE(h.embeddings.items()[1].embedding, h.embeddings.items()[0].embedding);
}

TEST(RewardCore, AFailedRewardWriteIsCountedAndTheNextSegmentIsScored) {
  Harness h;
  h.rewards.FailNext(1, Status::Unavailable("no reader took it"));
  h.tasks.Push(MakeTask("milk/1", "milk a cow"));
  h.trajectories.Push(MakeSegment("milk/1", 0));
  h.Start();
  ASSERT_TRUE(h.WaitFor([&] { return h.counters.Get("dropped.write_failed") == 1; }));
  h.trajectories.Push(MakeSegment("milk/1", 1));
  ASSERT_TRUE(h.WaitFor([&] { return h.rewards.items().size() == 1; }));
  EXPECT_EQ(h.rewards.items()[0].seq, 1u);
}

TEST(RewardCore, AFullQueueStopsTakingSoTheTransportPushesBack) {
  auto cfg = SmallConfig();
  cfg.mutable_reward()->mutable_server()->set_max_batch_segments(1);
  cfg.mutable_reward()->mutable_server()->set_queue_segments(2);
  Harness h(cfg);
  h.rewards.Hold();  // the scorer blocks on its first write
  h.tasks.Push(MakeTask("milk/1", "milk a cow"));
  h.Start();
  ASSERT_TRUE(h.WaitFor([&] { return h.embeddings.items().size() == 1; }));
  for (uint64_t s = 0; s < 6; ++s) h.trajectories.Push(MakeSegment("milk/1", s));
  // It holds at most queue_segments; the rest stays with the transport.
  ASSERT_TRUE(h.WaitFor([&] { return h.trajectories.pending() == 4; }));
  std::this_thread::sleep_for(milliseconds(400));
  EXPECT_EQ(h.trajectories.pending(), 4u);
  EXPECT_EQ(h.counters.Get("segments_received"), 2u);
  h.rewards.Release();
  ASSERT_TRUE(h.WaitFor([&] { return h.rewards.items().size() == 6; }));
  EXPECT_EQ(h.counters.SumPrefix("dropped."), 0u);
}

TEST(RewardCore, StopsPromptlyAndRefusesAModelOfAnotherWindow) {
  Harness h;
  h.Start();
  std::this_thread::sleep_for(milliseconds(100));
  const auto t0 = std::chrono::steady_clock::now();
  h.Stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  auto cfg = SmallConfig();
  MemorySource<ReceivedSegment> t;
  MemorySource<wire::Task> k;
  MemorySink<wire::Reward> r;
  MemorySink<wire::TaskEmbedding> e;
  Counters c;
  EXPECT_THROW(
      RewardCore(cfg, 0, std::make_unique<TinyClip>(cfg.reward().architecture(), 8, 1), RewardPorts{t, k, r, e, c}),
      std::invalid_argument);
}

}  // namespace
}  // namespace lift::reward
