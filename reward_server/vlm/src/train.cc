#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <random>
#include <sstream>

#include "lift/common/config.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/metrics.h"
#include "lift/common/progress.h"
#include "lift/policy/prior.h"
#include "lift/reward/captions.h"
#include "lift/reward/clip_data.h"
#include "lift/reward/vlm_tools.h"
#include "lift/world/setup.h"
#include "run_config.pb.h"

namespace lift::reward {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// -log(sum over positives of softmax) per row with at least one positive.
torch::Tensor MultiPositiveNce(const torch::Tensor& logits, const torch::Tensor& pos) {
  const torch::Tensor has = pos.any(1);
  if (!has.any().item<bool>()) return torch::zeros({}, logits.options());
  const auto neg_inf = -std::numeric_limits<float>::infinity();
  const torch::Tensor num = logits.masked_fill(pos.logical_not(), neg_inf).logsumexp(1);
  const torch::Tensor den = logits.logsumexp(1);
  return (den - num).masked_select(has).mean();
}

// `text` with 1 or 2 made-up lower-case words (3-8 letters) inserted at
// random word positions.
std::string WithUnknownWords(const std::string& text, std::mt19937_64& rng) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string w; in >> w;) words.push_back(w);
  const int n = std::uniform_int_distribution<int>(1, 2)(rng);
  for (int i = 0; i < n; ++i) {
    std::string word(std::uniform_int_distribution<size_t>(3, 8)(rng), 'a');
    for (auto& c : word) c = static_cast<char>('a' + std::uniform_int_distribution<int>(0, 25)(rng));
    words.insert(words.begin() + std::uniform_int_distribution<size_t>(0, words.size())(rng), word);
  }
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : " ") + w;
  return out;
}

// Rounds every parameter to float16 and back (what a half file stores).
void RoundToHalf(torch::nn::Module& m) {
  torch::NoGradGuard no_grad;
  for (auto& p : m.parameters()) p.copy_(p.to(torch::kHalf).to(torch::kFloat32));
}

}  // namespace

TextTuningResult TuneTextTower(TinyClip& model, int steps, double learning_rate, uint64_t seed) {
  const auto t0 = Clock::now();
  auto log = Log("vlm");
  // The phrases: every training paraphrase (anchors), the composed
  // rewordings (pulled to their class), the held-out ones (measured only).
  std::vector<std::string> anchors, composed, held_out, instructions;
  std::vector<int64_t> anchor_cls, composed_cls, held_out_cls;
  auto add_class = [](const std::vector<std::string>& texts, int cls, std::vector<std::string>* to,
                      std::vector<int64_t>* to_cls) {
    to->insert(to->end(), texts.begin(), texts.end());
    to_cls->insert(to_cls->end(), texts.size(), cls);
  };
  for (int c = 0; c < kNumCaptionClasses; ++c) {
    add_class(TrainParaphrases(c), c, &anchors, &anchor_cls);
    add_class(ComposedParaphrases(c), c, &composed, &composed_cls);
  }
  for (int c = 0; c < lift::world::kNumSetups; ++c) {
    add_class(HeldOutParaphrases(c), c, &held_out, &held_out_cls);
    instructions.push_back(lift::world::HumanInstruction(static_cast<lift::world::Setup>(c)));
  }
  torch::Tensor anchor_before, instruction_before, prototypes;
  {
    torch::NoGradGuard no_grad;
    model.Train(false);
    anchor_before = model.EncodeText(anchors);
    instruction_before = model.EncodeText(instructions);
    prototypes = torch::zeros({kNumCaptionClasses, anchor_before.size(1)});
    prototypes.index_add_(0, torch::tensor(anchor_cls, torch::kInt64), anchor_before);
    prototypes = torch::nn::functional::normalize(prototypes, torch::nn::functional::NormalizeFuncOptions().dim(1));
  }
  // Share of phrases (of the 8 tasks) nearest to their own human instruction.
  auto r1 = [&](const std::vector<std::string>& texts, const std::vector<int64_t>& cls) {
    torch::NoGradGuard no_grad;
    const torch::Tensor inst = model.EncodeText(instructions);
    std::vector<std::string> mine;
    std::vector<int64_t> mine_cls;
    for (size_t i = 0; i < texts.size(); ++i) {
      if (cls[i] >= lift::world::kNumSetups) continue;
      mine.push_back(texts[i]);
      mine_cls.push_back(cls[i]);
    }
    const torch::Tensor nearest = model.EncodeText(mine).matmul(inst.t()).argmax(1);
    return nearest.eq(torch::tensor(mine_cls, torch::kInt64)).to(torch::kFloat64).mean().item<double>();
  };
  TextTuningResult result;
  result.steps = steps;
  result.composed_r1_before = r1(composed, composed_cls);
  result.held_out_r1_before = r1(held_out, held_out_cls);

  std::vector<torch::Tensor> params;
  for (auto& item : model.module().named_parameters(/*recurse=*/true)) {
    if (item.key().rfind("text_", 0) == 0) params.push_back(item.value());
  }
  if (params.empty()) throw std::logic_error("TuneTextTower: the model has no text_* parameters");
  torch::optim::Adam opt(params, torch::optim::AdamOptions(learning_rate));
  std::mt19937_64 rng(seed ^ 0x7e47ULL);
  constexpr int kComposedPerStep = 64, kAnchorsPerStep = 64;
  constexpr double kTemperature = 0.05;  // softmax over class prototypes
  constexpr double kAnchorWeight = 30.0;
  model.Train(true);
  Progress progress("tune text", steps, "step");
  for (int step = 0; step < steps; ++step) {
    std::vector<std::string> batch;
    std::vector<int64_t> batch_cls, anchor_ids;
    for (int i = 0; i < kComposedPerStep; ++i) {
      const size_t k = std::uniform_int_distribution<size_t>(0, composed.size() - 1)(rng);
      // Half of them with 1-2 made-up words inserted anywhere: a word the
      // model never saw (hashed to features it never trained) must not
      // turn a sentence into another task.
      batch.push_back(i % 2 ? WithUnknownWords(composed[k], rng) : composed[k]);
      batch_cls.push_back(composed_cls[k]);
    }
    for (int i = 0; i < kAnchorsPerStep; ++i) {
      const size_t k = std::uniform_int_distribution<size_t>(0, anchors.size() - 1)(rng);
      batch.push_back(anchors[k]);
      anchor_ids.push_back(static_cast<int64_t>(k));
    }
    const torch::Tensor e = model.EncodeText(batch);
    const torch::Tensor logits = e.slice(0, 0, kComposedPerStep).matmul(prototypes.t()) / kTemperature;
    const torch::Tensor pull = torch::nn::functional::cross_entropy(logits, torch::tensor(batch_cls, torch::kInt64));
    const torch::Tensor before = anchor_before.index_select(0, torch::tensor(anchor_ids, torch::kInt64));
    const torch::Tensor keep = (1 - (e.slice(0, kComposedPerStep) * before).sum(1)).mean();
    const torch::Tensor loss = pull + kAnchorWeight * keep;
    opt.zero_grad();
    loss.backward();
    opt.step();
    if ((step + 1) % 50 == 0 || step + 1 == steps) {
      progress.Update(step + 1, fmt::format("pull={:.3f} keep={:.4f}", pull.item<double>(), keep.item<double>()));
    }
  }
  model.Train(false);
  {
    torch::NoGradGuard no_grad;
    result.min_anchor_cosine = (model.EncodeText(anchors) * anchor_before).sum(1).min().item<double>();
    result.min_instruction_cosine = (model.EncodeText(instructions) * instruction_before).sum(1).min().item<double>();
  }
  result.composed_r1_after = r1(composed, composed_cls);
  result.held_out_r1_after = r1(held_out, held_out_cls);
  model.RehashWeights();
  result.seconds = Seconds(t0, Clock::now());
  log->info(
      "text tuning: {} steps in {:.0f} s; composed rewordings R@1 {:.3f} -> {:.3f}, held-out paraphrases {:.3f} -> "
      "{:.3f}; training paraphrases keep cosine >= {:.4f}, the 8 instructions >= {:.4f}",
      steps, result.seconds, result.composed_r1_before, result.composed_r1_after, result.held_out_r1_before,
      result.held_out_r1_after, result.min_anchor_cosine, result.min_instruction_cosine);
  return result;
}

TrainResult TrainVlm(const config::RewardConfig& cfg, const TrainOptions& options) {
  const auto& tc = cfg.training();
  const auto& arch = cfg.architecture();
  const int window = static_cast<int>(cfg.window());
  const int steps = options.steps_override >= 0 ? options.steps_override : static_cast<int>(tc.steps());
  const int batch = static_cast<int>(tc.batch_size());
  if (batch < 4) throw std::invalid_argument("reward.training.batch_size must be >= 4");
  TrainResult result;
  auto log = Log("vlm");

  // 1. Data.
  const auto t0 = Clock::now();
  DataOptions d;
  d.world_seeds = TrainingDataSeeds(static_cast<int>(tc.world_seeds()), tc.seed(), kReportSeedRng);
  d.demo_episodes = static_cast<int>(tc.demo_episodes());
  d.near_miss_episodes = static_cast<int>(tc.near_miss_episodes());
  d.play_episodes = static_cast<int>(tc.play_episodes());
  d.cross_task_episodes = static_cast<int>(tc.cross_task_episodes());
  d.close_demo_episodes = static_cast<int>(tc.close_demo_episodes());
  d.close_near_miss_episodes = static_cast<int>(tc.close_near_miss_episodes());
  d.max_steps = static_cast<int>(tc.max_episode_steps());
  d.threads = static_cast<int>(tc.data_threads());
  d.height = static_cast<int>(arch.frame_height());
  d.width = static_cast<int>(arch.frame_width());
  d.window = window;
  d.positive_frames = static_cast<int>(tc.positive_frames());
  if (d.positive_frames < 1) throw std::invalid_argument("reward.training.positive_frames must be >= 1");
  // Checked before the data is generated (minutes).
  const double prior_positive_fraction = tc.prior_positive_fraction();
  if (!(prior_positive_fraction >= 0 && prior_positive_fraction <= 1)) {
    throw std::invalid_argument("reward.training.prior_positive_fraction must be in [0, 1]");
  }
  d.seed = tc.seed();
  d.prior_episodes = static_cast<int>(tc.prior_episodes());
  d.prior_max_steps = static_cast<int>(tc.prior_max_episode_steps());
  d.prior_path = options.prior_path;
  if (d.prior_episodes > 0 && d.prior_path.empty()) {
    throw std::invalid_argument("reward.training.prior_episodes > 0 needs the behaviour prior (--prior FILE)");
  }
  if (d.prior_episodes > 0) {
    log->info("  + {} rollouts of the prior {} per (setup, world seed), {} steps", d.prior_episodes, d.prior_path,
              d.prior_max_steps);
  }
  if (d.close_demo_episodes > 0 || d.close_near_miss_episodes > 0) {
    log->info("  + {} close-range demonstrations and {} close-range near misses per (setup, world seed)",
              d.close_demo_episodes, d.close_near_miss_episodes);
  }
  log->info("generating training episodes: 8 setups x {} world seeds, {} threads", d.world_seeds.size(), d.threads);
  ClipDataset data = BuildClipDataset(d);
  result.data_seconds = Seconds(t0, Clock::now());
  result.episodes = data.episodes.size();
  result.clips = data.clips.size();
  std::vector<int> classes;  // classes with positives
  std::vector<std::vector<int>> prior_positives_by_class(kNumCaptionClasses);
  for (int c = 0; c < kNumCaptionClasses; ++c) {
    for (int id : data.positives_by_class[c]) {
      if (data.episodes[data.clips[id].episode].prior) prior_positives_by_class[c].push_back(id);
    }
    result.positives += data.positives_by_class[c].size();
    log->info("  class {:<13} {:>6} positive clips ({} from the prior's rollouts)", CaptionClassName(c),
              data.positives_by_class[c].size(), prior_positives_by_class[c].size());
    if (!data.positives_by_class[c].empty()) classes.push_back(c);
  }
  log->info("data: {} episodes, {} clips ({} positive, {} negative, {} hard) in {:.1f} s", data.episodes.size(),
            data.clips.size(), result.positives, data.negatives.size(), data.hard_negatives.size(),
            result.data_seconds);
  if (classes.empty() || data.negatives.empty()) {
    throw std::runtime_error("training data has no positive or no negative clips");
  }

  // 2. Model and optimizer.
  TinyClip model(arch, window, tc.seed());
  model.SetNumClasses(kNumCaptionClasses + 1);
  model.Train(true);
  torch::optim::AdamW opt(model.module().parameters(),
                          torch::optim::AdamWOptions(tc.learning_rate()).weight_decay(tc.weight_decay()));
  std::mt19937_64 rng(tc.seed() ^ 0x5eedULL);
  auto pick = [&rng](const std::vector<int>& v) {
    return v[std::uniform_int_distribution<size_t>(0, v.size() - 1)(rng)];
  };
  const std::vector<int64_t>& positions = model.temporal_indices();
  const int64_t tp = static_cast<int64_t>(positions.size());
  const torch::Tensor pos_index = torch::tensor(positions, torch::kInt64);
  std::unique_ptr<MetricsWriter> metrics;
  if (!options.metrics_dir.empty()) metrics = std::make_unique<MetricsWriter>(options.metrics_dir, "vlm_train");
  Progress progress("train vlm", steps, "step");
  const int n_pos = std::max(1, static_cast<int>(std::lround(batch * tc.positive_fraction())));
  const int n_texts = std::max(static_cast<int>(classes.size()), static_cast<int>(tc.texts_per_batch()));
  const auto t1 = Clock::now();
  const std::clock_t c1 = std::clock();
  double loss_ema = 0;
  for (int step = 0; step < steps; ++step) {
    // Learning rate: 50 warm-up steps, cosine decay to 10%.
    const double frac = steps > 1 ? static_cast<double>(step) / (steps - 1) : 1.0;
    double lr = tc.learning_rate() * (0.1 + 0.9 * 0.5 * (1 + std::cos(M_PI * frac)));
    if (step < 50) lr *= (step + 1) / 50.0;
    for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);

    std::vector<int> ids;
    std::vector<int64_t> labels;
    for (int i = 0; i < batch; ++i) {
      int id;
      if (i < n_pos) {
        const int c = classes[i % classes.size()];
        const bool from_prior = prior_positive_fraction > 0 && !prior_positives_by_class[c].empty() &&
                                std::uniform_real_distribution<double>(0, 1)(rng) < prior_positive_fraction;
        id = pick(from_prior ? prior_positives_by_class[c] : data.positives_by_class[c]);
      } else if (!data.hard_negatives.empty() && (i % 2 == 0)) {
        id = pick(data.hard_negatives);
      } else {
        id = pick(data.negatives);
      }
      ids.push_back(id);
      labels.push_back(data.clips[id].label);
    }
    std::vector<std::string> texts;
    std::vector<int64_t> text_cls;
    for (int k = 0; k < n_texts; ++k) {
      const int c = classes[k % classes.size()];
      texts.push_back(
          TrainParaphrases(c)[std::uniform_int_distribution<size_t>(0, TrainParaphrases(c).size() - 1)(rng)]);
      text_cls.push_back(c);
    }
    const torch::Tensor frames = GatherClipFrames(data, ids, positions);
    const torch::Tensor f = model.EncodeFrames(frames).view({batch, tp, -1});
    const torch::Tensor feats = torch::zeros({batch, window, f.size(2)}).index_copy(1, pos_index, f);
    const torch::Tensor v = model.EncodeVideo(feats);
    const torch::Tensor t = model.EncodeText(texts);
    const torch::Tensor scale = model.logit_scale_param().clamp_max(std::log(100.0)).exp();
    const torch::Tensor logits = v.matmul(t.t()) * scale;  // [B, P]
    const torch::Tensor lab = torch::tensor(labels, torch::kInt64);
    const torch::Tensor tcls = torch::tensor(text_cls, torch::kInt64);
    const torch::Tensor pos = lab.unsqueeze(1).eq(tcls.unsqueeze(0));  // [B, P]
    const torch::Tensor v2t = MultiPositiveNce(logits, pos);
    const torch::Tensor t2v = MultiPositiveNce(logits.t(), pos.t());
    const torch::Tensor cls_loss = torch::nn::functional::cross_entropy(model.ClassLogits(v), lab + 1);
    const torch::Tensor loss = 0.5 * (v2t + t2v) + tc.class_loss_weight() * cls_loss;
    opt.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(model.module().parameters(), 5.0);
    opt.step();
    const double lv = loss.item<double>();
    loss_ema = step == 0 ? lv : 0.95 * loss_ema + 0.05 * lv;
    if (!std::isfinite(lv))
      throw std::runtime_error("training diverged (loss is not finite) at step " + std::to_string(step));
    const bool report = (step + 1) % std::max(1u, tc.log_every()) == 0 || step + 1 == steps;
    if (report) {
      const double el = Seconds(t1, Clock::now());
      const double cps = (step + 1) * static_cast<double>(batch) / std::max(el, 1e-9);
      progress.Update(step + 1, fmt::format("loss={:.3f} clips/s={:.0f} scale={:.1f} lr={:.2g}", loss_ema, cps,
                                            scale.item<double>(), lr));
      if (metrics) {
        metrics->Write(step + 1, {{"vlm/loss", lv},
                                  {"vlm/loss_ema", loss_ema},
                                  {"vlm/v2t", v2t.item<double>()},
                                  {"vlm/t2v", t2v.item<double>()},
                                  {"vlm/class", cls_loss.item<double>()},
                                  {"vlm/logit_scale", scale.item<double>()},
                                  {"vlm/lr", lr},
                                  {"vlm/clips_per_s", cps}});
      }
    }
  }
  result.steps = steps;
  result.seconds = Seconds(t1, Clock::now());
  result.cpu_seconds = static_cast<double>(std::clock() - c1) / CLOCKS_PER_SEC;
  result.clips_per_s = steps * static_cast<double>(batch) / std::max(result.seconds, 1e-9);
  result.final_loss = loss_ema;
  model.Train(false);
  if (tc.text_tuning_steps() > 0) {
    // Tuned from the weights the untuned file would hold, so `lift-vlm
    // tune-text` on that file gives this one.
    if (options.half) RoundToHalf(model.module());
    TuneTextTower(model, static_cast<int>(tc.text_tuning_steps()), tc.text_tuning_learning_rate(), tc.seed());
  }
  SaveTinyClip(model, options.out_path,
               fmt::format("lift-vlm train: {} steps, batch {}, seed {}, {} episodes, {} clips", steps, batch,
                           tc.seed(), result.episodes, result.clips),
               options.half ? Storage::kHalf : Storage::kFloat32);
  // The hash of the model as it loads from the file (half: rounded weights).
  result.content_hash = LoadTinyClip(options.out_path)->content_hash();
  log->info("saved {} (hash {}): {} steps in {:.0f} s ({:.0f} clips/s; {:.3f} CPU s per step), loss {:.3f}",
            options.out_path, HashHex(result.content_hash), steps, result.seconds, result.clips_per_s,
            result.cpu_seconds / std::max(1, steps), loss_ema);
  return result;
}

std::string VlmFingerprint(const config::RunConfig& cfg) {
  // Exactly what TrainVlm reads; nothing else (stabilization, score, server)
  // changes the trained weights.
  config::RewardConfig defining;
  defining.set_window(cfg.reward().window());
  *defining.mutable_architecture() = cfg.reward().architecture();
  *defining.mutable_training() = cfg.reward().training();
  // reward.model / reward.mineclip came after the shipped model files and
  // choose another model, not TinyClip's weights; training.prior_* came
  // later too: left out (with no prior rollouts) so the shipped files' keys
  // hold (tests/models checks them); so did server.niceness.
  // training.positive_frames came later too: left out at its default.
  std::vector<std::string> later = {"model", "mineclip", "server.niceness"};
  if (cfg.reward().training().positive_frames() == kPositiveFrames) later.push_back("training.positive_frames");
  // training.prior_positive_fraction came later still: left out at 0.
  if (cfg.reward().training().prior_positive_fraction() == 0) later.push_back("training.prior_positive_fraction");
  // training.close_* after that: left out at 0.
  if (cfg.reward().training().close_demo_episodes() == 0) later.push_back("training.close_demo_episodes");
  if (cfg.reward().training().close_near_miss_episodes() == 0) later.push_back("training.close_near_miss_episodes");
  // training.text_tuning_* after that: left out without tuning.
  if (cfg.reward().training().text_tuning_steps() == 0) {
    later.insert(later.end(), {"training.text_tuning_steps", "training.text_tuning_learning_rate"});
  }
  if (cfg.reward().training().prior_episodes() == 0) {
    later.insert(later.end(), {"training.prior_episodes", "training.prior_max_episode_steps"});
    return ConfigFingerprint(defining, later);
  }
  const std::string own = ConfigFingerprint(defining, later);
  return HashHex(Hash64(own + "/prior-" + lift::policy::PriorFingerprint(cfg)));
}

}  // namespace lift::reward
