// Multi-process tests of lift-reward: real server processes (LIFT_BIN_DIR)
// with a tiny random-init model, each test under its own run id; this
// process publishes Tasks and Trajectories and reads Rewards like the
// learner (AllShardsPattern). Every wait is bounded.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "lift/dds/endpoint.h"
#include "lift/dds/participant.h"
#include "lift/dds/seq.h"
#include "lift/reward/scoring.h"
#include "lift/reward/synthetic.h"
#include "lift/reward/video_text_model.h"
#include "lift/testing/process.h"
#include "subprocess.h"

namespace lift::reward {
namespace {

using Clock = std::chrono::steady_clock;
using dds::probe::Subprocess;
using lift::testing::BinDir;
using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr int kWindow = 8;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("lift_reward_mp_" + std::to_string(getpid()) + "_" + name))
      .string();
}

std::string RunId(const std::string& tag) { return "t" + std::to_string(getpid()) + tag; }

config::VlmArchitecture TinyArch() {
  config::VlmArchitecture a;
  a.set_base_channels(4);
  a.set_frame_features(16);
  a.set_embed_dim(16);
  a.set_text_dim(16);
  a.set_text_buckets(1024);
  a.set_ff_dim(32);
  a.set_attention_heads(2);
  a.set_temporal_frames(4);
  return a;
}

// A run config + tiny model checkpoint for one test.
struct Fixture {
  std::string run;
  std::string config_path;
  std::string model_path;
  std::string run_dir;
  std::unique_ptr<TinyClip> model;

  explicit Fixture(const std::string& tag, int shards = 1, const std::string& extra = "") {
    run = RunId(tag);
    model_path = TempPath(tag + ".vlm");
    config_path = TempPath(tag + ".textproto");
    run_dir = TempPath(tag + "_run");
    model = std::make_unique<TinyClip>(TinyArch(), kWindow, 11);
    SaveTinyClip(*model, model_path);
    std::ofstream f(config_path);
    f << "run_id: \"" << run << "\"\n"
      << "run_dir: \"" << run_dir << "\"\n"
      << "reward_shards: " << shards << "\n"
      << "dds { status_period_s: 0.2 }\n"
      << "reward {\n  window: " << kWindow << "\n  model_path: \"" << model_path << "\"\n"
      << "  architecture { base_channels: 4 frame_features: 16 embed_dim: 16 text_dim: 16 "
         "text_buckets: 1024 ff_dim: 32 attention_heads: 2 temporal_frames: 4 }\n"
      << "  server { max_wait_ms: 5 max_batch_segments: 4 queue_segments: 16 "
         "unknown_task_deadline_s: 1.5 }\n"
      << extra << "}\n";
  }
  ~Fixture() {
    std::filesystem::remove(model_path);
    std::filesystem::remove(config_path);
    std::filesystem::remove_all(run_dir);
  }

  std::unique_ptr<Subprocess> StartServer(int shard) const {
    return std::make_unique<Subprocess>(std::vector<std::string>{BinDir() + "/lift-reward", "--config", config_path,
                                                                 "--id", std::to_string(shard), "--log-level", "info"},
                                        std::map<std::string, std::string>{{"OPENBLAS_NUM_THREADS", "1"}},
                                        TempPath(run + "_server" + std::to_string(shard) + ".err"));
  }

  SyntheticSegment Segment(uint32_t actor, uint32_t env, uint64_t seq, int steps, const std::string& task) const {
    SyntheticSegment s;
    s.run_id = run;
    s.task_id = task;
    s.actor_id = actor;
    s.env_id = env;
    s.seq = seq;
    s.episode_id = seq / 3;
    s.segment_index = static_cast<uint32_t>(seq % 3);
    s.num_steps = steps;
    s.window = kWindow;
    s.pixel_seed = actor * 7919 + env * 104729 + seq;
    return s;
  }
};

using Key = std::tuple<uint32_t, uint32_t, uint64_t>;  // actor, env, seq

struct RewardSink {
  explicit RewardSink(const dds::ParticipantPtr& pp, const std::string& run) : reader(pp, dds::AllShardsPattern(run)) {}
  // Takes rewards until `n` distinct keys are known or the deadline passes.
  void WaitFor(size_t n, Clock::duration deadline) {
    const auto until = Clock::now() + deadline;
    while (scores.size() < n && Clock::now() < until) Poll(milliseconds(100));
  }
  void Poll(milliseconds timeout) {
    auto r = reader.Take(
        [&](const lift_msgs_Reward& m, const dds_sample_info_t&) {
          const Key k{m.actor_id, m.env_id, m.seq};
          if (scores.count(k)) ++duplicates;
          scores[k] = dds::SeqToVector(m.scores);
          server_of[k] = m.reward_server_id;
          hashes.insert(m.reward_model_hash);
        },
        timeout, 256);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
  }
  dds::Reader<lift_msgs_Reward> reader;
  std::map<Key, std::vector<float>> scores;
  std::map<Key, uint32_t> server_of;
  std::set<uint64_t> hashes;
  int duplicates = 0;
};

// Latest Status values of reward server `id`.
std::map<std::string, double> ReadStatus(dds::Reader<lift_msgs_Status>& reader, uint32_t id, milliseconds timeout) {
  std::map<std::string, double> values;
  const auto until = Clock::now() + timeout;
  while (values.empty() && Clock::now() < until) {
    (void)reader.Take(
        [&](const lift_msgs_Status& s, const dds_sample_info_t&) {
          if (dds::GetString(s.role) != "reward" || s.id != id) return;
          values.clear();
          for (uint32_t i = 0; i < s.values._length; ++i) {
            values[dds::GetString(s.values._buffer[i].name)] = s.values._buffer[i].value;
          }
        },
        milliseconds(100), 64);
  }
  return values;
}

TEST(RewardServer, RewardsEqualOfflineScoringAndEmbeddingsArePublished) {
  Fixture fx("eq");
  auto pp = dds::MakeParticipant({});
  dds::Writer<lift_msgs_Task> tasks(pp, dds::RunPartition(fx.run));
  dds::Writer<lift_msgs_Trajectory> traj(pp, dds::ShardPartition(fx.run, 0));
  dds::Reader<lift_msgs_TaskEmbedding> emb(pp, dds::RunPartition(fx.run));
  RewardSink sink(pp, fx.run);
  const std::string ins = "kill a zombie";
  auto task = MakeTask(fx.run, "kill_zombie/1", ins, {"milk a cow"});
  ASSERT_TRUE(tasks.Write(task.msg).ok());
  auto server = fx.StartServer(0);
  ASSERT_TRUE(traj.WaitForReaders(1, seconds(60)).ok()) << "server did not start";

  // TaskEmbedding = the model's text embedding, with the model hash.
  std::vector<float> embedding;
  uint64_t emb_hash = 0;
  const auto until = Clock::now() + seconds(30);
  while (embedding.empty() && Clock::now() < until) {
    (void)emb.Take(
        [&](const lift_msgs_TaskEmbedding& e, const dds_sample_info_t&) {
          if (dds::GetString(e.task_id) != "kill_zombie/1") return;
          embedding = dds::SeqToVector(e.embedding);
          emb_hash = e.reward_model_hash;
        },
        milliseconds(100));
  }
  {
    torch::NoGradGuard g;
    const torch::Tensor want = fx.model->EncodeText({ins})[0];
    ASSERT_EQ(embedding.size(), static_cast<size_t>(want.size(0)));
    for (size_t i = 0; i < embedding.size(); ++i) EXPECT_NEAR(embedding[i], want[i].item<float>(), 1e-5);
  }
  EXPECT_EQ(emb_hash, fx.model->content_hash());

  // Segments of three actors with different lengths, published in bursts so
  // batches mix them in varying compositions.
  std::vector<OwnedTrajectory> sent;
  const int lengths[] = {1, 5, 12, 3};
  for (uint32_t a = 0; a < 3; ++a) {
    for (uint64_t q = 0; q < 4; ++q)
      sent.push_back(MakeSyntheticTrajectory(fx.Segment(a, a + 1, q, lengths[(a + q) % 4], "kill_zombie/1")));
  }
  for (size_t i = 0; i < sent.size(); ++i) {
    ASSERT_TRUE(traj.WriteWithRetry(sent[i].msg, seconds(5)).ok());
    if (i % 5 == 4) std::this_thread::sleep_for(milliseconds(50));
  }
  sink.WaitFor(sent.size(), seconds(60));
  ASSERT_EQ(sink.scores.size(), sent.size());
  EXPECT_EQ(sink.duplicates, 0);
  EXPECT_EQ(sink.hashes, (std::set<uint64_t>{fx.model->content_hash()}));
  for (const auto& t : sent) {
    const Key k{t.msg.actor_id, t.msg.env_id, t.msg.seq};
    const SegmentView view{t.frames.data(), static_cast<int>(t.msg.num_steps), 64, 64};
    const std::vector<float> offline = ScoreSegment(*fx.model, view, ins);
    const auto& got = sink.scores.at(k);
    ASSERT_EQ(got.size(), offline.size());
    for (size_t i = 0; i < got.size(); ++i) {
      EXPECT_NEAR(got[i], offline[i], 1e-4 * std::max(1.0f, std::fabs(offline[i])))
          << "actor " << t.msg.actor_id << " seq " << t.msg.seq << " step " << i;
    }
  }

  // A new revision of the Task republishes its embedding.
  auto task2 = MakeTask(fx.run, "kill_zombie/1", "slay zombie", {}, 2);
  ASSERT_TRUE(tasks.Write(task2.msg).ok());
  std::string got_instruction;
  const auto until2 = Clock::now() + seconds(20);
  while (got_instruction != "slay zombie" && Clock::now() < until2) {
    (void)emb.Take([&](const lift_msgs_TaskEmbedding& e,
                       const dds_sample_info_t&) { got_instruction = dds::GetString(e.instruction); },
                   milliseconds(100));
  }
  EXPECT_EQ(got_instruction, "slay zombie");

  server->Kill(SIGTERM);
  EXPECT_EQ(server->Wait(seconds(10)), 0) << "lift-reward did not stop cleanly on SIGTERM";
}

TEST(RewardServer, BadInputIsDroppedAndCounted) {
  Fixture fx("bad");
  auto pp = dds::MakeParticipant({});
  dds::Writer<lift_msgs_Task> tasks(pp, dds::RunPartition(fx.run));
  dds::Writer<lift_msgs_Trajectory> traj(pp, dds::ShardPartition(fx.run, 0));
  dds::Reader<lift_msgs_Status> status(pp, dds::RunPartition(fx.run));
  RewardSink sink(pp, fx.run);
  auto task = MakeTask(fx.run, "t/1", "collect logs");
  ASSERT_TRUE(tasks.Write(task.msg).ok());
  auto server = fx.StartServer(0);
  ASSERT_TRUE(traj.WaitForReaders(1, seconds(60)).ok());

  auto bad_size = MakeSyntheticTrajectory(fx.Segment(1, 0, 0, 4, "t/1"));
  bad_size.msg.frames._length -= 3;  // inconsistent with (T+H-1)*h*w*3
  auto bad_window = MakeSyntheticTrajectory(fx.Segment(1, 0, 1, 4, "t/1"));
  bad_window.msg.context_frames = 3;  // H-1 != 7 ...
  bad_window.msg.num_steps = 8;       // ... with sizes that are consistent: 8+3 == 4+7
  bad_window.actions.resize(8);
  bad_window.log_probs.resize(8, -1.0f);
  bad_window.values.resize(8);
  bad_window.done.resize(8);
  bad_window.Bind();
  auto unknown = MakeSyntheticTrajectory(fx.Segment(1, 0, 2, 4, "no-such-task/9"));
  auto good = MakeSyntheticTrajectory(fx.Segment(1, 0, 3, 4, "t/1"));
  for (auto* t : {&bad_size, &bad_window, &unknown, &good}) {
    ASSERT_TRUE(traj.WriteWithRetry(t->msg, seconds(5)).ok());
  }
  sink.WaitFor(1, seconds(30));
  ASSERT_EQ(sink.scores.size(), 1u);
  EXPECT_EQ(sink.scores.count(Key{1, 0, 3}), 1u);

  // The unknown task expires after 1.5 s; the counters reach Status.
  std::map<std::string, double> v;
  const auto until = Clock::now() + seconds(20);
  while (Clock::now() < until) {
    v = ReadStatus(status, 0, milliseconds(1000));
    if (v["dropped.unknown_task"] >= 1 && v["dropped.bad_size"] >= 1 && v["dropped.bad_window"] >= 1) break;
  }
  EXPECT_EQ(v["dropped.bad_size"], 1);
  EXPECT_EQ(v["dropped.bad_window"], 1);
  EXPECT_EQ(v["dropped.unknown_task"], 1);
  EXPECT_EQ(v["segments_scored"], 1);
  EXPECT_EQ(v.count("dropped.non_finite"), 0u);
  sink.Poll(milliseconds(500));
  EXPECT_EQ(sink.scores.size(), 1u);
  server->Kill(SIGINT);
  EXPECT_EQ(server->Wait(seconds(10)), 0);
}

TEST(RewardServer, TwoShardsSplitTheLoadAndTheLearnerSeesAll) {
  Fixture fx("shards", 2);
  auto pp = dds::MakeParticipant({});
  dds::Writer<lift_msgs_Task> tasks(pp, dds::RunPartition(fx.run));
  dds::Writer<lift_msgs_Trajectory> shard0(pp, dds::ShardPartition(fx.run, 0));
  dds::Writer<lift_msgs_Trajectory> shard1(pp, dds::ShardPartition(fx.run, 1));
  RewardSink sink(pp, fx.run);
  auto task = MakeTask(fx.run, "t/1", "shear a sheep");
  ASSERT_TRUE(tasks.Write(task.msg).ok());
  auto s0 = fx.StartServer(0);
  auto s1 = fx.StartServer(1);
  ASSERT_TRUE(shard0.WaitForReaders(1, seconds(60)).ok());
  ASSERT_TRUE(shard1.WaitForReaders(1, seconds(60)).ok());
  // Each shard has exactly one reader: partitions keep the servers apart.
  EXPECT_EQ(shard0.MatchedReaders(), 1);
  EXPECT_EQ(shard1.MatchedReaders(), 1);
  // Actor i writes to shard i mod 2 (DESIGN.md).
  std::vector<OwnedTrajectory> sent;
  for (uint32_t actor = 0; actor < 4; ++actor) {
    for (uint64_t q = 0; q < 5; ++q) sent.push_back(MakeSyntheticTrajectory(fx.Segment(actor, 0, q, 6, "t/1")));
  }
  for (auto& t : sent) {
    auto& w = t.msg.actor_id % 2 == 0 ? shard0 : shard1;
    ASSERT_TRUE(w.WriteWithRetry(t.msg, seconds(5)).ok());
  }
  sink.WaitFor(sent.size(), seconds(60));
  ASSERT_EQ(sink.scores.size(), sent.size());
  EXPECT_EQ(sink.duplicates, 0);
  std::map<uint32_t, int> per_server;
  for (const auto& [k, server] : sink.server_of) {
    EXPECT_EQ(server, std::get<0>(k) % 2) << "segment scored by the wrong shard";
    per_server[server]++;
  }
  EXPECT_EQ(per_server[0], 10);
  EXPECT_EQ(per_server[1], 10);
  s0->Kill(SIGTERM);
  s1->Kill(SIGTERM);
  EXPECT_EQ(s0->Wait(seconds(10)), 0);
  EXPECT_EQ(s1->Wait(seconds(10)), 0);
}

TEST(RewardServer, KilledServerRestartsAndLossesAreAccounted) {
  Fixture fx("restart");
  auto pp = dds::MakeParticipant({});
  dds::Writer<lift_msgs_Task> tasks(pp, dds::RunPartition(fx.run));
  dds::WriterOptions wo;
  wo.max_blocking = milliseconds(200);
  dds::Writer<lift_msgs_Trajectory> traj(pp, dds::ShardPartition(fx.run, 0), wo);
  RewardSink sink(pp, fx.run);
  auto task = MakeTask(fx.run, "t/1", "hunt a chicken");
  ASSERT_TRUE(tasks.Write(task.msg).ok());
  auto server = fx.StartServer(0);
  ASSERT_TRUE(traj.WaitForReaders(1, seconds(60)).ok());

  // Publisher: 20 segments/s from one actor; every write has a deadline, so
  // a dead server can never block it for long.
  // Runs until 40 segments after the restarted server matched (bounded:
  // at most kMax segments, 100 s), however long the restart takes.
  constexpr int kMax = 2000;
  std::atomic<int> published{0};
  std::atomic<int> not_written{0};
  std::atomic<int64_t> worst_write_ms{0};
  std::atomic<int> first_after_restart{-1};
  std::atomic<bool> restarted{false};
  std::thread publisher([&]() {
    for (int i = 0; i < kMax; ++i) {
      if (first_after_restart.load() >= 0 && i >= first_after_restart.load() + 40) break;
      auto t = MakeSyntheticTrajectory(fx.Segment(3, 0, static_cast<uint64_t>(i), 4, "t/1"));
      const auto t0 = Clock::now();
      Status s = traj.WriteWithRetry(t.msg, seconds(2));
      const int64_t ms = std::chrono::duration_cast<milliseconds>(Clock::now() - t0).count();
      worst_write_ms.store(std::max(worst_write_ms.load(), ms));
      if (!s.ok()) ++not_written;
      if (restarted.load() && traj.MatchedReaders() == 1 && first_after_restart.load() < 0) {
        first_after_restart.store(i + 1);  // the next segment goes to the new server
      }
      ++published;
      std::this_thread::sleep_for(milliseconds(50));
    }
  });
  sink.WaitFor(30, seconds(60));
  ASSERT_GE(sink.scores.size(), 30u);
  server->Kill(SIGKILL);
  EXPECT_EQ(server->Wait(seconds(5)), 128 + SIGKILL);
  std::this_thread::sleep_for(milliseconds(500));
  const size_t before = sink.scores.size();
  // The dead server's liveliness lease (3 s) must expire before the
  // restarted one is the only reader: wait for it, bounded.
  const auto until_gone = Clock::now() + seconds(15);
  while (traj.MatchedReaders() > 0 && Clock::now() < until_gone) std::this_thread::sleep_for(milliseconds(50));
  server = fx.StartServer(0);
  restarted.store(true);
  publisher.join();
  const int total = published.load();
  // Drain.
  const auto until = Clock::now() + seconds(60);
  size_t last = 0;
  auto last_change = Clock::now();
  while (Clock::now() < until && Clock::now() - last_change < seconds(3)) {
    sink.Poll(milliseconds(200));
    if (sink.scores.size() != last) {
      last = sink.scores.size();
      last_change = Clock::now();
    }
  }
  EXPECT_EQ(sink.duplicates, 0);
  EXPECT_GT(sink.scores.size(), before) << "no reward after the restart";
  ASSERT_GE(first_after_restart.load(), 0) << "the restarted server never matched";
  // Every segment written once the restarted server was matched is scored.
  for (int i = first_after_restart.load(); i < total; ++i) {
    EXPECT_EQ(sink.scores.count(Key{3, 0, static_cast<uint64_t>(i)}), 1u) << "segment " << i;
  }
  // Accounting: each published segment is either rewarded once or lost
  // (it was in flight to / queued in the killed server, or had no reader).
  const int lost = total - static_cast<int>(sink.scores.size());
  EXPECT_GE(lost, 0);
  EXPECT_GE(sink.scores.size(), before + static_cast<size_t>(total - first_after_restart.load()));
  for (const auto& [k, v] : sink.scores) EXPECT_LT(std::get<2>(k), static_cast<uint64_t>(total));
  EXPECT_LE(worst_write_ms.load(), 2500) << "a write blocked past its deadline";
  std::printf("restart: %d published, %zu rewarded, %d lost, %d not written, worst write %lld ms\n", total,
              sink.scores.size(), lost, not_written.load(), static_cast<long long>(worst_write_ms.load()));
  server->Kill(SIGTERM);
  EXPECT_EQ(server->Wait(seconds(10)), 0);
}

}  // namespace
}  // namespace lift::reward
