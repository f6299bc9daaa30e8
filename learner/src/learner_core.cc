#include "lift/learner/learner_core.h"
#include "lift/apt/intrinsic_reward.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include <torch/torch.h>

#include "lift/common/config.h"
#include "lift/common/counters.h"
#include "lift/common/files.h"
#include "lift/common/logging.h"
#include "lift/common/metrics.h"
#include "lift/common/ports.h"
#include "lift/common/progress.h"
#include "lift/common/tensor_blob.h"
#include "lift/common/time.h"
#include "lift/common/workers.h"
#include "lift/dds/wire.h"
#include "lift/learner/arrivals.h"
#include "lift/learner/checkpoint.h"
#include "lift/learner/episodes.h"
#include "lift/learner/joiner.h"
#include "lift/learner/learning_summary.h"
#include "lift/policy/policy.h"
#include "lift/ppo/ppo.h"
#include "lift/reward/calibration.h"
#include "lift/tasks/tasks.h"
#include "lift/world/action.h"

namespace lift::learner {

void ValidateLearnerConfig(const config::RunConfig& cfg, const ConfigSource& source) {
  apt::ValidateAptConfig(cfg, &source);
  const auto& l = cfg.learner();
  if (l.iterations() < 1) throw ConfigError(source.Where("learner.iterations"), "must be >= 1");
  if (l.training_seeds_per_setup() < 1 || l.training_seeds_per_setup() > 5) {
    throw ConfigError(source.Where("learner.training_seeds_per_setup"), "must be in 1..5");
  }
  if (!(l.join_deadline_s() > 0)) {
    throw ConfigError(source.Where("learner.join_deadline_s"), "must be > 0");
  }
  if (!(l.episode_deadline_s() > 0)) {
    throw ConfigError(source.Where("learner.episode_deadline_s"), "must be > 0");
  }
  if (!(l.iteration_deadline_s() > 0)) {
    throw ConfigError(source.Where("learner.iteration_deadline_s"), "must be > 0");
  }
  if (l.keep_checkpoints() < 1) {
    throw ConfigError(source.Where("learner.keep_checkpoints"), "must be >= 1");
  }
  if (l.max_pending_segments() < 16) {
    throw ConfigError(source.Where("learner.max_pending_segments"), "must be >= 16");
  }
  if (cfg.reward().window() < 2) {
    throw ConfigError(source.Where("reward.window"), "must be >= 2");
  }
  if (const std::string why = reward::ValidateStabilization(StabilizationFromConfig(cfg.reward().stabilization()));
      !why.empty()) {
    throw ConfigError(source.Where("reward.stabilization"), why);
  }
  try {
    (void)tasks::TrainingStartStates(cfg);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source.Where("world.setups"), e.what());
  }
}

std::string LearnerMetricsDir(const config::RunConfig& cfg) {
  return cfg.learner().metrics_dir().empty() ? cfg.run_dir() + "/metrics" : cfg.learner().metrics_dir();
}

policy::PolicyNet LoadPrior(const config::RunConfig& cfg) {
  if (cfg.learner().random_prior()) {
    Log()->warn("learner.random_prior: the prior is randomly initialised (tests only)");
    return policy::PolicyNet(cfg.learner().policy());
  }
  if (cfg.learner().policy().no_prior()) {
    // The ablation: no prior initialisation at all, whatever prior_path says.
    Log()->info("learner.policy.no_prior: random initialisation (seed {}), every parameter trainable",
                cfg.learner().policy().init_seed());
    return policy::PolicyNet(cfg.learner().policy());
  }
  const std::string path =
      cfg.learner().prior_path().empty() ? cfg.run_dir() + "/../models/prior.blob" : cfg.learner().prior_path();
  auto loaded = policy::LoadPolicy(path);
  if (!loaded.ok()) {
    throw std::runtime_error("behaviour prior " + path + ": " + loaded.status().ToString() +
                             " (train it with `lift-prior train`, or set learner.prior_path)");
  }
  policy::PolicyNet net = loaded.value();
  // A fresh run starts at the prior: adapters at g = 0, values 0.
  net->ResetAdapters();
  net->ResetValueHead();
  Log()->info("prior {} loaded", path);
  return net;
}

// Threads of the PPO preparation: learner.prepare_threads, or with 0 every
// core in SYNC mode (the actors are idle while they wait for the new
// weights) and torch_threads in ASYNC mode or with rounds ahead (the actors
// keep acting).
int PrepareThreads(const config::RunConfig& cfg) {
  if (cfg.learner().prepare_threads() > 0) return static_cast<int>(cfg.learner().prepare_threads());
  if (cfg.learner().mode() == config::SYNC && cfg.learner().sync_rounds_ahead() == 0) {
    return std::max<int>(1, static_cast<int>(std::thread::hardware_concurrency()));
  }
  return std::max<int>(1, static_cast<int>(cfg.torch_threads()));
}

struct LearnerCore::Impl {
  Impl(const config::RunConfig& c, const LearnerOptions& o, uint64_t incarnation, LearnerPorts p);
  // The caller asked to stop, or a worker thread failed.
  bool Stopping() const { return (stop != nullptr && stop->requested()) || halt.requested(); }
  ~Impl();
  LearnerResult Run(const StopToken& stop_token);

  void ReceiveLoop();
  void PublishLoop();
  void StopWorkers();  // asks the receive and publish threads to end
  void SetState(const std::string& state) {
    if (ports.set_state) ports.set_state(state);
  }
  // Writes a checkpoint of the current state; false (logged, counted) on
  // an I/O error. `when` is appended to the log line.
  bool SaveCheckpoint(const char* when);
  void QueueWeights(bool last = false);            // last: no iteration follows
  void OnEmbedding(wire::TaskEmbedding&& e);       // REQUIRES mu
  void OfferCompleted(Clock::time_point now);      // REQUIRES mu
  std::map<std::string, double> CounterMetrics();  // REQUIRES mu

  // Run's steps, one iteration at a time.
  struct Collected {
    std::vector<JoinedEpisode> joined;
    std::map<std::string, std::vector<float>> instructions;  // task_id -> phi_T
    bool partial = false;                                    // the deadline came first
    Clock::time_point joined_at;
  };
  struct Built {
    std::vector<ppo::Episode> episodes;
    std::vector<ppo::PreparedEpisodePtr> prepared;  // per episode: made while waiting, or null
    std::vector<reward::Agreement> agreement;       // per setup
    reward::Agreement agreement_all;                // over every setup
    double raw_sum = 0, return_sum = 0, length_sum = 0, lag_sum = 0, lag_max = 0;
    int successes = 0;
    int64_t steps = 0;
    Clock::time_point built_at;
    // Means of a sum over the batch (an empty batch counts as one).
    double PerStep(double sum) const { return sum / static_cast<double>(std::max<int64_t>(1, steps)); }
    double PerEpisode(double sum) const { return sum / static_cast<double>(std::max<size_t>(1, episodes.size())); }
  };
  struct IterationTimes {
    double iteration_s = 0, wait_s = 0, batch_s = 0, prepare_s = 0, epochs_s = 0, other_s = 0;
    double prepare_ahead_s = 0;  // part of wait_s: preparation while the actors act
    double env_rate = 0, samples_rate = 0;
    double total_s() const { return std::max(iteration_s, 1e-9); }
  };
  // Before the first iteration: metrics file, the Model and the first
  // Weights queued, the worker threads started.
  void Start(MetricsWriter& metrics);
  // One episode per training task, or what came before the deadline that
  // runs from the first; nullopt when stopping.
  std::optional<Collected> CollectEpisodes(Clock::time_point iter_start, double iteration_deadline);
  // learner.prepare_ahead: prepares one held episode that has no
  // preparation yet (unlocking `lock` meanwhile); false when none is left.
  bool PrepareOneAhead(std::unique_lock<std::mutex>& lock);
  // Stabilized PPO episodes (an invalid one dropped and counted), APT's
  // relabel, the reward/success agreement and the batch's sums.
  Built BuildPpoBatch(Collected& collected, uint64_t version_now);
  // The update; counted when rolled back or skipped (nothing valid).
  ppo::UpdateStats UpdatePolicy(const Built& built);
  // The next version: staleness moves on, its Weights are queued. Returns
  // the counters' metrics and the env steps received so far.
  std::map<std::string, double> AdvanceVersion(uint64_t from_version, const Built& built, uint64_t* steps_received);
  // Where an iteration's wall time went (see Run).
  IterationTimes MeasureTimes(Clock::time_point iter_start, Clock::time_point now, const Collected& collected,
                              const Built& built, Clock::time_point updated_at, const ppo::UpdateStats& stats,
                              uint64_t env_steps);
  // The metrics row of an iteration: `counts` plus everything measured.
  std::map<std::string, double> IterationMetrics(const Built& built, bool partial, const ppo::UpdateStats& stats,
                                                 const IterationTimes& times, std::map<std::string, double> counts);
  void LogProgress(const Built& built, const ppo::UpdateStats& stats, const IterationTimes& times, double per_iter,
                   uint64_t total);
  // After the last iteration: the final checkpoint, the learning and
  // accounting lines, the last writes drained and flushed, the workers
  // joined (rethrowing a failure).
  void Finish(const LearningSummary& learning, uint64_t last_checkpoint);
  bool StopAfterReached(uint64_t done) const {
    return cfg.learner().stop_after() > 0 && done - first_iteration >= cfg.learner().stop_after();
  }

  const StopToken* stop = nullptr;  // the caller's, during Run
  config::RunConfig cfg;
  LearnerOptions options;
  LearnerPorts ports;
  std::string run_id;
  bool sync;
  uint32_t lag;
  std::string checkpoint_dir;
  std::string metrics_dir;
  uint64_t incarnation;

  policy::PolicyNet net{nullptr};
  std::unique_ptr<ppo::PpoTrainer> trainer;
  reward::StabilizationOptions stabilization;
  // Preparations made while waiting, by task, with the episode they are of
  // (training thread only); consumed by BuildPpoBatch.
  struct Ahead {
    EpisodeKey key;
    ppo::PreparedEpisodePtr prepared;  // null: that episode failed to prepare
  };
  std::map<std::string, Ahead> prepared_ahead;
  double prepare_ahead_s = 0;  // this iteration's
  // APT baselines replace the VLM reward by an intrinsic one (nullptr: VLM).
  std::unique_ptr<apt::IntrinsicReward> intrinsic;
  std::vector<std::string> task_ids;

  // Shared between the receive and training threads.
  mutable std::mutex mu;
  std::condition_variable batch_cv;
  Counters& counters;
  std::unique_ptr<Joiner> joiner;
  std::unique_ptr<IterationBatch> batch;
  std::map<std::string, std::vector<float>> embeddings;  // task_id -> phi_T
  std::optional<Clock::time_point> batch_started;        // first episode of the iteration

  // Publishing.
  std::mutex pub_mu;
  std::condition_variable pub_cv;
  std::optional<TensorBlob> pending_model;
  std::optional<std::pair<uint64_t, TensorBlob>> pending_weights;
  bool pub_stop = false;
  bool pub_busy = false;  // a write is in progress

  StopToken halt;  // the worker threads' stop: set at exit, or by a failing worker
  std::atomic<uint64_t> version{0};
  std::atomic<uint64_t> iteration{0};
  std::atomic<double> last_env_steps_per_s{0};
  std::atomic<double> last_samples_per_s{0};
  uint64_t env_steps_total = 0;
  uint64_t first_iteration = 0;  // of this process (resumed: the checkpoint's)
  uint64_t steps_at_last = 0;    // env steps received at the previous iteration's end
  // Last: destroyed first, so the threads end before what they use.
  WorkerThreads workers{halt};
};

LearnerCore::Impl::Impl(const config::RunConfig& c, const LearnerOptions& o, uint64_t incarnation_id, LearnerPorts p)
    : cfg(c),
      options(o),
      ports(std::move(p)),
      run_id(c.run_id()),
      sync(c.learner().mode() == config::SYNC),
      lag(sync ? c.learner().sync_rounds_ahead() : c.learner().max_policy_lag()),
      checkpoint_dir(c.learner().checkpoint_dir().empty() ? c.run_dir() + "/checkpoints"
                                                          : c.learner().checkpoint_dir()),
      metrics_dir(LearnerMetricsDir(c)),
      incarnation(incarnation_id),
      counters(ports.counters) {
  task_ids = tasks::TrainingTaskIds(cfg);
  stabilization = StabilizationFromConfig(cfg.reward().stabilization());
  intrinsic = apt::MakeIntrinsicReward(cfg);

  std::optional<LoadedCheckpoint> resumed;
  if (options.resume) {
    auto loaded = LoadLatestCheckpoint(checkpoint_dir);
    if (loaded.ok()) {
      resumed = std::move(loaded.value());
    } else if (loaded.status().IsNotFound()) {
      Log()->warn("--resume: {}; starting from the prior", loaded.status().message());
    } else {
      throw std::runtime_error("--resume: " + loaded.status().ToString());
    }
  }
  if (resumed) {
    net = resumed->net;
    if (resumed->state.run_id != run_id) {
      Log()->warn("checkpoint {} was written by run '{}', resuming it as run '{}'", resumed->path,
                  resumed->state.run_id, run_id);
    }
  } else {
    net = LoadPrior(cfg);
  }
  const auto& pc = net->config();
  if (pc.height() != cfg.world().height() || pc.width() != cfg.world().width()) {
    throw std::runtime_error("policy frame size " + std::to_string(pc.height()) + "x" + std::to_string(pc.width()) +
                             " differs from world " + std::to_string(cfg.world().height()) + "x" +
                             std::to_string(cfg.world().width()));
  }
  trainer = std::make_unique<ppo::PpoTrainer>(net, cfg.learner().ppo());
  uint64_t start_version = 0, start_iteration = 0;
  if (resumed) {
    trainer->Load(resumed->path);
    start_version = resumed->state.policy_version;
    start_iteration = resumed->state.iteration;
    env_steps_total = resumed->state.env_steps;
    Log()->info("resumed {}: iteration {}, version {}, KL coefficient {:.5f}", resumed->path, start_iteration,
                start_version, trainer->kl_coefficient());
  }
  version = start_version;
  iteration = start_iteration;

  JoinerOptions jo;
  jo.join_deadline = FromSeconds(cfg.learner().join_deadline_s());
  jo.episode_deadline = FromSeconds(cfg.learner().episode_deadline_s());
  jo.max_policy_lag = lag;
  jo.max_pending_segments = cfg.learner().max_pending_segments();
  joiner = std::make_unique<Joiner>(jo, &counters);
  joiner->SetPolicyVersion(start_version);
  batch = std::make_unique<IterationBatch>(task_ids, !sync, &counters);
  Log()->info("learner: run '{}', {} training tasks, mode {}{}, {} iterations, incarnation {:016x}", run_id,
              task_ids.size(), sync ? "sync" : "async",
              sync ? (lag == 0 ? "" : " (rounds ahead " + std::to_string(lag) + ")")
                   : " (max_policy_lag " + std::to_string(lag) + ")",
              cfg.learner().iterations(), incarnation);
}

LearnerCore::Impl::~Impl() { StopWorkers(); }  // `workers` then joins them

void LearnerCore::Impl::StopWorkers() {
  halt.Request();
  {
    std::lock_guard<std::mutex> lock(pub_mu);
    pub_stop = true;
  }
  pub_cv.notify_all();
}

void LearnerCore::Impl::OnEmbedding(wire::TaskEmbedding&& e) {
  if (static_cast<int>(e.embedding.size()) != net->instruction_dim()) {
    counters.Add("ignored.bad_embedding");
    Log()->error("TaskEmbedding {} has {} dims, the policy expects {}", e.task_id, e.embedding.size(),
                 net->instruction_dim());
    return;
  }
  embeddings[e.task_id] = std::move(e.embedding);
}

void LearnerCore::Impl::OfferCompleted(Clock::time_point now) {
  for (JoinedEpisode& e : joiner->TakeEpisodes()) {
    if (!embeddings.count(e.task_id)) {
      counters.Add(DroppedCounter("no_embedding"), e.num_segments);
      continue;
    }
    const bool was_empty = batch->empty();
    batch->Offer(std::move(e), version.load(), lag);
    if (was_empty && !batch->empty()) batch_started = now;
  }
}

namespace {

// Takes what `source` has (the first Take waiting up to `wait`), in rounds
// of 32 up to 512 items, into `out`; a transport failure is logged and the
// loop goes on (the next round tries again).
template <typename T>
void TakeAvailable(Source<T>& source, std::chrono::nanoseconds wait, std::vector<T>* out) {
  for (int round = 0; round < 16; ++round) {
    auto n = source.Take([&](T&& item) { out->push_back(std::move(item)); }, round == 0 ? wait : wait.zero(), 32);
    if (!n.ok()) {
      Log()->warn("{}", n.status().ToString());
      return;
    }
    if (*n == 0) return;
  }
}

// The receive thread waits on the Reward source: a reward is what
// completes a join (its segment came first: the reward server scored it).
constexpr std::chrono::milliseconds kReceivePoll{20};

}  // namespace

void LearnerCore::Impl::ReceiveLoop() {
  std::vector<wire::TaskEmbedding> new_embeddings;
  std::vector<SegmentReward> new_rewards;
  std::vector<Segment> new_segments;
  while (!halt.requested()) {
    // Taken outside the lock (a Take may wait), handed over under it. The
    // embeddings after the wait: one that came before a reward is used with it.
    TakeAvailable(ports.rewards, kReceivePoll, &new_rewards);
    TakeAvailable(ports.embeddings, std::chrono::nanoseconds(0), &new_embeddings);
    TakeAvailable(ports.segments, std::chrono::nanoseconds(0), &new_segments);
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(mu);
    for (wire::TaskEmbedding& e : new_embeddings) OnEmbedding(std::move(e));
    for (SegmentReward& r : new_rewards) joiner->AddReward(std::move(r), now);
    for (Segment& s : new_segments) joiner->AddSegment(std::move(s), now);
    new_embeddings.clear();
    new_rewards.clear();
    new_segments.clear();
    joiner->Expire(now);
    OfferCompleted(now);
    if (batch->Complete() || !batch->empty()) batch_cv.notify_all();
  }
}

void LearnerCore::Impl::PublishLoop() {
  while (true) {
    std::optional<TensorBlob> model;
    std::optional<std::pair<uint64_t, TensorBlob>> weights;
    {
      std::unique_lock<std::mutex> lock(pub_mu);
      pub_cv.wait(lock, [&] { return pub_stop || pending_model || pending_weights; });
      if (pub_stop) return;
      model.swap(pending_model);
      weights.swap(pending_weights);
      pub_busy = true;
    }
    if (model) {
      // One copy of the blob into the message value (a few MB, once per
      // incarnation for the Model, per version for Weights).
      const wire::Model m{"policy", run_id, policy::PolicyConfigToText(net->config()), model->content_hash,
                          std::vector<uint8_t>(model->bytes.begin(), model->bytes.end())};
      const auto t0 = Clock::now();
      if (Status s = ports.models.Write(m, std::chrono::nanoseconds(0)); !s.ok()) {
        Log()->error("Model write failed: {}", s.ToString());
      } else {
        Log()->info("Model published ({:.1f} MB, hash {:016x}, {:.0f} ms)", model->bytes.size() / 1e6,
                    model->content_hash, 1e3 * Seconds(Clock::now() - t0));
      }
    }
    if (weights) {
      const wire::Weights w{"policy",
                            run_id,
                            weights->first,
                            incarnation,
                            weights->second.content_hash,
                            std::vector<uint8_t>(weights->second.bytes.begin(), weights->second.bytes.end())};
      if (Status s = ports.weights.Write(w, std::chrono::nanoseconds(0)); !s.ok()) {
        Log()->error("Weights v{} write failed: {}", w.version, s.ToString());
        counters.Add("weights_write_errors");
      } else {
        Log()->debug("Weights v{} published ({:.2f} MB)", w.version, weights->second.bytes.size() / 1e6);
      }
    }
    {
      std::lock_guard<std::mutex> lock(pub_mu);
      pub_busy = false;
    }
    pub_cv.notify_all();  // Finish waits for the queue to drain
  }
}

bool LearnerCore::Impl::SaveCheckpoint(const char* when) {
  CheckpointState st;
  st.run_id = run_id;
  st.iteration = iteration;
  st.policy_version = version;
  st.env_steps = env_steps_total;
  st.kl_coefficient = trainer->kl_coefficient();
  st.config_textproto = ConfigToText(cfg);
  try {
    const std::string path =
        WriteCheckpoint(checkpoint_dir, st, net, *trainer, static_cast<int>(cfg.learner().keep_checkpoints()));
    Log()->info("checkpoint {}{}", path, when);
    return true;
  } catch (const std::exception& e) {
    // A full disk or an I/O error: the previous checkpoint stays the latest
    // and the run goes on; the next iteration tries again.
    counters.Add("checkpoint.write_errors");
    Log()->error("checkpoint at iteration {}{} failed: {} (the previous one stays; retrying next iteration)",
                 iteration.load(), when, e.what());
    return false;
  }
}

void LearnerCore::Impl::QueueWeights(bool last) {
  std::map<std::string, std::string> meta = {{"version", std::to_string(version.load())}};
  if (last) meta[wire::kLastWeightsKey] = "1";
  TensorBlob blob = EncodeTensors(net->TrainableNamed(), meta);
  {
    std::lock_guard<std::mutex> lock(pub_mu);
    pending_weights = std::make_pair(version.load(), std::move(blob));
  }
  pub_cv.notify_all();
}

std::map<std::string, double> LearnerCore::Impl::CounterMetrics() {
  std::map<std::string, double> m;
  std::vector<std::string> reasons = AllDropReasons();
  reasons.push_back("no_embedding");
  uint64_t dropped = 0;
  for (const auto& r : reasons) {
    const uint64_t n = counters.Get(DroppedCounter(r));
    m["dropped/" + r] = static_cast<double>(n);
    dropped += n;
  }
  m["segments/received"] = static_cast<double>(counters.Get(kReceived));
  m["segments/used"] = static_cast<double>(counters.Get(kUsed));
  m["segments/dropped"] = static_cast<double>(dropped);
  m["segments/pending"] = static_cast<double>(joiner->PendingSegments() + batch->PendingSegments());
  m["segments/seq_gaps"] = static_cast<double>(counters.Get(kSeqGapCounter));
  m["segments/seq_before_first"] = static_cast<double>(counters.Get(kSeqBeforeFirstCounter));
  for (const char* name : {"ignored.duplicate_segment", "ignored.duplicate_reward", "ignored.late_reward",
                           "ignored.orphan_reward", "ignored.bad_reward", "ignored.bad_embedding"}) {
    std::string key = name;
    key[key.find('.')] = '/';
    m[key] = static_cast<double>(counters.Get(name));
  }
  return m;
}

std::optional<LearnerCore::Impl::Collected> LearnerCore::Impl::CollectEpisodes(Clock::time_point iter_start,
                                                                               double iteration_deadline) {
  Collected c;
  std::unique_lock<std::mutex> lock(mu);
  auto last_log = Clock::now();
  while (!Stopping()) {
    if (batch->Complete()) break;
    const auto now = Clock::now();
    if (batch_started && Seconds(now - *batch_started) > iteration_deadline) {
      c.partial = true;
      break;
    }
    if (Seconds(now - last_log) > 30 && batch->size() == 0) {
      // Nothing to train on yet: the deadline only runs from the first
      // episode (an iteration of zero episodes is no progress), so say
      // what is missing instead.
      last_log = now;
      Log()->warn(
          "iteration {}: no episode yet after {:.0f} s (pending segments {}, unjoined "
          "rewards {}): are the actors and reward servers of run '{}' up? "
          "(lift-monitor status)",
          iteration.load() + 1, Seconds(now - iter_start), joiner->PendingSegments(), joiner->unjoined_rewards(),
          run_id);
    } else if (Seconds(now - last_log) > 30) {
      last_log = now;
      Log()->info(
          "iteration {}: {}/{} episodes (pending segments {}, unjoined rewards {}), "
          "waiting (deadline {:.0f} s after the first episode)",
          iteration.load() + 1, batch->size(), batch->num_tasks(), joiner->PendingSegments(),
          joiner->unjoined_rewards(), iteration_deadline);
    }
    if (PrepareOneAhead(lock)) continue;
    batch_cv.wait_for(lock, std::chrono::milliseconds(200));
  }
  if (Stopping()) return std::nullopt;
  c.joined = batch->TakeAndMarkUsed();
  batch_started.reset();
  for (const auto& e : c.joined) c.instructions[e.task_id] = embeddings[e.task_id];
  lock.unlock();
  c.joined_at = Clock::now();
  if (c.partial) {
    counters.Add("iterations.partial");
    Log()->warn("iteration {}: deadline passed with {}/{} episodes; training on those", iteration.load() + 1,
                c.joined.size(), task_ids.size());
  }
  return c;
}

bool LearnerCore::Impl::PrepareOneAhead(std::unique_lock<std::mutex>& lock) {
  if (!cfg.learner().prepare_ahead()) return false;
  for (const std::string& task : batch->task_ids()) {
    const JoinedEpisode* held = batch->Held(task);
    if (held == nullptr) continue;
    if (auto it = prepared_ahead.find(task); it != prepared_ahead.end() && it->second.key == held->key) continue;
    // A copy: in ASYNC mode the receive thread may replace the held episode.
    JoinedEpisode copy = *held;
    const std::vector<float> instruction = embeddings[task];
    lock.unlock();
    const auto start = Clock::now();
    Ahead ahead{copy.key, nullptr};
    try {
      ahead.prepared = trainer->PrepareEpisode(MakePpoEpisode(std::move(copy), instruction, stabilization),
                                               static_cast<int>(cfg.torch_threads()));
    } catch (const std::invalid_argument&) {
      // BuildPpoBatch drops the episode and says why.
    }
    prepare_ahead_s += Seconds(Clock::now() - start);
    lock.lock();
    prepared_ahead[task] = std::move(ahead);
    return true;
  }
  return false;
}

LearnerCore::Impl::Built LearnerCore::Impl::BuildPpoBatch(Collected& collected, uint64_t v) {
  Built b;
  b.episodes.reserve(collected.joined.size());
  for (JoinedEpisode& e : collected.joined) {
    const double episode_lag = static_cast<double>(v - std::min(v, e.policy_version));
    b.lag_sum += episode_lag;
    b.lag_max = std::max(b.lag_max, episode_lag);
    const std::string task = e.task_id;
    ppo::PreparedEpisodePtr prepared;
    if (auto it = prepared_ahead.find(task); it != prepared_ahead.end() && it->second.key == e.key) {
      prepared = it->second.prepared;
    }
    ppo::Episode p = MakePpoEpisode(std::move(e), collected.instructions[task], stabilization);
    // The arrival checks saw each segment; this sees the whole episode
    // (lengths, instruction width, finite values). One bad episode is
    // dropped and counted, never the end of the run.
    if (Status s = ppo::ValidateEpisode(p, net->instruction_dim(), static_cast<int>(net->config().height()),
                                        static_cast<int>(net->config().width()));
        !s.ok()) {
      counters.Add("ppo.invalid_episodes");
      Log()->warn("iteration {}: an episode of task {} dropped before PPO: {}", iteration.load() + 1, p.task_id,
                  s.message());
      continue;
    }
    b.episodes.push_back(std::move(p));
    b.prepared.push_back(std::move(prepared));
  }
  prepared_ahead.clear();
  if (intrinsic) intrinsic->Relabel(&b.episodes);
  // Does "earned stabilized reward" agree with "the simulator says
  // success"? Per setup; a diagnostic of the reward, never a reward.
  b.agreement.resize(world::kNumSetups);
  for (const ppo::Episode& p : b.episodes) {
    if (auto start = tasks::ParseTaskId(p.task_id); start.ok()) {
      b.agreement[static_cast<size_t>(start->setup)].Add(reward::EarnsReward(p.rewards), p.success);
    }
  }
  for (const reward::Agreement& a : b.agreement) b.agreement_all.Merge(a);
  for (const ppo::Episode& p : b.episodes) {
    for (float r : p.raw_rewards) b.raw_sum += r;
    double ret = 0;
    for (float r : p.rewards) ret += r;
    b.return_sum += ret;
    b.length_sum += p.length();
    b.steps += p.length();
    b.successes += p.success ? 1 : 0;
  }
  b.built_at = Clock::now();
  return b;
}

ppo::UpdateStats LearnerCore::Impl::UpdatePolicy(const Built& built) {
  const std::vector<ppo::Episode>& episodes = built.episodes;
  SetState("training iteration " + std::to_string(iteration.load() + 1));
  ppo::UpdateStats stats;
  if (!episodes.empty()) {
    stats = trainer->Update(episodes, built.prepared);
    if (stats.rolled_back) {
      // The parameters are the previous version's again: publishing them
      // as the next version keeps SYNC actors going, and nothing
      // non-finite ever acts or reaches a checkpoint.
      counters.Add("ppo.rolled_back");
      Log()->error("iteration {}: the update left non-finite parameters; rolled back", iteration.load() + 1);
    }
  } else {
    // Nothing valid to learn from: publish the same parameters as the
    // next version so SYNC actors start the next round.
    counters.Add("iterations.skipped_update");
    Log()->warn("iteration {}: no valid episode; update skipped", iteration.load() + 1);
  }
  SetState("running");
  return stats;
}

std::map<std::string, double> LearnerCore::Impl::IterationMetrics(const Built& b, bool partial,
                                                                  const ppo::UpdateStats& stats,
                                                                  const IterationTimes& t,
                                                                  std::map<std::string, double> m) {
  m["policy_version"] = static_cast<double>(version.load());
  m["reward/raw_mean"] = b.PerStep(b.raw_sum);
  if (intrinsic) {
    const apt::RelabelStats& a = intrinsic->last_stats();
    m["apt/mean_reward"] = a.mean_reward;
    m["apt/mean_distance"] = a.mean_distance;
    m["apt/running_mean"] = a.running_mean;
    m["apt/buffer"] = static_cast<double>(a.buffer);
    m["apt/seconds"] = a.seconds;
  }
  m["reward/stabilized_mean"] = b.PerStep(b.return_sum);
  m["reward/stabilized_return"] = b.PerEpisode(b.return_sum);
  m["episode/length"] = b.PerEpisode(b.length_sum);
  m["episode/count"] = static_cast<double>(b.episodes.size());
  m["episode/partial_batch"] = partial ? 1 : 0;
  m["success/train"] = b.PerEpisode(b.successes);
  const reward::Agreement& agreement_all = b.agreement_all;
  for (int sidx = 0; sidx < world::kNumSetups; ++sidx) {
    const reward::Agreement& a = b.agreement[static_cast<size_t>(sidx)];
    const std::string prefix = "reward_agreement/" + world::SetupNames()[static_cast<size_t>(sidx)];
    m[prefix + "/recall"] = a.recall();
    m[prefix + "/precision"] = a.precision();
  }
  m["reward_agreement/recall"] = agreement_all.recall();
  m["reward_agreement/precision"] = agreement_all.precision();
  m["reward_agreement/rewarded_successes"] = agreement_all.rewarded_successes;
  m["reward_agreement/successes"] = agreement_all.successes();
  m["reward_agreement/rewarded"] = agreement_all.rewarded();
  m["ppo/policy_loss"] = stats.policy_loss;
  m["ppo/value_loss"] = stats.value_loss;
  m["ppo/kl_old"] = stats.kl_old;
  m["ppo/kl_prior"] = stats.kl_prior;
  m["ppo/clip_fraction"] = stats.clip_fraction;
  m["ppo/behaviour_weight"] = stats.behaviour_weight;
  m["ppo/behaviour_weight_truncated"] = stats.behaviour_weight_truncated;
  m["ppo/entropy"] = stats.entropy;
  m["ppo/kl_coefficient"] = stats.kl_coefficient;
  m["ppo/explained_variance"] = stats.explained_variance;
  m["ppo/no_reward"] = stats.no_reward ? 1.0 : 0.0;
  m["ppo/epochs"] = stats.epochs;
  m["ppo/minibatches"] = stats.minibatches;
  m["ppo/early_stopped"] = stats.early_stopped ? 1 : 0;
  m["ppo/rolled_back"] = stats.rolled_back ? 1 : 0;
  m["policy_lag/mean"] = b.PerEpisode(b.lag_sum);
  m["policy_lag/max"] = b.lag_max;
  m["throughput/env_steps_per_s"] = t.env_rate;
  m["throughput/learner_samples_per_s"] = t.samples_rate;
  m["throughput/update_seconds"] = stats.seconds;
  m["throughput/iteration_seconds"] = t.iteration_s;
  m["time/wait_episodes_s"] = t.wait_s;
  m["time/batch_s"] = t.batch_s;
  m["time/ppo_prepare_s"] = t.prepare_s;
  m["time/ppo_prepare_ahead_s"] = t.prepare_ahead_s;
  m["ppo/prepared_ahead"] = stats.prepared_ahead;
  m["time/ppo_epochs_s"] = t.epochs_s;
  m["time/other_s"] = t.other_s;
  m["time_share/wait_episodes"] = t.wait_s / t.total_s();
  m["time_share/batch"] = t.batch_s / t.total_s();
  m["time_share/ppo_prepare"] = t.prepare_s / t.total_s();
  m["time_share/ppo_epochs"] = t.epochs_s / t.total_s();
  m["time_share/other"] = t.other_s / t.total_s();
  m["env_steps/total"] = static_cast<double>(env_steps_total);
  return m;
}

void LearnerCore::Impl::Start(MetricsWriter& metrics) {
  MakeDirs(checkpoint_dir);
  // Resumed (or restarted) at the checkpoint's iteration: the rows of the
  // iterations this run re-does go, so no step appears twice in the CSV.
  if (const int dropped = metrics.DropRowsAfter(static_cast<int64_t>(iteration.load())); dropped > 0) {
    Log()->info("metrics: dropped {} CSV rows after iteration {} (re-done from the checkpoint)", dropped,
                iteration.load());
  }
  {
    std::lock_guard<std::mutex> lock(pub_mu);
    pending_model = EncodeTensors(net->FrozenNamed(), {{"kind", "lift.policy.prior"}});
  }
  workers.Spawn("publish", [this] { PublishLoop(); });
  if (ports.wait_for_actors && !ports.wait_for_actors(FromSeconds(cfg.learner().weights_match_wait_s()))) {
    Log()->info("no actor matched yet; Model and Weights wait for them (transient-local)");
  }
  // A learner resumed with nothing left to do publishes its last version as such.
  QueueWeights(iteration >= cfg.learner().iterations());
  workers.Spawn("receive", [this] { ReceiveLoop(); });
  SetState("running");
  first_iteration = iteration;
  const int prepare_threads = PrepareThreads(cfg);
  // The epochs' own kernels on torch_threads; their GEMMs on as many BLAS
  // threads as the preparation gets (the cores the actors leave the learner
  // in this mode): measured faster than one (docs/benchmarks.md, session 13).
  trainer->SetPhaseThreads(prepare_threads, static_cast<int>(cfg.torch_threads()), prepare_threads);
  Log()->info(
      "PPO threads: preparation {} (learner.prepare_threads {}, mode {}), epochs {} (torch_threads) with {} BLAS "
      "threads",
      prepare_threads, cfg.learner().prepare_threads(), sync ? "SYNC" : "ASYNC", cfg.torch_threads(), prepare_threads);
  std::lock_guard<std::mutex> lock(mu);
  steps_at_last = counters.Get("env_steps.received");
}

std::map<std::string, double> LearnerCore::Impl::AdvanceVersion(uint64_t from_version, const Built& built,
                                                                uint64_t* steps_received) {
  std::map<std::string, double> counts;
  {
    std::lock_guard<std::mutex> lock(mu);
    version = from_version + 1;
    joiner->SetPolicyVersion(version);
    batch->DropStale(version, lag);
    counts = CounterMetrics();
    *steps_received = counters.Get("env_steps.received");
  }
  QueueWeights(iteration + 1 >= cfg.learner().iterations() || StopAfterReached(iteration + 1));
  ++iteration;
  env_steps_total += static_cast<uint64_t>(built.steps);
  return counts;
}

// Where the iteration's wall time went: waiting for the episodes (the actors
// acting and the reward servers scoring; in SYNC mode the learner idles but
// for preparing ahead), building the batch (stabilization), the PPO
// preparation (frame features, prior pass), the PPO epochs, and the rest
// (new version, weights queued for the publish thread).
LearnerCore::Impl::IterationTimes LearnerCore::Impl::MeasureTimes(Clock::time_point iter_start, Clock::time_point now,
                                                                  const Collected& collected, const Built& built,
                                                                  Clock::time_point updated_at,
                                                                  const ppo::UpdateStats& stats, uint64_t env_steps) {
  IterationTimes t;
  t.iteration_s = Seconds(now - iter_start);
  t.wait_s = Seconds(collected.joined_at - iter_start);
  t.batch_s = Seconds(built.built_at - collected.joined_at);
  t.prepare_s = stats.encode_seconds;
  t.prepare_ahead_s = prepare_ahead_s;
  prepare_ahead_s = 0;
  t.epochs_s = std::max(0.0, Seconds(updated_at - built.built_at) - t.prepare_s);
  t.other_s = std::max(0.0, t.iteration_s - t.wait_s - t.batch_s - t.prepare_s - t.epochs_s);
  t.env_rate = static_cast<double>(env_steps - steps_at_last) / std::max(1e-9, t.iteration_s);
  t.samples_rate = stats.seconds > 0 ? stats.samples / stats.seconds : 0;
  steps_at_last = env_steps;
  last_env_steps_per_s = t.env_rate;
  last_samples_per_s = t.samples_rate;
  return t;
}

void LearnerCore::Impl::LogProgress(const Built& built, const ppo::UpdateStats& stats, const IterationTimes& times,
                                    double per_iter, uint64_t total) {
  const reward::Agreement& agreement = built.agreement_all;
  Log()->info(
      "iteration {}/{} v{} | env steps/s {:.1f} | reward raw {:.3f} stabilized return {:.4f} | "
      "success (train) {:.2f} | rewarded {}/{} successes, {} failures | kl prior {:.4f} "
      "old {:.4f} | {} eps {:.1f}s (wait {:.0f}% [prep ahead {:.0f}%] batch {:.0f}% prep {:.0f}% epochs "
      "{:.0f}%) | ETA {}",
      iteration.load(), total, version.load(), times.env_rate, built.PerStep(built.raw_sum),
      built.PerEpisode(built.return_sum), built.PerEpisode(built.successes), agreement.rewarded_successes,
      agreement.successes(), agreement.rewarded_failures, stats.kl_prior, stats.kl_old, built.episodes.size(),
      times.iteration_s, 100 * times.wait_s / times.total_s(), 100 * times.prepare_ahead_s / times.total_s(),
      100 * times.batch_s / times.total_s(), 100 * times.prepare_s / times.total_s(),
      100 * times.epochs_s / times.total_s(), FormatDuration(per_iter * static_cast<double>(total - iteration)));
}

void LearnerCore::Impl::Finish(const LearningSummary& learning, uint64_t last_checkpoint) {
  if (iteration != last_checkpoint) SaveCheckpoint(" (at exit)");
  Log()->info("{}", learning.ToString());
  // Final accounting line (the end-to-end test reads the metrics CSV).
  {
    std::lock_guard<std::mutex> lock(mu);
    auto c = CounterMetrics();
    Log()->info(
        "segments: received {:.0f} used {:.0f} dropped {:.0f} pending {:.0f} | sequence gaps {:.0f} "
        "before first {:.0f}",
        c["segments/received"], c["segments/used"], c["segments/dropped"], c["segments/pending"],
        c["segments/seq_gaps"], c["segments/seq_before_first"]);
    for (const auto& [name, value] : c) {
      if (name.rfind("dropped/", 0) == 0 && value > 0) Log()->info("  {} {:.0f}", name, value);
    }
  }
  // Let the last Weights reach the sink before the transport goes away.
  {
    std::unique_lock<std::mutex> lock(pub_mu);
    pub_cv.wait_for(lock, std::chrono::seconds(5), [&] { return !pending_weights && !pending_model && !pub_busy; });
  }
  if (ports.flush) ports.flush();
  StopWorkers();
  workers.Join();  // rethrows a worker's failure: the exit code says it
}

LearnerResult LearnerCore::Impl::Run(const StopToken& stop_token) {
  stop = &stop_token;
  MetricsWriter metrics(metrics_dir, "learner");
  Start(metrics);
  const uint64_t total = cfg.learner().iterations();
  const auto run_start = Clock::now();
  LearningSummary learning(first_iteration + 1);
  const double iteration_deadline = cfg.learner().iteration_deadline_s();
  uint64_t last_checkpoint = iteration;
  bool checkpoint_due = false;  // the last write failed
  auto iter_start = Clock::now();
  while (iteration < total && !Stopping()) {
    std::optional<Collected> collected = CollectEpisodes(iter_start, iteration_deadline);
    if (!collected) break;
    const uint64_t v = version;
    const Built built = BuildPpoBatch(*collected, v);
    const ppo::UpdateStats stats = UpdatePolicy(built);
    const auto updated_at = Clock::now();
    uint64_t steps_received = 0;
    std::map<std::string, double> counts = AdvanceVersion(v, built, &steps_received);

    const auto now = Clock::now();
    const IterationTimes times = MeasureTimes(iter_start, now, *collected, built, updated_at, stats, steps_received);
    iter_start = now;
    metrics.Write(static_cast<int64_t>(iteration.load()),
                  IterationMetrics(built, collected->partial, stats, times, std::move(counts)));
    const reward::Agreement& agreement = built.agreement_all;
    learning.Add({built.PerStep(built.raw_sum), built.PerEpisode(built.return_sum), built.PerEpisode(built.successes),
                  agreement.rewarded_successes, agreement.successes(), agreement.rewarded()});
    LogProgress(built, stats, times, Seconds(now - run_start) / static_cast<double>(iteration - first_iteration),
                total);

    // A failed checkpoint write is retried at the next iteration.
    const uint32_t every = cfg.learner().checkpoint_every();
    if ((every > 0 && iteration % every == 0) || iteration == total || checkpoint_due) {
      checkpoint_due = !SaveCheckpoint("");
      if (!checkpoint_due) last_checkpoint = iteration;
    }
    if (StopAfterReached(iteration)) {
      Log()->info("learner.stop_after = {} reached", cfg.learner().stop_after());
      break;
    }
  }
  Finish(learning, last_checkpoint);
  return {iteration.load(), version.load()};
}

LearnerCore::LearnerCore(const config::RunConfig& cfg, const LearnerOptions& options, uint64_t incarnation,
                         LearnerPorts ports)
    : impl_(std::make_unique<Impl>(cfg, options, incarnation, std::move(ports))) {}
LearnerCore::~LearnerCore() = default;
LearnerResult LearnerCore::Run(const StopToken& stop) { return impl_->Run(stop); }
uint64_t LearnerCore::policy_version() const { return impl_->version.load(); }

std::map<std::string, double> LearnerCore::StatusValues() const {
  std::map<std::string, double> v;
  v["iteration"] = static_cast<double>(impl_->iteration.load());
  v["env_steps_per_s"] = impl_->last_env_steps_per_s.load();
  v["samples_per_s"] = impl_->last_samples_per_s.load();
  std::lock_guard<std::mutex> lock(impl_->mu);
  v["batch_episodes"] = static_cast<double>(impl_->batch->size());
  v["pending_segments"] = static_cast<double>(impl_->joiner->PendingSegments());
  return v;
}

}  // namespace lift::learner
