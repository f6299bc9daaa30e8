#include "lift/reward/reward_core.h"

#include <algorithm>
#include <atomic>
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
#include "lift/common/drop_log.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/workers.h"
#include "lift/reward/scoring.h"

namespace lift::reward {
namespace {

using Clock = std::chrono::steady_clock;

// One segment held by the server: the decoded sample and its arrival.
struct Segment {
  wire::Trajectory t;
  Clock::time_point received;
  int64_t source_time_ns = 0;  // when the writer wrote it (wall clock)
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

// The caller's stop flag or the core's own (the other thread failed).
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

int64_t WallClockNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

struct RewardCore::Impl {
  Impl(const config::RunConfig& c, uint32_t k, std::unique_ptr<VideoTextModel> m, RewardPorts p)
      : ports(p),
        cfg(c),
        scfg(c.reward().server()),
        shard(k),
        run_id(c.run_id()),
        model(std::move(m)),
        model_hash(model->content_hash()),
        drops("lift_trajectory", &ports.counters, std::chrono::seconds(10)) {
    if (model->window() != static_cast<int>(cfg.reward().window())) {
      throw std::invalid_argument("reward model window " + std::to_string(model->window()) + " != reward.window " +
                                  std::to_string(cfg.reward().window()));
    }
  }

  // ---- intake thread -------------------------------------------------------
  void IntakeLoop(const StopFlag& stop) {
    const int bound = static_cast<int>(scfg.queue_segments());
    const int h = model->window();
    while (!stop.load()) {
      int room;
      {
        std::unique_lock<std::mutex> lock(mutex);
        room = bound - held;
        if (room <= 0) {
          // Full: leave trajectories in the transport (back-pressure).
          space.wait_for(lock, std::chrono::milliseconds(100));
          room = bound - held;
        }
      }
      TakeTasks();
      if (room <= 0) continue;
      std::vector<Segment> got;
      auto on_segment = [&](ReceivedSegment&& in) {
        wire::Trajectory& w = in.segment;
        if (w.context_frames != static_cast<uint32_t>(h - 1)) {
          drops.Drop(Status::InvalidArgument("bad_window: context_frames " + std::to_string(w.context_frames) +
                                             " != reward.window - 1 = " + std::to_string(h - 1)));
          return;
        }
        if (w.height != model->frame_height() || w.width != model->frame_width()) {
          drops.Drop(Status::InvalidArgument("bad_frame_size: " + std::to_string(w.height) + "x" +
                                             std::to_string(w.width) + " frames, the model takes " +
                                             std::to_string(model->frame_height()) + "x" +
                                             std::to_string(model->frame_width())));
          return;
        }
        Segment s;
        s.t = std::move(w);
        s.received = Clock::now();
        s.source_time_ns = in.source_time_ns;
        got.push_back(std::move(s));
      };
      // Up to `room` per take, so back-pressure holds (a DDS reader keeps its
      // loan slots sized for the largest take: Cyclone 0.10's loan quirk,
      // see lift/dds/endpoint.h). The wait for the first segment bounds the
      // Task latency too.
      const Result<int> n = ports.trajectories.Take(on_segment, std::chrono::milliseconds(100), room);
      if (!n.ok()) {
        Log("reward")->error("taking trajectories: {}", n.status().ToString());
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      if (!got.empty()) {
        std::lock_guard<std::mutex> lock(mutex);
        for (auto& s : got) incoming.push_back(std::move(s));
        held += static_cast<int>(got.size());
        ports.counters.Add("segments_received", got.size());
        work.notify_one();
      }
    }
  }

  void TakeTasks() {
    std::vector<std::pair<std::string, TaskInfo>> got;
    Result<int> n = ports.tasks.Take(
        [&](wire::Task&& t) {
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
      ports.counters.Add("dropped.non_finite_embedding");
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
    Status s = ports.embeddings.Write(m, std::chrono::seconds(5));
    if (!s.ok()) {
      ports.counters.Add("embedding_write_failed");
      Log("reward")->error("TaskEmbedding '{}': {}", task_id, s.ToString());
      return;
    }
    ports.counters.Add("embeddings_published");
  }

  void ScoreBatch(std::vector<Segment>& batch) {
    torch::NoGradGuard no_grad;
    std::vector<SegmentView> views;
    int64_t frames = 0;
    for (const auto& s : batch) {
      views.push_back({s.t.frames.data(), static_cast<int>(s.t.num_steps), s.t.height, s.t.width});
      frames += s.t.num_steps + model->window() - 1;
    }
    const torch::Tensor video = EncodeSegmentWindows(*model, views, static_cast<int>(scfg.frame_chunk()));
    const double scale = model->LogitScale();
    const auto kind = cfg.reward().score();
    // In-batch instructions for the softmax-over-batch variant.
    std::vector<std::string> batch_instructions;
    if (kind == config::SCORE_SOFTMAX_BATCH) {
      std::set<std::string> seen;
      for (const auto& s : batch) {
        const std::string& ins = known_tasks.at(s.t.task_id).info.instruction;
        if (seen.insert(ins).second) batch_instructions.push_back(ins);
      }
    }
    int64_t offset = 0;
    for (auto& s : batch) {
      TaskEntry& task = known_tasks.at(s.t.task_id);
      const torch::Tensor v = video.narrow(0, offset, s.t.num_steps);
      offset += s.t.num_steps;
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
          Log("reward")->warn("task '{}': softmax reward without negatives scores 0", s.t.task_id);
        }
        scores = SoftmaxScores(v, torch::stack(cands), scale);
      }
      scores = scores.contiguous();
      std::vector<float> out(scores.data_ptr<float>(), scores.data_ptr<float>() + scores.numel());
      bool finite = true;
      for (float x : out) finite = finite && std::isfinite(x);
      if (!finite) {
        drops.Drop(Status::InvalidArgument("non_finite: a score of segment actor " + std::to_string(s.t.actor_id) +
                                           " seq " + std::to_string(s.t.seq) + " is not finite"));
        continue;
      }
      wire::Reward r;
      r.actor_id = s.t.actor_id;
      r.env_id = s.t.env_id;
      r.run_id = run_id;
      r.incarnation = s.t.incarnation;
      r.seq = s.t.seq;
      r.episode_id = s.t.episode_id;
      r.segment_index = s.t.segment_index;
      r.reward_server_id = shard;
      r.reward_model_hash = model_hash;
      r.scores = std::move(out);
      Status w =
          ports.rewards.Write(r, std::chrono::milliseconds(static_cast<int64_t>(scfg.write_deadline_s() * 1000)));
      if (!w.ok()) {
        drops.Drop(Status::Unavailable("write_failed: " + w.ToString()));
        continue;
      }
      const double latency_ms = static_cast<double>(WallClockNs() - s.source_time_ns) / 1e6;
      std::lock_guard<std::mutex> lock(stats_mutex);
      latencies.push_back(latency_ms);
      if (latencies.size() > 2048) latencies.pop_front();
      stats.segments_scored += 1;
      stats.steps_scored += static_cast<uint64_t>(s.t.num_steps);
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
        if (known_tasks.count(it->t.task_id) != 0) {
          const Clock::time_point arrived = it->received;
          if (!ready.TryPush(std::move(*it), arrived)) {
            drops.Drop(Status::Unavailable("overflow: the batch queue is full"));
            ++released;
          }
          it = awaiting.erase(it);
        } else if (now - it->received > task_deadline) {
          drops.Drop(Status::NotFound("unknown_task: no Task '" + it->t.task_id + "' within " +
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
    s.counters = ports.counters.Snapshot();
    s.embeddings_published = ports.counters.Get("embeddings_published");
    return s;
  }

  RewardPorts ports;
  config::RunConfig cfg;
  config::RewardServerConfig scfg;
  uint32_t shard;
  std::string run_id;
  std::unique_ptr<VideoTextModel> model;
  uint64_t model_hash;
  DropLog drops;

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

RewardCore::RewardCore(const config::RunConfig& cfg, uint32_t shard, std::unique_ptr<VideoTextModel> model,
                       RewardPorts ports)
    : impl_(std::make_unique<Impl>(cfg, shard, std::move(model), ports)) {}

RewardCore::~RewardCore() = default;

uint64_t RewardCore::model_hash() const { return impl_->model_hash; }
const VideoTextModel& RewardCore::model() const { return *impl_->model; }
ServerStats RewardCore::Stats() const { return impl_->Snapshot(); }

void RewardCore::Run(const StopToken& stop) {
  Impl& m = *impl_;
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
  const ServerStats s = m.Snapshot();
  Log("reward")->info(
      "stopped: {} segments, {} steps scored in {} batches (fill {:.2f}), latency p50 {:.1f} ms "
      "p99 {:.1f} ms, {} dropped",
      s.segments_scored, s.steps_scored, s.batches, s.mean_batch_fill, s.latency_p50_ms, s.latency_p99_ms,
      m.ports.counters.SumPrefix("dropped."));
}

}  // namespace lift::reward
