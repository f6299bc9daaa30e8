#include "lift/eval/evaluator.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/common/image_io.h"
#include "lift/common/logging.h"
#include "lift/common/progress.h"
#include "lift/world/scripted_agent.h"

namespace lift::eval {
namespace w = lift::world;

namespace {

class ScriptedDemoPolicy : public EvalPolicy {
 public:
  explicit ScriptedDemoPolicy(int num_envs) : agents_(num_envs), actions_(num_envs, w::kNoopAction) {}
  std::string Name() const override { return "scripted_demo"; }
  std::vector<float> Begin(int env, const TaskSpec& task, uint64_t episode_seed) override {
    agents_[env] = std::make_unique<w::ScriptedAgent>(w::AgentKind::kDemo, task.setup, episode_seed);
    return {};
  }
  const std::vector<lift::policy::EnvStep>& Step(lift::policy::BatchedRollout& envs) override {
    for (int k = 0; k < envs.num_envs(); ++k) {
      if (envs.active(k)) actions_[k] = agents_[k]->Act(envs.world(k));
    }
    return envs.Step(actions_);
  }

 private:
  std::vector<std::unique_ptr<w::ScriptedAgent>> agents_;
  std::vector<uint16_t> actions_;
};

class NoopPolicy : public EvalPolicy {
 public:
  explicit NoopPolicy(int num_envs) : actions_(num_envs, w::kNoopAction) {}
  std::string Name() const override { return "noop"; }
  std::vector<float> Begin(int, const TaskSpec&, uint64_t) override { return {}; }
  const std::vector<lift::policy::EnvStep>& Step(lift::policy::BatchedRollout& envs) override {
    return envs.Step(actions_);
  }

 private:
  std::vector<uint16_t> actions_;
};

struct Job {
  int task;
  int episode;
  uint32_t world_seed;
  uint64_t episode_seed;
};

struct Slot {
  Job job{};
  int steps = 0;
  bool record = false;
  std::vector<std::vector<uint8_t>> frames;  // for the GIF
};

}  // namespace

PolicyFactory ScriptedDemoFactory() {
  return [](int num_envs, int) { return std::make_unique<ScriptedDemoPolicy>(num_envs); };
}

PolicyFactory NoopFactory() {
  return [](int num_envs, int) { return std::make_unique<NoopPolicy>(num_envs); };
}

double RunResult::mean() const {
  if (tasks.empty()) return 0.0;
  double s = 0;
  for (const auto& t : tasks) s += t.rate();
  return s / tasks.size();
}

std::vector<uint32_t> EvaluationSeeds(const EvalOptions& options) {
  return w::EvaluationWorldSeeds(options.episodes, options.seed);
}

RunResult Evaluate(const PolicyFactory& factory, const std::vector<TaskSpec>& tasks, const EvalOptions& options) {
  if (options.episodes < 1) throw std::invalid_argument("eval: episodes must be >= 1");
  if (options.parallel_envs < 1) throw std::invalid_argument("eval: parallel_envs must be >= 1");
  if (options.threads < 1) throw std::invalid_argument("eval: threads must be >= 1");
  if (tasks.empty()) throw std::invalid_argument("eval: no tasks");
  if (options.record > 0 && options.gif_dir.empty()) throw std::invalid_argument("eval: record needs gif_dir");
  w::WorldOptions world = options.world;
  if (options.max_steps > 0) world.max_steps = options.max_steps;
  if (Status st = world.Validate(); !st.ok()) throw std::invalid_argument("eval: " + st.ToString());
  if (options.record > 0) lift::MakeDirs(options.gif_dir);

  const auto seeds = EvaluationSeeds(options);
  std::vector<Job> jobs;
  for (int t = 0; t < static_cast<int>(tasks.size()); ++t) {
    for (int e = 0; e < options.episodes; ++e) {
      const std::string key = tasks[t].name + "/" + std::to_string(e) + "/" + std::to_string(options.seed);
      jobs.push_back({t, e, seeds[e], lift::Hash64(key)});
    }
  }
  const auto start = std::chrono::steady_clock::now();
  std::atomic<size_t> next{0};
  std::atomic<int64_t> env_steps{0};
  std::mutex mu;
  std::vector<EpisodeResult> results;
  lift::Progress progress("eval", static_cast<int64_t>(jobs.size()), "episodes");
  std::exception_ptr error;

  auto run_thread = [&](int thread) {
    try {
      const int k_envs = options.parallel_envs;
      auto policy = factory(k_envs, thread);
      lift::policy::BatchedRollout envs = policy->MakeEnvs({k_envs, world, /*sample=*/true});
      std::vector<Slot> slots(static_cast<size_t>(k_envs));
      const size_t frame_bytes = static_cast<size_t>(world.height) * world.width * 3;
      auto start_episode = [&](int k) {
        const size_t j = next.fetch_add(1);
        if (j >= jobs.size()) return;
        Slot& s = slots[k];
        s.job = jobs[j];
        const TaskSpec& task = tasks[s.job.task];
        const std::vector<float> instruction = policy->Begin(k, task, s.job.episode_seed);
        envs.Begin(k, task.setup, s.job.world_seed, s.job.episode_seed, instruction);
        s.steps = 0;
        s.record = s.job.episode < options.record;
        s.frames.clear();
        if (s.record) s.frames.emplace_back(envs.frame(k), envs.frame(k) + frame_bytes);
      };
      auto finish = [&](int k, bool success, bool terminal) {
        Slot& s = slots[k];
        EpisodeResult r{s.job.task, s.job.episode, s.job.world_seed, s.job.episode_seed,
                        success,    terminal,      s.steps,          ""};
        if (s.record) {
          r.gif = (std::filesystem::path(options.gif_dir) /
                   (options.gif_prefix + tasks[s.job.task].name + "_" + std::to_string(s.job.episode) +
                    (success ? "_success" : "_fail") + ".gif"))
                      .string();
          lift::image::GifWriter gif(r.gif, world.height, world.width);
          for (const auto& f : s.frames) gif.AddFrame(f, options.gif_delay_cs);
          gif.Close();
          s.frames.clear();
        }
        std::lock_guard<std::mutex> lock(mu);
        results.push_back(r);
        if (options.progress) progress.Update(static_cast<int64_t>(results.size()));
      };
      for (int k = 0; k < k_envs; ++k) start_episode(k);
      while (envs.num_active() > 0) {
        const std::vector<lift::policy::EnvStep>& steps = policy->Step(envs);
        for (int k = 0; k < k_envs; ++k) {
          if (!steps[k].stepped) continue;
          Slot& s = slots[k];
          ++s.steps;
          env_steps.fetch_add(1);
          if (s.record) s.frames.emplace_back(envs.frame(k), envs.frame(k) + frame_bytes);
          const bool success = envs.world(k).Success(tasks[s.job.task].setup);
          if (success || steps[k].ended()) {
            finish(k, success, steps[k].terminal && !success);
            envs.End(k);
            start_episode(k);
          }
        }
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!error) error = std::current_exception();
      next.store(jobs.size());  // the other threads stop taking jobs
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < options.threads; ++t) threads.emplace_back(run_thread, t);
  run_thread(0);
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);

  RunResult out;
  std::sort(results.begin(), results.end(), [](const EpisodeResult& a, const EpisodeResult& b) {
    return a.task != b.task ? a.task < b.task : a.episode < b.episode;
  });
  out.episodes = std::move(results);
  for (const auto& t : tasks) out.tasks.push_back({t.name, t.instruction, 0, 0, 0.0});
  for (const auto& e : out.episodes) {
    TaskResult& t = out.tasks[e.task];
    ++t.episodes;
    t.successes += e.success ? 1 : 0;
    t.mean_steps += e.steps;
  }
  for (auto& t : out.tasks) {
    if (t.episodes) t.mean_steps /= t.episodes;
  }
  out.env_steps = env_steps.load();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace lift::eval
