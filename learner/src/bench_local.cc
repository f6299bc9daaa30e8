#include "lift/learner/bench_local.h"

#include <chrono>
#include <map>
#include <memory>
#include <vector>

#include <torch/torch.h>

#include "lift/actors/segments.h"
#include "lift/common/logging.h"
#include "lift/common/metrics.h"
#include "lift/common/time.h"
#include "lift/learner/episodes.h"
#include "lift/learner/learner_core.h"
#include "lift/policy/policy.h"
#include "lift/policy/rollout.h"
#include "lift/ppo/ppo.h"
#include "lift/reward/scoring.h"
#include "lift/reward/video_text_model.h"
#include "lift/tasks/tasks.h"
#include "lift/world/world.h"

namespace lift::learner {

namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

BenchLocalResult RunBenchLocal(const config::RunConfig& cfg, const BenchLocalOptions& options, const StopToken& stop) {
  const auto starts = tasks::TrainingStartStates(cfg);
  const int num_envs =
      options.num_envs > 0 ? options.num_envs : static_cast<int>(cfg.num_actors() * cfg.actor().envs_per_actor());
  const int window = static_cast<int>(cfg.reward().window());
  const std::string vlm_path = !options.reward_model_path.empty()   ? options.reward_model_path
                               : !cfg.reward().model_path().empty() ? cfg.reward().model_path()
                                                                    : cfg.run_dir() + "/../models/vlm.pt";
  std::unique_ptr<reward::VideoTextModel> vlm = reward::LoadRewardModel(vlm_path, cfg.reward());
  policy::PolicyNet net = LoadPrior(cfg);
  ppo::PpoTrainer trainer(net, cfg.learner().ppo());
  const reward::StabilizationOptions stab = StabilizationFromConfig(cfg.reward().stabilization());

  // Instruction embeddings: phi_T of each setup's human description.
  std::vector<std::vector<float>> embedding(starts.size());
  std::vector<torch::Tensor> text(starts.size());
  {
    torch::NoGradGuard no_grad;
    for (size_t j = 0; j < starts.size(); ++j) {
      text[j] = vlm->EncodeText({world::HumanInstruction(starts[j].setup)})[0].contiguous();
      embedding[j] = std::vector<float>(text[j].data_ptr<float>(), text[j].data_ptr<float>() + text[j].numel());
    }
  }
  if (static_cast<int>(embedding[0].size()) != net->instruction_dim()) {
    throw std::runtime_error("reward model embeds " + std::to_string(embedding[0].size()) +
                             " dims, the policy expects " + std::to_string(net->instruction_dim()));
  }

  world::WorldOptions wo;
  wo.height = static_cast<int>(cfg.world().height());
  wo.width = static_cast<int>(cfg.world().width());
  wo.max_steps = static_cast<int>(cfg.world().max_steps());
  policy::BatchedRollout envs(net, {num_envs, wo, /*sample=*/true});
  std::vector<actors::SegmentBuilder> builders;
  for (int k = 0; k < num_envs; ++k) {
    builders.emplace_back(static_cast<uint32_t>(k), wo.height, wo.width, window,
                          static_cast<int>(cfg.actor().segment_steps()));
  }
  const size_t frame_bytes = static_cast<size_t>(wo.height) * wo.width * 3;

  // Same columns as the learner's CSV, so the two rates are computed alike.
  MetricsWriter metrics(cfg.run_dir() + "/bench_local", "bench_local");
  BenchLocalResult result;
  const auto start = Clock::now();
  uint64_t episode_id = 0, step_seed = 0;
  Log()->info("bench-local: {} envs, {} tasks, {} iterations, reward model {}", num_envs, starts.size(),
              cfg.learner().iterations(), vlm_path);
  for (uint32_t it = 0; it < cfg.learner().iterations() && !stop.requested(); ++it) {
    const auto it_start = Clock::now();
    std::vector<int> task(static_cast<size_t>(num_envs), -1);
    std::map<size_t, std::vector<actors::SegmentData>> segments;  // by task
    size_t next_task = 0;
    auto start_episode = [&](int k) {
      const size_t j = next_task++;
      envs.Begin(k, starts[j].setup, starts[j].world_seed, cfg.seed() * 7919 + episode_id, embedding[j]);
      builders[k].BeginEpisode(episode_id++, tasks::TaskId(starts[j]), envs.frame(k));
      task[k] = static_cast<int>(j);
    };
    for (int k = 0; k < num_envs && next_task < starts.size(); ++k) start_episode(k);
    double act_s = 0;
    while (envs.num_active() > 0) {
      const auto t0 = Clock::now();
      const auto& steps = envs.Step(step_seed++);
      bool any_ended = false;
      for (int k = 0; k < num_envs; ++k) {
        const policy::EnvStep& s = steps[k];
        if (!s.stepped) continue;
        for (auto& seg : builders[k].Step(s.action, s.log_prob, s.value, it, s.done_flag(), envs.frame(k))) {
          segments[static_cast<size_t>(task[k])].push_back(std::move(seg));
        }
        ++result.env_steps;
        any_ended |= s.ended();
      }
      if (any_ended) {
        const std::vector<float> bootstrap = envs.TruncatedValues();
        for (int k = 0; k < num_envs; ++k) {
          if (!steps[k].ended()) continue;
          segments[static_cast<size_t>(task[k])].push_back(builders[k].EndEpisode(bootstrap[k]));
          task[k] = -1;
          if (next_task < starts.size()) start_episode(k);
        }
      }
      act_s += Seconds(Clock::now() - t0);
    }

    // Reward: the reward server's computation, batched over segments.
    const auto r0 = Clock::now();
    std::vector<ppo::Episode> episodes;
    {
      torch::NoGradGuard no_grad;
      const int max_batch = static_cast<int>(std::max(1u, cfg.reward().server().max_batch_segments()));
      for (auto& [j, segs] : segments) {
        std::vector<float> raw;
        for (size_t b = 0; b < segs.size(); b += static_cast<size_t>(max_batch)) {
          std::vector<reward::SegmentView> views;
          for (size_t i = b; i < segs.size() && i < b + static_cast<size_t>(max_batch); ++i) {
            views.push_back(
                {segs[i].frames.data(), static_cast<int>(segs[i].num_steps), segs[i].height, segs[i].width});
          }
          torch::Tensor video =
              reward::EncodeSegmentWindows(*vlm, views, static_cast<int>(cfg.reward().server().frame_chunk()));
          torch::Tensor scores = reward::LogitScores(video, text[j], vlm->LogitScale()).contiguous();
          raw.insert(raw.end(), scores.data_ptr<float>(), scores.data_ptr<float>() + scores.numel());
        }
        JoinedEpisode e;
        e.task_id = segs.front().task_id;
        e.height = segs.front().height;
        e.width = segs.front().width;
        for (const auto& s : segs) {
          const size_t off = (s.context_frames - 1) * frame_bytes;
          e.observations.insert(e.observations.end(), s.frames.begin() + off,
                                s.frames.begin() + off + s.num_steps * frame_bytes);
          e.actions.insert(e.actions.end(), s.actions.begin(), s.actions.end());
          e.log_probs.insert(e.log_probs.end(), s.log_probs.begin(), s.log_probs.end());
          e.values.insert(e.values.end(), s.values.begin(), s.values.end());
        }
        e.raw_rewards = std::move(raw);
        const auto& last = segs.back();
        e.terminal = last.done.back() == 1;
        e.truncated = last.done.back() == 2;
        e.bootstrap_value = last.bootstrap_value;
        e.policy_version = it;
        e.num_segments = static_cast<uint32_t>(segs.size());
        episodes.push_back(MakePpoEpisode(std::move(e), embedding[j], stab));
      }
    }
    const double reward_s = Seconds(Clock::now() - r0);
    const ppo::UpdateStats stats = trainer.Update(episodes);
    result.act_seconds += act_s;
    result.reward_seconds += reward_s;
    result.update_seconds += stats.seconds;
    ++result.iterations;
    const double elapsed = Seconds(Clock::now() - start);
    double ret = 0;
    int64_t steps = 0;
    for (const auto& e : episodes) {
      for (float r : e.rewards) ret += r;
      steps += e.length();
    }
    const double it_seconds = Seconds(Clock::now() - it_start);
    metrics.Write(it + 1, {{"episode/length", double(steps) / std::max<size_t>(1, episodes.size())},
                           {"episode/count", double(episodes.size())},
                           {"throughput/iteration_seconds", it_seconds},
                           {"throughput/env_steps_per_s", steps / it_seconds},
                           {"throughput/act_seconds", act_s},
                           {"throughput/reward_seconds", reward_s},
                           {"throughput/update_seconds", stats.seconds},
                           {"reward/stabilized_return", ret / std::max<size_t>(1, episodes.size())}});
    Log()->info(
        "bench-local iteration {}: {:.1f}s (act {:.1f}s reward {:.1f}s update {:.1f}s), "
        "env steps/s {:.1f} (cumulative {:.1f}), stabilized return {:.4f}",
        it + 1, Seconds(Clock::now() - it_start), act_s, reward_s, stats.seconds,
        stats.steps / Seconds(Clock::now() - it_start), result.env_steps / elapsed,
        ret / std::max<size_t>(1, episodes.size()));
  }
  result.seconds = Seconds(Clock::now() - start);
  result.env_steps_per_s = result.seconds > 0 ? result.env_steps / result.seconds : 0;
  Log()->info(
      "bench-local: {} env steps in {:.1f} s = {:.1f} env steps/s (act {:.1f}s, reward {:.1f}s, "
      "update {:.1f}s)",
      result.env_steps, result.seconds, result.env_steps_per_s, result.act_seconds, result.reward_seconds,
      result.update_seconds);
  return result;
}

}  // namespace lift::learner
