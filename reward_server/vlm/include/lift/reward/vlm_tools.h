// The offline tools of lift-vlm: contrastive training, the quality report
// and the scoring benchmark (docs/reward.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lift/reward/video_text_model.h"
#include "reward_config.pb.h"

namespace lift::config {
class RunConfig;
}

namespace lift::reward {

// Seed of the report's held-out world seeds (EvaluationWorldSeeds(n, it));
// training data never uses these seeds.
inline constexpr uint64_t kReportSeedRng = 20231214;

struct TrainOptions {
  std::string out_path;     // checkpoint
  std::string metrics_dir;  // TensorBoard + CSV ("" = none)
  int steps_override = -1;  // >= 0: replaces training.steps (tests)
  std::string prior_path;   // the behaviour prior (training.prior_episodes > 0)
  bool half = false;        // store float16 weights (SaveTinyClip's Storage::kHalf)
};

struct TrainResult {
  int steps = 0;
  double seconds = 0;
  double cpu_seconds = 0;  // process CPU time of the optimization loop
  double data_seconds = 0;
  double clips_per_s = 0;
  double final_loss = 0;
  size_t episodes = 0;
  size_t clips = 0;
  size_t positives = 0;
  uint64_t content_hash = 0;
};

// Builds the data set, trains, saves the checkpoint. Throws on failure.
// With training.text_tuning_steps > 0 the text tower is then tuned
// (TuneTextTower; after rounding the weights to float16 when saving them
// so), so the file equals `tune-text` applied to the untuned file.
TrainResult TrainVlm(const config::RewardConfig& cfg, const TrainOptions& options);

// Tunes the text tower so rewordings read as their task: the video tower is
// not touched. Each class's ComposedParaphrases are pulled towards the
// class's prototype (the normalized mean embedding of its training
// paraphrases before tuning; a softmax over the prototypes of every class)
// while every training paraphrase keeps the embedding it had (cosine loss),
// so the instructions a run proposes score as before. Deterministic given
// the seed. R@1 figures: the share of phrases whose embedding is nearest to
// their own task's human instruction (lift::world::HumanInstruction) among
// the 8, both embedded by the model at that point.
struct TextTuningResult {
  int steps = 0;
  double composed_r1_before = 0, composed_r1_after = 0;  // ComposedParaphrases of the 8 tasks
  double held_out_r1_before = 0, held_out_r1_after = 0;  // HeldOutParaphrases (never tuned on)
  double min_anchor_cosine = 0;                          // training paraphrases: after vs before
  double min_instruction_cosine = 0;                     // the 8 human instructions: after vs before
  double seconds = 0;
};
TextTuningResult TuneTextTower(TinyClip& model, int steps, double learning_rate, uint64_t seed);

// The cache key of the reward model a config defines (16 hex digits; the
// shipped file's name): exactly what TrainVlm reads (reward.window,
// architecture, training). With training.prior_episodes > 0 the model
// depends on the behaviour prior, so the key combines the prior's
// (lift::policy::PriorFingerprint).
std::string VlmFingerprint(const config::RunConfig& cfg);

struct ReportOptions {
  std::string model_path;
  std::string out_dir;
  std::string instructions_csv;  // "" = none; rows "task,instruction"
  int world_seeds = 5;           // held-out world seeds per setup
  int episodes_per_seed = 2;     // demos per (setup, seed)
};

struct ReportResult {
  std::vector<double> auc;  // per task (8), success vs hard negatives
  double mean_auc = 0;
  double r1 = 0;             // 8 human instructions, class-balanced
  double r1_paraphrase = 0;  // held-out paraphrases, class-balanced
  double recommended_b = 0;  // p95 of negatives' raw scores
  double positive_median = 0;
  double negative_median = 0;
  std::string report_path;
};

ReportResult WriteVlmReport(const config::RewardConfig& cfg, const ReportOptions& options);

// Parses "task,instruction" lines (header "task,instruction" optional, '#'
// comments, quotes around the instruction allowed). Throws
// std::invalid_argument naming the line on an unknown task.
std::vector<std::pair<int, std::string>> ReadInstructionsCsv(const std::string& path);

}  // namespace lift::reward
