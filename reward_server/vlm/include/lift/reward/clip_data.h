// Captioned clips from the embedded world's scripted agents.
//
// Episodes: per (setup, world seed) the task's demonstrator, its near-miss
// variant, task-agnostic play, and a demonstrator of another task in the
// same scene (milk vs kill a cow, shear vs kill a sheep, spider vs zombie,
// ...). A clip is the H-frame window ending at frame e (frames clamped at 0,
// as in Trajectory). Labels come from the event log (captions.h): windows
// ending 0..positive_frames-1 frames after a captioned event are positives of
// its class; windows before any captioned event are negatives (hard when
// from a near-miss, a cross-task demo, or a demo's approach); windows after
// an event but outside its positive range are ambiguous and skipped.
//
// Optionally (DataOptions::prior_episodes > 0) rollouts of the behaviour
// prior too, labelled the same way from their world events, every window
// before an event a hard negative: the reward then sees the prior's kind of
// behaviour, the behaviour PPO starts from, its successes and its failures.
// The simulator's events label the clips (as captions label MineCLIP's
// videos); nothing of the learner's runs is used.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "lift/world/scripted_agent.h"

namespace lift::reward {

// Windows after an event trained as its positives, unless configured
// (reward.training.positive_frames).
inline constexpr int kPositiveFrames = 7;

struct EpisodeData {
  lift::world::Setup setup = lift::world::Setup::kMilkCow;
  lift::world::Setup task = lift::world::Setup::kMilkCow;
  lift::world::AgentKind kind = lift::world::AgentKind::kDemo;
  uint32_t world_seed = 0;
  int height = 0;
  int width = 0;
  int num_frames = 0;
  std::vector<uint8_t> frames;  // num_frames * height * width * 3
  std::vector<lift::world::Event> events;
  bool success = false;
  int first_success_step = -1;
  bool prior = false;  // a rollout of the behaviour prior, not a scripted agent
  const uint8_t* Frame(int i) const { return frames.data() + static_cast<size_t>(i) * height * width * 3; }
};

struct Clip {
  int episode = 0;
  int end_frame = 0;  // window = frames end-H+1 .. end (clamped at 0)
  int label = -1;     // caption class, or kNoCaption
  bool hard = false;  // hard negative
};

struct DataOptions {
  std::vector<uint32_t> world_seeds;
  std::vector<lift::world::Setup> setups;  // empty: all 8
  int demo_episodes = 2;
  int near_miss_episodes = 1;
  int play_episodes = 1;
  int cross_task_episodes = 1;
  // Demonstrations and near misses in the close style
  // (lift::world::AgentStyle::kClose) per (setup, world seed), besides the
  // watchful demo_episodes and near_miss_episodes.
  int close_demo_episodes = 0;
  int close_near_miss_episodes = 0;
  int max_steps = 160;
  int threads = 2;
  int height = 64;
  int width = 64;
  int window = 16;
  int positive_frames = kPositiveFrames;
  uint64_t seed = 7;
  // Rollouts of the behaviour prior per (setup, world seed), each to the
  // time limit prior_max_steps; prior_path is its policy blob (required when
  // prior_episodes > 0).
  int prior_episodes = 0;
  int prior_max_steps = 200;
  std::string prior_path;
};

struct ClipDataset {
  std::vector<EpisodeData> episodes;
  std::vector<Clip> clips;
  int window = 16;
  int height = 64;
  int width = 64;
  // Clip ids per caption class, and the negatives (all / hard).
  std::vector<std::vector<int>> positives_by_class;
  std::vector<int> negatives;
  std::vector<int> hard_negatives;
  size_t FrameBytes() const;
};

// The other task demonstrated in a setup's scene (hard negatives).
lift::world::Setup CrossTask(lift::world::Setup setup);

// Runs the episodes (threads in parallel, deterministic for a seed) and
// labels every window.
ClipDataset BuildClipDataset(const DataOptions& options);
// Labels the windows of one episode (appends to clips): the windows ending
// 0..positive_frames-1 frames after an event are its positives.
void LabelEpisode(const EpisodeData& e, int episode_index, int positive_frames, std::vector<Clip>* clips);

// uint8 [clips.size() * positions.size(), h, w, 3]: for each clip, the frames
// at the given window positions (0..H-1, H-1 = the window's last frame).
torch::Tensor GatherClipFrames(const ClipDataset& data, const std::vector<int>& clip_ids,
                               const std::vector<int64_t>& positions);

// Non-evaluation world seeds for training: the paper's seed table (training
// seeds 1..3) first, then derived seeds outside it and outside
// EvaluationWorldSeeds(64, report_seed).
std::vector<uint32_t> TrainingDataSeeds(int count, uint64_t seed, uint64_t report_seed);

}  // namespace lift::reward
