#include "lift/reward/clip_data.h"
#include "lift/common/workers.h"

#include <algorithm>
#include <atomic>
#include <set>
#include <stdexcept>
#include <thread>

#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/policy/policy.h"
#include "lift/policy/record.h"
#include "lift/reward/captions.h"

namespace lift::reward {

using lift::world::AgentKind;
using lift::world::AgentStyle;
using lift::world::Setup;

size_t ClipDataset::FrameBytes() const { return static_cast<size_t>(height) * width * 3; }

Setup CrossTask(Setup setup) {
  switch (setup) {
    case Setup::kMilkCow: return Setup::kKillCow;
    case Setup::kKillCow: return Setup::kMilkCow;
    case Setup::kShearSheep: return Setup::kKillSheep;
    case Setup::kKillSheep: return Setup::kShearSheep;
    case Setup::kHuntChicken: return Setup::kKillCow;
    case Setup::kCollectLogs: return Setup::kKillCow;
    case Setup::kKillSpider: return Setup::kKillZombie;
    case Setup::kKillZombie: return Setup::kKillSpider;
  }
  return setup;
}

void LabelEpisode(const EpisodeData& e, int episode_index, int positive_frames, std::vector<Clip>* clips) {
  std::vector<std::pair<int, int>> captioned;  // (step, class)
  for (const auto& ev : e.events) {
    const int c = EventCaption(ev);
    if (c != kNoCaption) captioned.emplace_back(ev.step, c);
  }
  const int first = captioned.empty() ? 1 << 30 : captioned.front().first;
  for (int end = 0; end < e.num_frames; ++end) {
    // frames[end] is the frame after step `end`: event at step s shows first
    // in frames[s].
    int label = kNoCaption;
    bool after_event = false;
    for (const auto& [s, c] : captioned) {
      if (end >= s && end < s + positive_frames) label = c;
      if (end >= s) after_event = true;
    }
    Clip clip;
    clip.episode = episode_index;
    clip.end_frame = end;
    if (label != kNoCaption) {
      clip.label = label;
    } else if (after_event) {
      continue;  // ambiguous: the result of the event is still in view
    } else {
      clip.label = kNoCaption;
      clip.hard = e.prior || e.kind == AgentKind::kNearMiss || e.task != e.setup ||
                  (e.kind == AgentKind::kDemo && end > first - 40);
    }
    clips->push_back(clip);
  }
}

namespace {

// The behaviour prior in the same scenes as the scripted agents, each
// episode to the time limit (success does not end it, as in a run).
void AppendPriorRollouts(const DataOptions& o, const std::vector<Setup>& setups, ClipDataset* data) {
  if (o.prior_path.empty()) throw std::invalid_argument("clip data: prior_episodes > 0 needs the prior's path");
  auto net = lift::policy::LoadPolicy(o.prior_path);
  if (!net.ok())
    throw std::runtime_error("clip data: cannot load the prior " + o.prior_path + ": " + net.status().ToString());
  (*net)->eval();
  std::vector<lift::policy::RecordJob> jobs;
  for (Setup setup : setups) {
    for (uint32_t ws : o.world_seeds) {
      for (int i = 0; i < o.prior_episodes; ++i) {
        jobs.push_back({setup, ws,
                        Hash64(std::to_string(o.seed) + "/prior/" + lift::world::SetupName(setup) + "/" +
                               std::to_string(ws) + "/" + std::to_string(i))});
      }
    }
  }
  lift::world::WorldOptions world;
  world.height = o.height;
  world.width = o.width;
  world.max_steps = o.prior_max_steps;
  auto rollouts = lift::policy::RecordRollouts(*net, jobs, world, /*num_envs=*/16, o.seed);
  for (auto& r : rollouts) {
    EpisodeData e;
    e.setup = r.job.setup;
    e.task = r.job.setup;
    e.kind = AgentKind::kPlay;  // the behaviour the prior cloned
    e.prior = true;
    e.world_seed = r.job.world_seed;
    e.height = o.height;
    e.width = o.width;
    e.num_frames = r.num_frames;
    e.frames = std::move(r.frames);
    e.events = std::move(r.events);
    e.success = r.success;
    e.first_success_step = r.first_success_step;
    data->episodes.push_back(std::move(e));
  }
}

}  // namespace

ClipDataset BuildClipDataset(const DataOptions& o) {
  struct Job {
    Setup setup;
    Setup task;
    AgentKind kind;
    AgentStyle style;
    uint32_t world_seed;
    uint64_t episode_seed;
  };
  std::vector<Setup> setups = o.setups.empty() ? lift::world::AllSetups() : o.setups;
  std::vector<Job> jobs;
  for (Setup setup : setups) {
    for (uint32_t ws : o.world_seeds) {
      auto add = [&](AgentKind kind, Setup task, int n, AgentStyle style = AgentStyle::kWatchful) {
        // Close-style episodes get their own key (and so their own seeds);
        // every other episode keeps the key it always had (its kind's name).
        const std::string kind_key = lift::world::ScriptedPolicyName(kind, style);
        for (int i = 0; i < n; ++i) {
          Hasher h;
          const std::string key = std::to_string(o.seed) + "/" + lift::world::SetupName(setup) + "/" +
                                  std::to_string(ws) + "/" + kind_key + "/" + lift::world::SetupName(task) + "/" +
                                  std::to_string(i);
          h.Update(key);
          jobs.push_back({setup, task, kind, style, ws, h.Digest()});
        }
      };
      add(AgentKind::kDemo, setup, o.demo_episodes);
      add(AgentKind::kNearMiss, setup, o.near_miss_episodes);
      add(AgentKind::kPlay, setup, o.play_episodes);
      add(AgentKind::kDemo, CrossTask(setup), o.cross_task_episodes);
      add(AgentKind::kDemo, setup, o.close_demo_episodes, AgentStyle::kClose);
      add(AgentKind::kNearMiss, setup, o.close_near_miss_episodes, AgentStyle::kClose);
    }
  }
  ClipDataset data;
  data.window = o.window;
  data.height = o.height;
  data.width = o.width;
  data.episodes.resize(jobs.size());
  std::atomic<size_t> next{0};
  auto worker = [&]() {
    for (size_t i = next++; i < jobs.size(); i = next++) {
      const Job& j = jobs[i];
      lift::world::EpisodeOptions eo;
      eo.setup = j.setup;
      eo.task = j.task;
      eo.kind = j.kind;
      eo.agent_style = j.style;
      eo.world_seed = j.world_seed;
      eo.episode_seed = j.episode_seed;
      eo.agent_seed = j.episode_seed ^ 0x9E3779B97F4A7C15ULL;
      eo.record_frames = true;
      eo.world.height = o.height;
      eo.world.width = o.width;
      eo.world.max_steps = o.max_steps;
      lift::world::EpisodeRecord rec = lift::world::RunEpisode(eo);
      EpisodeData& e = data.episodes[i];
      e.setup = j.setup;
      e.task = j.task;
      e.kind = j.kind;
      e.world_seed = j.world_seed;
      e.height = o.height;
      e.width = o.width;
      e.num_frames = static_cast<int>(rec.frames.size());
      e.frames.reserve(rec.frames.size() * data.FrameBytes());
      for (const auto& f : rec.frames) e.frames.insert(e.frames.end(), f.begin(), f.end());
      e.events = std::move(rec.events);
      e.success = rec.success;
      e.first_success_step = rec.first_success_step;
    }
  };
  RunOnThreads(o.threads, [&](int) { worker(); });
  if (o.prior_episodes > 0) AppendPriorRollouts(o, setups, &data);
  for (size_t i = 0; i < data.episodes.size(); ++i) {
    LabelEpisode(data.episodes[i], static_cast<int>(i), o.positive_frames, &data.clips);
  }
  data.positives_by_class.assign(kNumCaptionClasses, {});
  for (size_t i = 0; i < data.clips.size(); ++i) {
    const Clip& c = data.clips[i];
    if (c.label >= 0) {
      data.positives_by_class[c.label].push_back(static_cast<int>(i));
    } else {
      data.negatives.push_back(static_cast<int>(i));
      if (c.hard) data.hard_negatives.push_back(static_cast<int>(i));
    }
  }
  return data;
}

torch::Tensor GatherClipFrames(const ClipDataset& data, const std::vector<int>& clip_ids,
                               const std::vector<int64_t>& positions) {
  const int64_t p = static_cast<int64_t>(positions.size());
  torch::Tensor out =
      torch::empty({static_cast<int64_t>(clip_ids.size()) * p, data.height, data.width, 3}, torch::kUInt8);
  uint8_t* dst = out.data_ptr<uint8_t>();
  const size_t fb = data.FrameBytes();
  for (size_t i = 0; i < clip_ids.size(); ++i) {
    const Clip& c = data.clips[clip_ids[i]];
    const EpisodeData& e = data.episodes[c.episode];
    for (int64_t k = 0; k < p; ++k) {
      const int frame = std::max(0, c.end_frame - (data.window - 1) + static_cast<int>(positions[k]));
      std::memcpy(dst + (i * p + k) * fb, e.Frame(frame), fb);
    }
  }
  return out;
}

std::vector<uint32_t> TrainingDataSeeds(int count, uint64_t seed, uint64_t report_seed) {
  std::vector<uint32_t> out;
  std::set<uint32_t> seen;
  const auto eval = lift::world::EvaluationWorldSeeds(64, report_seed);
  const std::set<uint32_t> eval_set(eval.begin(), eval.end());
  for (int ts = 1; ts <= 3 && static_cast<int>(out.size()) < count; ++ts) {
    for (uint32_t s : lift::world::TrainingWorldSeeds(ts, Setup::kMilkCow)) {
      if (static_cast<int>(out.size()) < count && seen.insert(s).second) out.push_back(s);
    }
  }
  uint64_t i = 0;
  while (static_cast<int>(out.size()) < count) {
    const uint32_t s =
        static_cast<uint32_t>(Hash64("train-seed/" + std::to_string(seed) + "/" + std::to_string(i++)) % 1000000);
    if (eval_set.count(s) || seen.count(s)) continue;
    seen.insert(s);
    out.push_back(s);
  }
  return out;
}

}  // namespace lift::reward
