// lift-vlm: train, evaluate and benchmark the video-text reward model
// (docs/reward.md).
//   lift-vlm train  --config FILE --out PATH [--metrics DIR] [--steps N] [--half]
//   lift-vlm report --model PATH [--instructions FILE] --out DIR
//   lift-vlm init   --out PATH [--seed N]         (random weights, for tests)
//   lift-vlm bench  [--model PATH] [--segments N] [--steps T]
//   lift-vlm fingerprint --config FILE   (cache key of the model it defines)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>

#include <torch/torch.h>

#include "lift/common/cli.h"
#include "lift/common/compute_threads.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/reward/scoring.h"
#include "lift/reward/vlm_tools.h"
#include "run_config.pb.h"

namespace {

using Clock = std::chrono::steady_clock;

double Median3(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int Bench(lift::reward::VideoTextModel& model, int segments, int steps, int batch, int reps, bool frame_once_only) {
  torch::NoGradGuard no_grad;
  const int h = model.window();
  const size_t fb = static_cast<size_t>(model.frame_height()) * model.frame_width() * 3;
  std::mt19937 rng(1);
  std::vector<std::vector<uint8_t>> data(segments);
  std::vector<lift::reward::SegmentView> views;
  for (auto& d : data) {
    d.resize((steps + h - 1) * fb);
    for (auto& b : d) b = static_cast<uint8_t>(rng() & 0xff);
    views.push_back({d.data(), steps, model.frame_height(), model.frame_width()});
  }
  auto run = [&](auto&& fn) {
    std::vector<double> rates;
    for (int r = 0; r < reps; ++r) {
      const auto t0 = Clock::now();
      for (int i = 0; i < segments; i += batch) {
        std::vector<lift::reward::SegmentView> b(views.begin() + i, views.begin() + std::min(segments, i + batch));
        fn(b);
      }
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      rates.push_back(static_cast<double>(segments) * steps / s);
    }
    return Median3(rates);
  };
  const double frame_once = run([&](const auto& b) { lift::reward::EncodeSegmentWindows(model, b, 512); });
  std::printf("lift-vlm bench: %d segments x %d steps (H=%d), batches of %d segments, torch threads %d, median of %d\n",
              segments, steps, h, batch, lift::ComputeThreads(), reps);
  std::printf("  frame-once (batched encoder forward): %9.0f scored steps/s\n", frame_once);
  if (frame_once_only) return 0;
  const double naive = run([&](const auto& b) { lift::reward::EncodeSegmentWindowsNaive(model, b, 64); });
  double naive_used = 0;
  if (auto* tiny = dynamic_cast<lift::reward::TinyClip*>(&model)) {
    naive_used =
        run([&](const auto& b) { lift::reward::EncodeSegmentWindowsNaive(model, b, 64, tiny->temporal_indices()); });
  }
  std::printf("  naive, all H frames re-encoded:       %9.0f scored steps/s  (frame-once is %.1fx faster)\n", naive,
              frame_once / naive);
  if (naive_used > 0) {
    std::printf("  naive, only the frames the model reads:%8.0f scored steps/s  (frame-once is %.1fx faster)\n",
                naive_used, frame_once / naive_used);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return lift::RunMain("vlm", [&]() -> int {
    CLI::App app{"lift-vlm: the video-text reward model (train, tune-text, report, init, bench)"};
    // At most one subcommand; none is fine for --help-config. Options of
    // the parent (--config, --set, ...) are accepted after the subcommand.
    app.require_subcommand(0, 1);
    app.fallthrough();
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    int threads = 0;
    app.add_option("--threads", threads, "torch threads (default: torch_threads of the config)");

    auto* train = app.add_subcommand("train", "build the clip data set from the world and train contrastively");
    std::string out;
    std::string metrics_dir;
    int steps = -1;
    train->add_option("--out", out, "checkpoint path")->required();
    train->add_option("--metrics", metrics_dir, "TensorBoard + CSV directory (default: <out>.metrics)");
    train->add_option("--steps", steps, "override reward.training.steps");
    std::string prior_path;
    train->add_option("--prior", prior_path,
                      "behaviour prior blob for reward.training.prior_episodes > 0 (default: learner.prior_path)");
    bool half = false;
    train->add_flag("--half", half,
                    "store the weights in float16 (half the file; loaded back as float32: the shipped models)");

    auto* tune = app.add_subcommand(
        "tune-text",
        "tune a trained model's text tower so rewordings read as their task (reward.training.text_tuning_*)");
    std::string tune_model, tune_out;
    tune->add_option("--model", tune_model, "the trained checkpoint")->required();
    tune->add_option("--out", tune_out, "the tuned checkpoint")->required();
    bool tune_half = false;
    tune->add_flag("--half", tune_half, "store the weights in float16 (as `train --half`)");

    auto* report = app.add_subcommand("report", "reward quality on held-out world seeds: ROC-AUC, R@1, plots");
    std::string model_path;
    std::string instructions;
    std::string out_dir;
    int world_seeds = 5;
    report->add_option("--model", model_path, "checkpoint")->required();
    report->add_option("--instructions", instructions, "CSV of task,instruction to evaluate too");
    report->add_option("--out", out_dir, "output directory (report.md, PNG plots)")->required();
    report->add_option("--world-seeds", world_seeds, "held-out world seeds per setup");

    auto* init = app.add_subcommand("init", "write a randomly initialized model (tests, benchmarks)");
    std::string init_out;
    uint64_t seed = 1;
    init->add_option("--out", init_out, "checkpoint path")->required();
    init->add_option("--seed", seed, "initialization seed");

    auto* bench = app.add_subcommand("bench", "scored steps/s: frame-once vs naive re-encoding");
    std::string bench_model;
    int segments = 32;
    int bench_steps = 50;
    int batch = 16;
    int reps = 3;
    bench->add_option("--model", bench_model, "checkpoint (default: random init of the config's architecture)");
    bench->add_option("--segments", segments, "segments per repetition");
    bench->add_option("--steps", bench_steps, "steps per segment");
    bench->add_option("--batch", batch, "segments per batch");
    bench->add_option("--reps", reps, "repetitions (median reported)");
    bool frame_once_only = false;
    bench->add_flag("--frame-once-only", frame_once_only, "skip the naive baselines");

    auto* fingerprint = app.add_subcommand(
        "fingerprint", "print the cache key of the model the config defines (reward.window, architecture, training)");
    bool needs_prior = false;
    fingerprint->add_flag("--needs-prior", needs_prior,
                          "print 1 when training this model needs the behaviour prior "
                          "(reward.training.prior_episodes > 0), else 0");

    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }
    if (app.get_subcommands().empty()) {
      std::fprintf(stderr,
                   "%s\nlift-vlm: a subcommand is required (train, tune-text, report, init, bench, fingerprint)\n",
                   app.help().c_str());
      return lift::kExitUsage;
    }
    lift::config::RunConfig cfg;
    lift::LoadRunConfig(flags, &cfg);
    if (*fingerprint && needs_prior) {
      std::printf("%d\n", cfg.reward().training().prior_episodes() > 0 ? 1 : 0);
      return lift::kExitOk;
    }
    if (*fingerprint) {
      std::printf("%s\n", lift::reward::VlmFingerprint(cfg).c_str());
      return lift::kExitOk;
    }
    lift::InitLogging({"vlm", flags.id, flags.log_level, ""});
    lift::SetComputeThreads(threads > 0 ? threads : static_cast<int>(cfg.torch_threads()));

    if (*train) {
      lift::reward::TrainOptions o;
      o.out_path = out;
      o.metrics_dir = metrics_dir.empty() ? out + ".metrics" : metrics_dir;
      o.steps_override = steps;
      o.prior_path = prior_path.empty() ? cfg.learner().prior_path() : prior_path;
      o.half = half;
      const auto r = lift::reward::TrainVlm(cfg.reward(), o);
      std::printf("trained %s: %d steps in %.0f s (+%.0f s data), %.0f clips/s, %.3f CPU s/step, loss %.3f, hash %s\n",
                  out.c_str(), r.steps, r.seconds, r.data_seconds, r.clips_per_s, r.cpu_seconds / std::max(1, r.steps),
                  r.final_loss, lift::HashHex(r.content_hash).c_str());
      return lift::kExitOk;
    }
    if (*tune) {
      const auto& tc = cfg.reward().training();
      if (tc.text_tuning_steps() == 0) throw std::invalid_argument("tune-text: reward.training.text_tuning_steps is 0");
      lift::reward::ExpectedModel expected{cfg.reward().architecture(), static_cast<int>(cfg.reward().window())};
      auto model = lift::reward::LoadTinyClip(tune_model, &expected);
      const auto r = lift::reward::TuneTextTower(*model, static_cast<int>(tc.text_tuning_steps()),
                                                 tc.text_tuning_learning_rate(), tc.seed());
      lift::reward::SaveTinyClip(*model, tune_out,
                                 fmt::format("lift-vlm tune-text: {} steps from {}", r.steps, tune_model),
                                 tune_half ? lift::reward::Storage::kHalf : lift::reward::Storage::kFloat32);
      std::printf(
          "tuned %s -> %s: composed rewordings R@1 %.3f -> %.3f, held-out paraphrases %.3f -> %.3f, training "
          "paraphrases keep cosine >= %.4f, the 8 instructions >= %.4f, hash %s\n",
          tune_model.c_str(), tune_out.c_str(), r.composed_r1_before, r.composed_r1_after, r.held_out_r1_before,
          r.held_out_r1_after, r.min_anchor_cosine, r.min_instruction_cosine,
          lift::HashHex(lift::reward::LoadTinyClip(tune_out)->content_hash()).c_str());
      return lift::kExitOk;
    }
    if (*report) {
      lift::reward::ReportOptions o;
      o.model_path = model_path;
      o.out_dir = out_dir;
      o.instructions_csv = instructions;
      o.world_seeds = world_seeds;
      const auto r = lift::reward::WriteVlmReport(cfg.reward(), o);
      std::printf("report %s: mean ROC-AUC %.3f, R@1 %.3f, R@1 (held-out paraphrases) %.3f, recommended b %.2f\n",
                  r.report_path.c_str(), r.mean_auc, r.r1, r.r1_paraphrase, r.recommended_b);
      return lift::kExitOk;
    }
    if (*init) {
      lift::reward::TinyClip m(cfg.reward().architecture(), static_cast<int>(cfg.reward().window()), seed);
      lift::reward::SaveTinyClip(m, init_out, "lift-vlm init --seed " + std::to_string(seed));
      std::printf("wrote %s (random init, hash %s)\n", init_out.c_str(), lift::HashHex(m.content_hash()).c_str());
      return lift::kExitOk;
    }
    std::unique_ptr<lift::reward::VideoTextModel> m;
    if (bench_model.empty()) {
      m = std::make_unique<lift::reward::TinyClip>(cfg.reward().architecture(), static_cast<int>(cfg.reward().window()),
                                                   1);
    } else {
      m = lift::reward::LoadRewardModel(bench_model, cfg.reward());
    }
    if (segments < 1 || bench_steps < 1 || batch < 1 || reps < 1) {
      throw std::invalid_argument("bench: --segments, --steps, --batch, --reps must be >= 1");
    }
    return Bench(*m, segments, bench_steps, batch, reps, frame_once_only);
  });
}
