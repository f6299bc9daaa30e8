#include "lift/actors/actor_core.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <torch/torch.h>

#include "lift/actors/segments.h"
#include "lift/actors/task_scheduler.h"
#include "lift/bridge/bridge.h"
#include "lift/common/config.h"
#include "lift/common/logging.h"
#include "lift/common/tensor_blob.h"
#include "lift/common/time.h"
#include "lift/policy/policy.h"
#include "lift/policy/rollout.h"
#include "lift/tasks/tasks.h"
#include "lift/world/world.h"

namespace lift::actors {

namespace {

using Clock = std::chrono::steady_clock;

uint64_t Mix(uint64_t a, uint64_t b) {
  uint64_t x = a ^ (b + 0x9e3779b97f4a7c15ULL + (a << 6) + (a >> 2));
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  return x;
}

world::WorldOptions ActorWorldOptions(const config::RunConfig& c) {
  world::WorldOptions wo;
  wo.height = static_cast<int>(c.world().height());
  wo.width = static_cast<int>(c.world().width());
  wo.max_steps = static_cast<int>(c.world().max_steps());
  if (Status s = wo.Validate(); !s.ok()) throw std::invalid_argument("world: " + s.message());
  return wo;
}

// The actor's K environments: the embedded worlds, or the environment
// bridge when actor.bridge is set.
std::unique_ptr<world::Environments> ActorEnvironments(const config::RunConfig& c, int num_envs, Counters* counters) {
  const world::WorldOptions wo = ActorWorldOptions(c);
  if (!c.actor().has_bridge()) return std::make_unique<world::EmbeddedEnvironments>(num_envs, wo);
  const config::BridgeConfig& b = c.actor().bridge();
  bridge::BridgeOptions o;
  o.command = b.command();
  o.socket = b.socket();
  o.timeout_s = b.timeout_s();
  o.start_timeout_s = b.start_timeout_s();
  o.max_restarts = static_cast<int>(b.max_restarts());
  o.num_envs = num_envs;
  o.height = wo.height;
  o.width = wo.width;
  o.max_steps = wo.max_steps;
  return std::make_unique<bridge::BridgeEnvironments>(o, counters);
}

struct TaskInfo {
  world::StartState start;
  std::string task_id;
  std::string instruction;           // from Task
  std::vector<float> embedding;      // from TaskEmbedding
  std::string embedded_instruction;  // the text the embedding is of
};

}  // namespace

struct ActorCore::Impl {
  Impl(const config::RunConfig& c, uint32_t id, uint64_t incarnation, ActorPorts ports, StopToken& stop_token);
  ActorStats Run();

  // Source polling (never blocks longer than `timeout`).
  void PollTasks(std::chrono::nanoseconds timeout);
  bool PollModel(std::chrono::nanoseconds timeout);    // true when a new model was installed
  bool PollWeights(std::chrono::nanoseconds timeout);  // true when new weights arrived (pending)
  void ApplyPendingWeights();
  template <typename Ready>
  // True once ready; false when a stop was requested first (the caller
  // returns: a signal while waiting is a clean stop, not an error).
  bool WaitFor(const std::string& what, Ready ready, const std::function<void()>& poll);

  void PublishScene(const world::SceneDescription& d, const TaskInfo& task);
  void StartEpisode(int k, int task);
  void Publish(SegmentData s, const world::Counters& counters);
  void StepAll();
  bool AllIdle() const { return rollout.num_active() == 0; }
  void RebuildPolicy();

  StopToken& stop;
  config::RunConfig cfg;
  uint32_t actor_id;
  std::string run_id;
  bool sync;
  // SYNC: rounds this actor may act beyond its newest version
  // (learner.sync_rounds_ahead; the scheduler's credits enforce it).
  uint32_t rounds_ahead;
  int num_envs;
  int window;
  uint64_t incarnation;
  ActorPorts ports;
  Counters& counters;

  std::vector<TaskInfo> tasks;            // this actor's share
  std::map<std::string, int> task_index;  // task_id -> index
  // The K worlds and the acting policy (no net until the first Model).
  policy::BatchedRollout rollout;
  std::vector<SegmentBuilder> builders;  // one per env
  std::vector<int> env_task;             // the task each env's episode runs
  std::unique_ptr<TaskScheduler> scheduler;

  // Model and weights.
  uint64_t model_hash = 0;
  std::string model_architecture;
  NamedTensors model_frozen;
  bool model_changed = false;
  std::optional<policy::PolicyNet> net;
  uint64_t version = 0;
  uint64_t learner_incarnation = 0;
  bool have_weights = false;
  // Newest Weights received but not applied yet.
  std::optional<NamedTensors> pending_weights;
  uint64_t pending_version = 0;
  uint64_t pending_incarnation = 0;
  uint64_t round_version = 0;    // sync: version of the current round
  bool version_is_last = false;  // the applied Weights are the learner's last
  bool pending_is_last = false;
  uint64_t round_incarnation = 0;

  uint64_t next_episode_id = 0;
  uint64_t step_counter = 0;
  std::atomic<int64_t> env_steps{0};
  std::atomic<int64_t> episodes{0};
  std::atomic<int64_t> written{0};
  std::atomic<int64_t> dropped{0};
  std::atomic<uint64_t> status_version{0};
  std::atomic<double> steps_per_s{0};
};

ActorCore::Impl::Impl(const config::RunConfig& c, uint32_t id, uint64_t incarnation_in, ActorPorts ports_in,
                      StopToken& stop_token)
    : stop(stop_token),
      cfg(c),
      actor_id(id),
      run_id(c.run_id()),
      sync(c.learner().mode() == config::SYNC),
      rounds_ahead(sync ? c.learner().sync_rounds_ahead() : 0),
      num_envs(static_cast<int>(c.actor().envs_per_actor())),
      window(static_cast<int>(c.reward().window())),
      incarnation(incarnation_in),
      ports(std::move(ports_in)),
      counters(ports.counters),
      rollout(policy::PolicyNet(nullptr), {num_envs, ActorWorldOptions(c), /*sample=*/true},
              ActorEnvironments(c, num_envs, &ports.counters)) {
  if (id >= c.num_actors()) {
    throw std::invalid_argument("--id " + std::to_string(id) + " must be below num_actors " +
                                std::to_string(c.num_actors()));
  }
  const auto starts = tasks::TrainingStartStates(c);
  for (size_t j : ActorShare(starts.size(), id, c.num_actors())) {
    TaskInfo t;
    t.start = starts[j];
    t.task_id = tasks::TaskId(starts[j]);
    task_index[t.task_id] = static_cast<int>(tasks.size());
    tasks.push_back(std::move(t));
  }
  if (tasks.empty()) {
    throw std::invalid_argument("actor " + std::to_string(id) +
                                " has no start states: " + std::to_string(starts.size()) + " start states for " +
                                std::to_string(c.num_actors()) + " actors");
  }
  const world::Environments& envs = rollout.environments();
  for (int k = 0; k < num_envs; ++k) {
    builders.emplace_back(static_cast<uint32_t>(k), envs.height(), envs.width(), window,
                          static_cast<int>(c.actor().segment_steps()));
  }
  env_task.assign(static_cast<size_t>(num_envs), -1);
  scheduler = std::make_unique<TaskScheduler>(tasks.size(), sync, rounds_ahead);
  Log()->info("actor {} of {}: {} {} envs, {} start states ({}), shard {}, mode {}, incarnation {:016x}", id,
              c.num_actors(), num_envs, envs.Name(), tasks.size(), tasks.front().task_id,
              id % std::max(1u, c.reward_shards()), sync ? "sync" : "async", incarnation);
}

void ActorCore::Impl::PollTasks(std::chrono::nanoseconds timeout) {
  auto on_task = [&](wire::Task&& t) {
    if (t.run_id != run_id) return counters.Add("dropped.wrong_run");
    auto it = task_index.find(t.task_id);
    if (it == task_index.end()) return;  // another actor's task
    TaskInfo& info = tasks[static_cast<size_t>(it->second)];
    if (t.instruction != info.instruction) {
      Log()->info("task {}: \"{}\" (revision {}, {})", info.task_id, t.instruction, t.revision, t.backend);
      info.instruction = t.instruction;
    }
  };
  if (auto r = ports.tasks.Take(on_task, timeout, 64); !r.ok()) {
    Log()->warn("{}", r.status().ToString());
  }
  auto on_embedding = [&](wire::TaskEmbedding&& e) {
    auto it = task_index.find(e.task_id);
    if (it == task_index.end()) return;
    TaskInfo& info = tasks[static_cast<size_t>(it->second)];
    info.embedding = std::move(e.embedding);
    info.embedded_instruction = std::move(e.instruction);
  };
  if (auto r = ports.embeddings.Take(on_embedding, timeout, 64); !r.ok()) {
    Log()->warn("{}", r.status().ToString());
  }
}

bool ActorCore::Impl::PollModel(std::chrono::nanoseconds timeout) {
  bool changed = false;
  auto on_model = [&](wire::Model&& m) {
    if (m.run_id != run_id) return counters.Add("dropped.wrong_run");
    if (m.content_hash == model_hash && net) return;  // the model already running
    auto frozen = DecodeTensors(m.blob.data(), m.blob.size());
    if (!frozen.ok()) {
      Log()->error("Model sample rejected: {}", frozen.status().ToString());
      counters.Add("dropped.bad_model");
      return;
    }
    model_architecture = m.architecture;
    model_frozen = std::move(frozen.value());
    model_hash = m.content_hash;
    changed = true;
  };
  if (auto r = ports.models.Take(on_model, timeout, 4); !r.ok()) {
    Log()->warn("{}", r.status().ToString());
  }
  if (changed) RebuildPolicy();
  return changed;
}

void ActorCore::Impl::RebuildPolicy() {
  auto built = policy::BuildFromPrior(model_architecture, model_frozen);
  if (!built.ok()) throw std::runtime_error("Model sample unusable: " + built.status().ToString());
  net = built.value();
  (*net)->eval();
  const auto& pc = (*net)->config();
  // A Model sample of another frame size is a runtime fault of the run (exit
  // 1), not a configuration error: checked here before the rollout would.
  const world::Environments& w = rollout.environments();
  if (static_cast<int>(pc.height()) != w.height() || static_cast<int>(pc.width()) != w.width()) {
    throw std::runtime_error("Model frame size " + std::to_string(pc.height()) + "x" + std::to_string(pc.width()) +
                             " differs from world size " + std::to_string(w.height()) + "x" +
                             std::to_string(w.width()));
  }
  // Episodes in flight ran another network: every env goes idle and starts again.
  rollout.SetNet(*net);
  have_weights = false;  // trainable parameters must come from a Weights sample
  Log()->info("model {:016x}: {}", model_hash, pc.ShortDebugString());
}

bool ActorCore::Impl::PollWeights(std::chrono::nanoseconds timeout) {
  bool got = false;
  auto on_weights = [&](wire::Weights&& w) {
    if (w.run_id != run_id) return counters.Add("dropped.wrong_run");
    // Header fields first: only a newer version is worth decoding.
    const bool new_learner = w.learner_incarnation != learner_incarnation;
    if (!new_learner && have_weights && w.version <= version) return;
    if (pending_weights && w.learner_incarnation == pending_incarnation && w.version <= pending_version) {
      return;
    }
    std::map<std::string, std::string> meta;
    auto tensors = DecodeTensors(w.blob.data(), w.blob.size(), &meta);
    if (!tensors.ok()) {
      Log()->error("Weights v{} rejected: {}", w.version, tensors.status().ToString());
      counters.Add("dropped.bad_weights");
      return;
    }
    pending_weights = std::move(tensors.value());
    pending_version = w.version;
    pending_is_last = meta.count(wire::kLastWeightsKey) > 0;
    pending_incarnation = w.learner_incarnation;
    got = true;
  };
  if (auto r = ports.weights.Take(on_weights, timeout, 4); !r.ok()) {
    Log()->warn("{}", r.status().ToString());
  }
  return got;
}

void ActorCore::Impl::ApplyPendingWeights() {
  if (!pending_weights || !net) return;
  if (Status s = (*net)->LoadTrainable(*pending_weights); !s.ok()) {
    Log()->error("Weights v{} do not fit the model: {}", pending_version, s.ToString());
    counters.Add("dropped.bad_weights");
    pending_weights.reset();
    return;
  }
  if (pending_incarnation != learner_incarnation && learner_incarnation != 0) {
    Log()->warn("new learner incarnation {:016x} at version {} (was {} of {:016x})", pending_incarnation,
                pending_version, version, learner_incarnation);
  }
  version = pending_version;
  version_is_last = pending_is_last;
  if (version_is_last && sync) Log()->info("v{} is the learner's last version: no more rounds", version);
  learner_incarnation = pending_incarnation;
  status_version = version;
  have_weights = true;
  pending_weights.reset();
  Log()->debug("weights v{} applied", version);
}

template <typename Ready>
bool ActorCore::Impl::WaitFor(const std::string& what, Ready ready, const std::function<void()>& poll) {
  const auto start = Clock::now();
  const double deadline = cfg.dds().startup_deadline_s();
  auto last_log = start;
  ports.set_state("waiting for " + what);
  Log()->info("waiting for {} (deadline {:.0f} s)", what, deadline);
  while (!ready()) {
    if (stop.requested()) return false;
    if (Seconds(Clock::now() - start) > deadline) {
      const bool from_reward = what.find("Task") != std::string::npos;
      throw std::runtime_error(fmt::format("no {} within dds.startup_deadline_s = {:.0f} s (is the {} of run '{}' up?)",
                                           what, deadline, from_reward ? "proposer / reward server" : "learner",
                                           run_id));
    }
    poll();
    if (Seconds(Clock::now() - last_log) > 10) {
      last_log = Clock::now();
      Log()->info("still waiting for {} ({:.0f} s)", what, Seconds(last_log - start));
    }
  }
  return true;
}

void ActorCore::Impl::PublishScene(const world::SceneDescription& d, const TaskInfo& task) {
  wire::Scene s;
  s.start_state = task.task_id;
  s.run_id = run_id;
  s.setup = world::SetupName(task.start.setup);
  s.world_seed = task.start.world_seed;
  s.blocks_seen.assign(d.blocks_seen.begin(), d.blocks_seen.end());  // the first 64 travel
  s.entities_faced.assign(d.entities_faced.begin(), d.entities_faced.end());
  s.item_in_hand = d.item_in_hand;
  s.actor_id = actor_id;
  s.incarnation = incarnation;
  if (Status st = ports.scenes.Write(s, std::chrono::nanoseconds(0)); !st.ok()) {
    Log()->warn("Scene {}: {}", task.task_id, st.ToString());
    counters.Add("dropped.scene_write");
  }
}

void ActorCore::Impl::StartEpisode(int k, int task) {
  const TaskInfo& info = tasks[static_cast<size_t>(task)];
  const uint64_t episode_id = next_episode_id++;
  const uint64_t episode_seed = Mix(Mix(cfg.seed(), actor_id), Mix(incarnation, episode_id));
  rollout.Begin(k, info.start.setup, info.start.world_seed, episode_seed, info.embedding);
  builders[static_cast<size_t>(k)].BeginEpisode(episode_id, info.task_id, rollout.frame(k));
  env_task[static_cast<size_t>(k)] = task;
  PublishScene(rollout.environments().scene(k), info);
}

void ActorCore::Impl::Publish(SegmentData s, const world::Counters& world_counters) {
  s.actor_id = actor_id;
  s.run_id = run_id;
  s.incarnation = incarnation;
  s.success_counters = world_counters.Flatten();
  const Status st = ports.trajectories.Write(s, FromSeconds(cfg.actor().write_deadline_s()));
  if (st.ok()) {
    ++written;
    return;
  }
  ++dropped;
  counters.Add(st.IsTimeout() ? "dropped.write_timeout" : "dropped.write_error");
  Log()->warn("segment {} of episode {} not written: {}", s.segment_index, s.episode_id, st.ToString());
}

void ActorCore::Impl::StepAll() {
  const uint64_t seed = Mix(Mix(cfg.seed(), 0xac7042ULL + actor_id), Mix(incarnation, step_counter++));
  const std::vector<policy::EnvStep>& steps = rollout.Step(seed);
  bool any_ended = false;
  for (int k = 0; k < num_envs; ++k) {
    const policy::EnvStep& s = steps[k];
    if (s.failed) {
      // The environment lost the episode (bridge.* says why): what was
      // written of it becomes a gap at the learner; its task runs again.
      builders[k].AbandonEpisode();
      counters.Add("dropped.lost_episode");
      scheduler->Retry(static_cast<size_t>(env_task[k]));
      continue;
    }
    if (!s.stepped) continue;
    for (auto& segment : builders[k].Step(s.action, s.log_prob, s.value, version, s.done_flag(), rollout.frame(k))) {
      Publish(std::move(segment), rollout.counters(k));
    }
    ++env_steps;
    any_ended |= s.ended();
  }
  if (!any_ended) return;
  // Final segments after every step segment, with V(s_L) of truncated episodes.
  const std::vector<float> bootstrap = rollout.TruncatedValues();
  for (int k = 0; k < num_envs; ++k) {
    if (!steps[k].ended()) continue;
    Publish(builders[k].EndEpisode(bootstrap[k]), rollout.counters(k));
    ++episodes;
  }
}

ActorStats ActorCore::Impl::Run() {
  // Scenes first: the proposer needs them to propose the tasks we wait for.
  for (const TaskInfo& task : tasks) {
    PublishScene(rollout.environments().DescribeStartState(task.start.setup, task.start.world_seed), task);
  }
  const auto poll_ms = FromSeconds(0.2);
  if (!WaitFor(
          "Model", [&] { return net.has_value(); }, [&] { PollModel(poll_ms); }))
    return {};
  if (!WaitFor(
          "Weights", [&] { return pending_weights.has_value(); }, [&] { PollWeights(poll_ms); })) {
    return {};
  }
  ApplyPendingWeights();
  if (!have_weights) throw std::runtime_error("first Weights sample unusable");
  const int dim = (*net)->instruction_dim();
  auto tasks_ready = [&] {
    return std::all_of(tasks.begin(), tasks.end(), [&](const TaskInfo& t) {
      return !t.instruction.empty() && static_cast<int>(t.embedding.size()) == dim;
    });
  };
  const bool have_tasks =
      WaitFor("Tasks and TaskEmbeddings of " + std::to_string(tasks.size()) + " start states", tasks_ready, [&] {
        PollTasks(poll_ms);
        for (const auto& t : tasks) {
          if (!t.embedding.empty() && static_cast<int>(t.embedding.size()) != dim) {
            throw std::runtime_error("TaskEmbedding of " + t.task_id + " has " + std::to_string(t.embedding.size()) +
                                     " dims, the policy expects " + std::to_string(dim));
          }
        }
      });
  // Trajectory is volatile: segments written before the learner and this
  // shard's reward server are matched would be lost (and a SYNC round with
  // them). Both are needed for any useful work anyway.
  if (!have_tasks || !WaitFor(
                         "Trajectory readers (the learner and the reward server of shard " +
                             std::to_string(actor_id % std::max(1u, cfg.reward_shards())) + ")",
                         [&] { return ports.trajectory_readers_ready(); },
                         [&] { std::this_thread::sleep_for(std::chrono::milliseconds(100)); })) {
    return {};
  }
  ports.set_state("running");
  Log()->info("running: version {}, {} tasks", version, tasks.size());
  round_version = version;
  round_incarnation = learner_incarnation;

  const auto start = Clock::now();
  auto last_log = start;
  int64_t last_steps = 0;
  auto last_rate = start;
  const uint32_t max_episodes = cfg.actor().max_episodes();
  const bool per_step = cfg.actor().weights_refresh() == config::PER_STEP;
  while (!stop.requested()) {
    if (max_episodes > 0 && episodes >= max_episodes && AllIdle()) break;
    PollTasks(std::chrono::nanoseconds(0));
    if (PollModel(std::chrono::nanoseconds(0))) {
      // New prior: wait for weights that fit it.
      if (!WaitFor(
              "Weights for the new Model", [&] { return pending_weights.has_value(); },
              [&] { PollWeights(poll_ms); })) {
        break;
      }
      ApplyPendingWeights();
      scheduler->NewRound();
      round_version = version;
      round_incarnation = learner_incarnation;
    }
    PollWeights(std::chrono::nanoseconds(0));
    if (pending_weights) {
      const bool new_learner = pending_incarnation != learner_incarnation;
      bool apply = new_learner || per_step;
      if (!apply && sync && rounds_ahead == 0) apply = AllIdle();  // the round is done
      if (!apply && (!sync || rounds_ahead > 0)) {                 // some env is between episodes
        apply = rollout.num_active() < num_envs;
      }
      if (apply) ApplyPendingWeights();
    }
    if (sync && (version != round_version || learner_incarnation != round_incarnation)) {
      if (rounds_ahead == 0 || learner_incarnation != round_incarnation || version < round_version) {
        scheduler->NewRound();
      } else {
        // The learner took one episode per task: one more each, and the
        // round in progress goes on with the new weights.
        scheduler->Grant(version - round_version);
      }
      round_version = version;
      round_incarnation = learner_incarnation;
    }
    // Sync: the Weights of the learner's last iteration say so (blob
    // metadata "last"); a round at that version would be written for nobody.
    // Newer weights (a learner resumed for more) get their rounds again.
    const bool run_over = sync && version_is_last;
    // Hand tasks to idle environments.
    for (int k = 0; k < num_envs && !run_over; ++k) {
      if (rollout.active(k)) continue;
      if (max_episodes > 0 && episodes + rollout.num_active() >= max_episodes) break;
      auto task = scheduler->Next();
      if (!task) break;
      StartEpisode(k, static_cast<int>(*task));
    }
    if (AllIdle()) {
      if (max_episodes > 0 && episodes >= max_episodes) break;
      // Sync: this round is done; wait for the next version.
      ports.set_state(run_over ? "done: v" + std::to_string(version) + " is the run's last version"
                               : "waiting for weights after v" + std::to_string(version));
      const auto wait_start = Clock::now();
      auto wait_log = wait_start;
      while (!stop.requested() && !pending_weights) {
        PollWeights(poll_ms);
        PollTasks(std::chrono::nanoseconds(0));
        const double waited = Seconds(Clock::now() - wait_start);
        if (waited > cfg.actor().sync_wait_s() && !run_over) {
          Log()->warn(
              "no weights after v{} within actor.sync_wait_s = {:.0f} s: running the tasks "
              "again at v{}",
              version, cfg.actor().sync_wait_s(), version);
          counters.Add("sync_wait_timeouts");
          scheduler->NewRound();
          break;
        }
        if (!run_over && Seconds(Clock::now() - wait_log) > 30) {
          wait_log = Clock::now();
          Log()->info("waiting for weights after v{} ({:.0f} s)", version, waited);
        }
      }
      ports.set_state("running");
      continue;
    }
    StepAll();
    const auto now = Clock::now();
    if (Seconds(now - last_rate) >= 2) {
      steps_per_s = static_cast<double>(env_steps - last_steps) / Seconds(now - last_rate);
      last_steps = env_steps;
      last_rate = now;
    }
    if (Seconds(now - last_log) >= cfg.actor().log_every_s()) {
      last_log = now;
      Log()->info("v{} steps {} ({:.1f}/s) episodes {} segments {} dropped {}", version, env_steps.load(),
                  steps_per_s.load(), episodes.load(), written.load(), dropped.load());
    }
  }
  ports.flush();
  ActorStats stats;
  stats.env_steps = env_steps;
  stats.episodes = episodes;
  stats.segments_written = written;
  stats.segments_dropped = dropped;
  stats.seconds = Seconds(Clock::now() - start);
  Log()->info("stopped: {} env steps in {:.1f} s ({:.1f}/s), {} episodes, {} segments, {} dropped", stats.env_steps,
              stats.seconds, stats.seconds > 0 ? stats.env_steps / stats.seconds : 0.0, stats.episodes,
              stats.segments_written, stats.segments_dropped);
  return stats;
}

ActorCore::ActorCore(const config::RunConfig& cfg, uint32_t actor_id, uint64_t incarnation, ActorPorts ports,
                     StopToken& stop)
    : impl_(std::make_unique<Impl>(cfg, actor_id, incarnation, std::move(ports), stop)) {}
ActorCore::~ActorCore() = default;
ActorStats ActorCore::Run() { return impl_->Run(); }

std::map<std::string, double> ActorCore::StatusValues() const {
  const Impl& m = *impl_;
  return {{"steps_per_s", m.steps_per_s.load()},
          {"env_steps", static_cast<double>(m.env_steps.load())},
          {"episodes", static_cast<double>(m.episodes.load())},
          {"segments_written", static_cast<double>(m.written.load())},
          {"segments_dropped", static_cast<double>(m.dropped.load())},
          {"envs", static_cast<double>(m.num_envs)}};
}

uint64_t ActorCore::policy_version() const { return impl_->status_version.load(); }

}  // namespace lift::actors
