#include "lift/reward/server.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <set>
#include <thread>
#include <unordered_map>
#include <vector>

#include "lift/common/batch_queue.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/workers.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/status_publisher.h"
#include "lift/dds/validating_reader.h"
#include "lift/dds/wire.h"
#include "lift/reward/scoring.h"

namespace lift::reward {
namespace {

using Clock = std::chrono::steady_clock;

// One segment held by the server: keys and a private copy of the frames (the
// DDS loan ends with the take callback).
struct Segment {
  uint32_t actor_id = 0;
  uint32_t env_id = 0;
  uint64_t incarnation = 0;
  uint64_t seq = 0;
  uint64_t episode_id = 0;
  uint32_t segment_index = 0;
  std::string task_id;
  int num_steps = 0;
  int height = 0;
  int width = 0;
  std::vector<uint8_t> frames;
  Clock::time_point received;
  int64_t source_time_ns = 0;  // DDS source timestamp (wall clock)
};

struct TaskInfo {
  std::string instruction;
  std::vector<std::string> negatives;
  uint32_t revision = 0;
};

struct TaskEntry {
  TaskInfo info;
  torch::Tensor embedding;  // [D]
  torch::Tensor negatives;  // [N, D] (may be 0 rows)
  bool warned_no_negatives = false;
};

// The caller's stop flag or the server's own (the other thread failed).
struct StopFlag {
  const StopToken* caller;
  const StopToken* own;
  bool load() const { return caller->requested() || own->requested(); }
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}

}  // namespace

void ValidateServerConfig(const config::RunConfig& cfg, const ConfigSource& source) {
  const auto& r = cfg.reward();
  const auto& s = r.server();
  if (r.window() < 1 || r.window() > 64) {
    throw ConfigError(source.Where("reward.window"), "must be in 1..64");
  }
  if (s.max_batch_segments() < 1 || s.max_batch_segments() > 1024) {
    throw ConfigError(source.Where("reward.server.max_batch_segments"), "must be in 1..1024");
  }
  if (!(s.max_wait_ms() >= 0 && s.max_wait_ms() <= 60000)) {
    throw ConfigError(source.Where("reward.server.max_wait_ms"), "must be in 0..60000");
  }
  if (s.queue_segments() < s.max_batch_segments()) {
    throw ConfigError(source.Where("reward.server.queue_segments"),
                      "must be >= reward.server.max_batch_segments (" + std::to_string(s.max_batch_segments()) + ")");
  }
  if (s.reader_max_samples() > 100000) {
    throw ConfigError(source.Where("reward.server.reader_max_samples"), "must be <= 100000");
  }
  if (!(s.unknown_task_deadline_s() > 0)) {
    throw ConfigError(source.Where("reward.server.unknown_task_deadline_s"), "must be > 0");
  }
  if (s.frame_chunk() < 1) throw ConfigError(source.Where("reward.server.frame_chunk"), "must be >= 1");
  if (!(s.write_deadline_s() > 0)) {
    throw ConfigError(source.Where("reward.server.write_deadline_s"), "must be > 0");
  }
}

struct RewardServer::Impl {
  Impl(dds::ParticipantPtr pp, const config::RunConfig& c, uint32_t k, std::unique_ptr<VideoTextModel> m)
      : participant(std::move(pp)),
        cfg(c),
        scfg(c.reward().server()),
        shard(k),
        run_id(c.run_id()),
        model(std::move(m)),
        model_hash(model->content_hash()),
        drops("lift_trajectory", &counters, std::chrono::seconds(10)),
        trajectories(participant, dds::ShardPartition(run_id, shard), ReaderOpts()),
        tasks(participant, dds::RunPartition(run_id)),
        rewards(participant, dds::ShardPartition(run_id, shard)),
        embeddings(participant, dds::RunPartition(run_id)) {
    if (model->window() != static_cast<int>(cfg.reward().window())) {
      throw std::invalid_argument("reward model window " + std::to_string(model->window()) + " != reward.window " +
                                  std::to_string(cfg.reward().window()));
    }
  }

  dds::ValidatingReaderOptions ReaderOpts() {
    dds::ValidatingReaderOptions o;
    o.run_id = cfg.run_id();
    o.counters = &counters;
    o.reader.max_samples = static_cast<int>(cfg.reward().server().reader_max_samples());
    return o;
  }

  // ---- intake thread -------------------------------------------------------
  void IntakeLoop(const StopFlag& stop) {
    dds::WaitSet waitset(participant);
    waitset.Attach(trajectories.reader());
    waitset.Attach(tasks);
    const int bound = static_cast<int>(scfg.queue_segments());
    const int h = model->window();
    while (!stop.load()) {
      int room;
      {
        std::unique_lock<std::mutex> lock(mutex);
        room = bound - held;
        if (room <= 0) {
          // Full: leave trajectories in the bounded DDS reader (back-pressure).
          space.wait_for(lock, std::chrono::milliseconds(100));
          room = bound - held;
        }
      }
      if (room > 0) waitset.Wait(std::chrono::milliseconds(100));
      TakeTasks();
      if (room <= 0) continue;
      std::vector<Segment> got;
      auto on_sample = [&](const lift_msgs_Trajectory& t, const dds_sample_info_t& info) {
        if (t.context_frames != static_cast<uint32_t>(h - 1)) {
          drops.Drop(Status::InvalidArgument("bad_window: context_frames " + std::to_string(t.context_frames) +
                                             " != reward.window - 1 = " + std::to_string(h - 1)));
          return;
        }
        if (t.height != model->frame_height() || t.width != model->frame_width()) {
          drops.Drop(Status::InvalidArgument("bad_frame_size: " + std::to_string(t.height) + "x" +
                                             std::to_string(t.width) + " frames, the model takes " +
                                             std::to_string(model->frame_height()) + "x" +
                                             std::to_string(model->frame_width())));
          return;
        }
        wire::Trajectory w = wire::FromSample(t);
        Segment s;
        s.actor_id = w.actor_id;
        s.env_id = w.env_id;
        s.incarnation = w.incarnation;
        s.seq = w.seq;
        s.episode_id = w.episode_id;
        s.segment_index = w.segment_index;
        s.task_id = std::move(w.task_id);
        s.num_steps = static_cast<int>(w.num_steps);
        s.height = w.height;
        s.width = w.width;
        s.frames = std::move(w.frames);
        s.received = Clock::now();
        s.source_time_ns = info.source_timestamp;
        got.push_back(std::move(s));
      };
      // Up to `room` per take, so back-pressure holds (the reader keeps its
      // loan slots sized for the largest take: Cyclone 0.10's loan quirk,
      // see lift/dds/endpoint.h).
      const Result<int> n = trajectories.Take(on_sample, std::chrono::milliseconds(0), room);
      if (!n.ok()) {
        Log("reward")->error("taking trajectories: {}", n.status().ToString());
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      if (!got.empty()) {
        std::lock_guard<std::mutex> lock(mutex);
        for (auto& s : got) incoming.push_back(std::move(s));
        held += static_cast<int>(got.size());
        counters.Add("segments_received", got.size());
        work.notify_one();
      }
    }
  }

  void TakeTasks() {
    std::vector<std::pair<std::string, TaskInfo>> got;
    Result<int> n = tasks.Take(
        [&](const lift_msgs_Task& sample, const dds_sample_info_t&) {
          wire::Task t = wire::FromSample(sample);
          if (t.run_id != run_id) return;
          TaskInfo info;
          info.instruction = std::move(t.instruction);
          info.negatives = std::move(t.negatives);
          info.revision = t.revision;
          got.emplace_back(std::move(t.task_id), std::move(info));
        },
        std::chrono::milliseconds(0), 256);
    if (!n.ok()) {
      Log("reward")->error("taking tasks: {}", n.status().ToString());
      return;
    }
    if (got.empty()) return;
    std::lock_guard<std::mutex> lock(mutex);
    for (auto& g : got) task_updates.push_back(std::move(g));
    work.notify_one();
  }

  // ---- scorer thread -------------------------------------------------------
  torch::Tensor TextEmbedding(const std::string& text) {
    auto it = text_cache.find(text);
    if (it != text_cache.end()) return it->second;
    if (text_cache.size() > 4096) text_cache.clear();  // bounded; tasks are few
    torch::Tensor e = model->EncodeText({text})[0].contiguous();
    text_cache.emplace(text, e);
    return e;
  }

  void ApplyTaskUpdate(const std::string& task_id, const TaskInfo& info) {
    auto it = known_tasks.find(task_id);
    if (it != known_tasks.end() && it->second.info.revision == info.revision &&
        it->second.info.instruction == info.instruction) {
      return;  // a duplicate (e.g. transient-local replay)
    }
    TaskEntry entry;
    entry.info = info;
    entry.embedding = TextEmbedding(info.instruction);
    std::vector<torch::Tensor> negs;
    for (const auto& n : info.negatives) negs.push_back(TextEmbedding(n));
    entry.negatives = negs.empty() ? torch::zeros({0, model->embed_dim()}) : torch::stack(negs);
    if (!torch::isfinite(entry.embedding).all().item<bool>() || !torch::isfinite(entry.negatives).all().item<bool>()) {
      counters.Add("dropped.non_finite_embedding");
      Log("reward")->error("task '{}': non-finite text embedding, not published", task_id);
      return;
    }
    known_tasks[task_id] = entry;
    PublishEmbedding(task_id, known_tasks[task_id]);
    Log("reward")->info("task '{}' rev {}: \"{}\" ({} negatives)", task_id, info.revision, info.instruction,
                        info.negatives.size());
  }

  void PublishEmbedding(const std::string& task_id, const TaskEntry& e) {
    wire::TaskEmbedding m;
    m.task_id = task_id;
    m.run_id = run_id;
    m.instruction = e.info.instruction;
    m.reward_model_hash = model_hash;
    m.embedding.assign(e.embedding.data_ptr<float>(), e.embedding.data_ptr<float>() + e.embedding.numel());
    Status s = embeddings.WriteWithRetry(wire::ToSample(m).sample, std::chrono::seconds(5));
    if (!s.ok()) {
      counters.Add("embedding_write_failed");
      Log("reward")->error("TaskEmbedding '{}': {}", task_id, s.ToString());
      return;
    }
    counters.Add("embeddings_published");
  }

  void ScoreBatch(std::vector<Segment>& batch) {
    torch::NoGradGuard no_grad;
    std::vector<SegmentView> views;
    int64_t frames = 0;
    for (const auto& s : batch) {
      views.push_back({s.frames.data(), s.num_steps, s.height, s.width});
      frames += s.num_steps + model->window() - 1;
    }
    const torch::Tensor video = EncodeSegmentWindows(*model, views, static_cast<int>(scfg.frame_chunk()));
    const double scale = model->LogitScale();
    const auto kind = cfg.reward().score();
    // In-batch instructions for the softmax-over-batch variant.
    std::vector<std::string> batch_instructions;
    if (kind == config::SCORE_SOFTMAX_BATCH) {
      std::set<std::string> seen;
      for (const auto& s : batch) {
        const std::string& ins = known_tasks.at(s.task_id).info.instruction;
        if (seen.insert(ins).second) batch_instructions.push_back(ins);
      }
    }
    int64_t offset = 0;
    for (auto& s : batch) {
      TaskEntry& task = known_tasks.at(s.task_id);
      const torch::Tensor v = video.narrow(0, offset, s.num_steps);
      offset += s.num_steps;
      torch::Tensor scores;
      if (kind == config::SCORE_LOGIT) {
        scores = LogitScores(v, task.embedding, scale);
      } else {
        std::vector<torch::Tensor> cands{task.embedding};
        if (kind == config::SCORE_SOFTMAX_TASK_NEGATIVES) {
          for (int64_t i = 0; i < task.negatives.size(0); ++i) cands.push_back(task.negatives[i]);
        } else {
          for (const auto& ins : batch_instructions) {
            if (ins != task.info.instruction) cands.push_back(TextEmbedding(ins));
          }
        }
        if (cands.size() == 1 && !task.warned_no_negatives) {
          task.warned_no_negatives = true;
          Log("reward")->warn("task '{}': softmax reward without negatives scores 0", s.task_id);
        }
        scores = SoftmaxScores(v, torch::stack(cands), scale);
      }
      scores = scores.contiguous();
      std::vector<float> out(scores.data_ptr<float>(), scores.data_ptr<float>() + scores.numel());
      bool finite = true;
      for (float x : out) finite = finite && std::isfinite(x);
      if (!finite) {
        drops.Drop(Status::InvalidArgument("non_finite: a score of segment actor " + std::to_string(s.actor_id) +
                                           " seq " + std::to_string(s.seq) + " is not finite"));
        continue;
      }
      wire::Reward r;
      r.actor_id = s.actor_id;
      r.env_id = s.env_id;
      r.run_id = run_id;
      r.incarnation = s.incarnation;
      r.seq = s.seq;
      r.episode_id = s.episode_id;
      r.segment_index = s.segment_index;
      r.reward_server_id = shard;
      r.reward_model_hash = model_hash;
      r.scores = std::move(out);
      Status w = rewards.WriteWithRetry(
          wire::ToSample(r).sample, std::chrono::milliseconds(static_cast<int64_t>(scfg.write_deadline_s() * 1000)));
      if (!w.ok()) {
        drops.Drop(Status::Unavailable("write_failed: " + w.ToString()));
        continue;
      }
      const double latency_ms = static_cast<double>(dds_time() - s.source_time_ns) / 1e6;
      std::lock_guard<std::mutex> lock(stats_mutex);
      latencies.push_back(latency_ms);
      if (latencies.size() > 2048) latencies.pop_front();
      stats.segments_scored += 1;
      stats.steps_scored += static_cast<uint64_t>(s.num_steps);
    }
    std::lock_guard<std::mutex> lock(stats_mutex);
    stats.frames_encoded += static_cast<uint64_t>(frames);
    stats.batches += 1;
    fill_sum += static_cast<double>(batch.size()) / scfg.max_batch_segments();
  }

  void ScorerLoop(const StopFlag& stop) {
    const auto max_wait = std::chrono::microseconds(static_cast<int64_t>(scfg.max_wait_ms() * 1000));
    const auto task_deadline = std::chrono::milliseconds(static_cast<int64_t>(scfg.unknown_task_deadline_s() * 1000));
    const size_t max_batch = scfg.max_batch_segments();
    // Task known, waiting for a batch: due at max_batch segments or when the
    // oldest has waited max_wait. The intake bounds what the server holds
    // (queue_segments >= max_batch, checked with the config), so it is never
    // full here.
    BatchOptions batching;
    batching.max_batch = max_batch;
    batching.max_wait = max_wait;
    batching.capacity = std::max<size_t>(max_batch, scfg.queue_segments());
    BatchQueue<Segment> ready(batching);
    std::deque<Segment> awaiting;  // task not known yet
    while (!stop.load()) {
      std::vector<std::pair<std::string, TaskInfo>> updates;
      std::deque<Segment> fresh;
      {
        std::unique_lock<std::mutex> lock(mutex);
        auto deadline = Clock::now() + std::chrono::milliseconds(100);
        if (auto due = ready.NextDue()) deadline = std::min(deadline, *due);
        if (incoming.empty() && task_updates.empty() && ready.size() < max_batch) {
          work.wait_until(lock, deadline);
        }
        updates.swap(task_updates);
        fresh.swap(incoming);
      }
      for (const auto& [id, info] : updates) ApplyTaskUpdate(id, info);
      for (auto& s : fresh) awaiting.push_back(std::move(s));
      // Move segments whose Task is known to `ready`; drop expired ones.
      const auto now = Clock::now();
      int released = 0;
      for (auto it = awaiting.begin(); it != awaiting.end();) {
        if (known_tasks.count(it->task_id) != 0) {
          const Clock::time_point arrived = it->received;
          if (!ready.TryPush(std::move(*it), arrived)) {
            drops.Drop(Status::Unavailable("overflow: the batch queue is full"));
            ++released;
          }
          it = awaiting.erase(it);
        } else if (now - it->received > task_deadline) {
          drops.Drop(Status::NotFound("unknown_task: no Task '" + it->task_id + "' within " +
                                      std::to_string(scfg.unknown_task_deadline_s()) + " s"));
          it = awaiting.erase(it);
          ++released;
        } else {
          ++it;
        }
      }
      queue_depth.store(static_cast<int>(ready.size() + awaiting.size()));
      while (!stop.load()) {
        std::optional<std::vector<Segment>> due = ready.TryPopBatch();
        if (!due) break;
        std::vector<Segment>& batch = *due;
        try {
          ScoreBatch(batch);
        } catch (const std::exception& e) {
          // A model failure on one batch must not stop the server.
          for (size_t i = 0; i < batch.size(); ++i) {
            drops.Drop(Status::Internal(std::string("score_failed: ") + e.what()));
          }
        }
        released += static_cast<int>(batch.size());
        queue_depth.store(static_cast<int>(ready.size() + awaiting.size()));
      }
      if (released > 0) {
        std::lock_guard<std::mutex> lock(mutex);
        held -= released;
        space.notify_one();
      }
    }
    const size_t left = ready.size() + awaiting.size();
    if (left > 0) Log("reward")->info("stopping with {} unscored segments", left);
  }

  ServerStats Snapshot() const {
    ServerStats s;
    {
      std::lock_guard<std::mutex> lock(stats_mutex);
      s = stats;
      s.mean_batch_fill = stats.batches == 0 ? 0 : fill_sum / static_cast<double>(stats.batches);
      std::vector<double> v(latencies.begin(), latencies.end());
      s.latency_p50_ms = Percentile(v, 0.5);
      s.latency_p99_ms = Percentile(v, 0.99);
    }
    s.queue_depth = queue_depth.load();
    s.counters = counters.Snapshot();
    s.embeddings_published = counters.Get("embeddings_published");
    return s;
  }

  dds::ParticipantPtr participant;
  config::RunConfig cfg;
  config::RewardServerConfig scfg;
  uint32_t shard;
  std::string run_id;
  std::unique_ptr<VideoTextModel> model;
  uint64_t model_hash;
  Counters counters;
  dds::DropLog drops;
  dds::ValidatingReader<lift_msgs_Trajectory> trajectories;
  dds::Reader<lift_msgs_Task> tasks;
  dds::Writer<lift_msgs_Reward> rewards;
  dds::Writer<lift_msgs_TaskEmbedding> embeddings;

  std::mutex mutex;  // guards incoming, task_updates, held
  std::condition_variable work;
  std::condition_variable space;
  std::deque<Segment> incoming;
  std::vector<std::pair<std::string, TaskInfo>> task_updates;
  int held = 0;
  std::atomic<int> queue_depth{0};

  // Scorer-thread state.
  std::unordered_map<std::string, TaskEntry> known_tasks;
  std::unordered_map<std::string, torch::Tensor> text_cache;

  mutable std::mutex stats_mutex;
  ServerStats stats;
  double fill_sum = 0;
  std::deque<double> latencies;
};

RewardServer::RewardServer(dds::ParticipantPtr participant, const config::RunConfig& cfg, uint32_t shard,
                           std::unique_ptr<VideoTextModel> model)
    : impl_(std::make_unique<Impl>(std::move(participant), cfg, shard, std::move(model))) {}

RewardServer::~RewardServer() = default;

uint64_t RewardServer::model_hash() const { return impl_->model_hash; }
ServerStats RewardServer::Stats() const { return impl_->Snapshot(); }

void RewardServer::Run(const StopToken& stop) {
  Impl& m = *impl_;
  const auto period = std::chrono::duration<double>(m.cfg.dds().status_period_s());
  dds::StatusPublisher status(m.participant, m.run_id, "reward", m.shard,
                              std::chrono::duration_cast<dds::Duration>(period));
  struct Rates {
    Clock::time_point t = Clock::now();
    ServerStats last;
  };
  auto rates = std::make_shared<Rates>();
  auto rates_mutex = std::make_shared<std::mutex>();
  status.SetProvider([&m, rates, rates_mutex](dds::StatusReport* r) {
    const ServerStats s = m.Snapshot();
    std::lock_guard<std::mutex> lock(*rates_mutex);
    const auto now = Clock::now();
    const double dt = std::max(1e-3, std::chrono::duration<double>(now - rates->t).count());
    r->values["segments_per_s"] = static_cast<double>(s.segments_scored - rates->last.segments_scored) / dt;
    r->values["steps_per_s"] = static_cast<double>(s.steps_scored - rates->last.steps_scored) / dt;
    r->values["frames_per_s"] = static_cast<double>(s.frames_encoded - rates->last.frames_encoded) / dt;
    r->values["batch_fill"] = s.mean_batch_fill;
    r->values["queue_depth"] = s.queue_depth;
    r->values["latency_p50_ms"] = s.latency_p50_ms;
    r->values["latency_p99_ms"] = s.latency_p99_ms;
    r->values["segments_scored"] = static_cast<double>(s.segments_scored);
    r->values["embeddings_published"] = static_cast<double>(s.embeddings_published);
    for (const auto& [name, v] : s.counters) {
      if (name.rfind("dropped.", 0) == 0) r->values[name] = static_cast<double>(v);
    }
    rates->t = now;
    rates->last = s;
  });
  status.SetState("running");
  Log("reward")->info("serving shard {} of run '{}' (model {} hash {}, H={}, max batch {}, max wait {} ms, queue {})",
                      m.shard, m.run_id, m.model->name(), HashHex(m.model_hash), m.model->window(),
                      m.scfg.max_batch_segments(), m.scfg.max_wait_ms(), m.scfg.queue_segments());
  StopToken halt;  // the scorer's or the intake's failure, or the end of Run
  const StopFlag flag{&stop, &halt};
  {
    WorkerThreads workers(halt);
    workers.Spawn("intake", [&m, &flag]() { m.IntakeLoop(flag); });
    try {
      m.ScorerLoop(flag);
    } catch (...) {
      halt.Request();
      m.space.notify_all();
      throw;  // `workers` joins the intake on the way out
    }
    halt.Request();
    m.space.notify_all();
    workers.Join();  // rethrows the intake's failure, if it had one
  }
  status.SetState("stopped");
  status.PublishNow();
  const ServerStats s = m.Snapshot();
  Log("reward")->info(
      "stopped: {} segments, {} steps scored in {} batches (fill {:.2f}), latency p50 {:.1f} ms "
      "p99 {:.1f} ms, {} dropped",
      s.segments_scored, s.steps_scored, s.batches, s.mean_batch_fill, s.latency_p50_ms, s.latency_p99_ms,
      m.counters.SumPrefix("dropped."));
}

}  // namespace lift::reward
