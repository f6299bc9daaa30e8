// lift-mineclip: check and benchmark the MineCLIP reward model (docs/reward.md,
// docs/real_parts.md).
//   lift-mineclip check --model attn.pth --vocabulary bpe_simple_vocab_16e6.txt.gz [--text T]
//   lift-mineclip bench --model attn.pth --vocabulary ... [--frames N] [--reps R]
// (--config FILE takes both paths from reward.model_path /
// reward.mineclip.vocabulary instead.)
#include <time.h>
#include <algorithm>

#include <chrono>
#include <cstdio>
#include <random>

#include <torch/torch.h>

#include "lift/common/cli.h"
#include "lift/common/compute_threads.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/reward/mineclip.h"
#include "run_config.pb.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
// CPU seconds of the whole process (all threads): on a shared machine the
// wall time includes waiting for a core, the CPU time does not.
double ProcessCpu() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Stats {
  double median, lo, hi, cpu;  // wall seconds per call; cpu: median CPU seconds per call
};
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Times `fn` reps times (after one warm-up call).
template <typename F>
Stats Time(int reps, F&& fn) {
  fn();
  std::vector<double> s, c;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    const double c0 = ProcessCpu();
    fn();
    c.push_back(ProcessCpu() - c0);
    s.push_back(Since(t0));
  }
  const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
  return {Median(s), *lo, *hi, Median(c)};
}

int Bench(lift::reward::MineClip& m, int frames, int reps, bool sync_cuda) {
  torch::NoGradGuard no_grad;
  const int h = m.window();
  std::mt19937 rng(7);
  auto random_frames = [&](int n) {
    torch::Tensor t = torch::empty({n, m.frame_height(), m.frame_width(), 3}, torch::kUInt8);
    auto* p = t.data_ptr<uint8_t>();
    for (int64_t i = 0; i < t.numel(); ++i) p[i] = static_cast<uint8_t>(rng() & 0xff);
    return t;
  };
  auto sync = [&] {
    if (sync_cuda) torch::cuda::synchronize();
  };
  const torch::Tensor batch = random_frames(frames);
  const torch::Tensor window = random_frames(h);
  const torch::Tensor one = random_frames(1);
  const torch::Tensor text = m.EncodeText({"milk a cow"});
  const torch::Tensor feats = m.EncodeFrames(window).unsqueeze(0);

  std::printf("lift-mineclip bench: device %s, torch threads %d, frame batch %d frames, median [min, max] of %d\n",
              m.device().str().c_str(), lift::ComputeThreads(), frames, reps);
  auto line = [](const char* what, const Stats& st, int n_frames) {
    std::printf("  %-34s %8.4f s [%.4f, %.4f] wall, %8.4f s CPU", what, st.median, st.lo, st.hi, st.cpu);
    if (n_frames > 0)
      std::printf("  = %6.2f frames/s wall, %6.2f frames per CPU-s", n_frames / st.median, n_frames / st.cpu);
    std::printf("\n");
  };
  const Stats f = Time(reps, [&] {
    m.EncodeFrames(batch);
    sync();
  });
  line(("EncodeFrames, " + std::to_string(frames) + " frames").c_str(), f, frames);
  const Stats f1 = Time(reps, [&] {
    m.EncodeFrames(one);
    sync();
  });
  line("EncodeFrames, 1 frame", f1, 1);
  const Stats v = Time(reps, [&] {
    m.EncodeVideo(feats);
    sync();
  });
  line(("EncodeVideo, 1 window of " + std::to_string(h)).c_str(), v, 0);
  const Stats t = Time(reps, [&] {
    m.EncodeText({"shear a sheep and get some wool"});
    sync();
  });
  line("EncodeText, 1 instruction", t, 0);
  const Stats w = Time(reps, [&] {
    const torch::Tensor video = m.EncodeVideo(m.EncodeFrames(window).unsqueeze(0));
    (void)(m.LogitScale() * (video * text).sum(1)).item<float>();
  });
  line(("whole window scored (" + std::to_string(h) + " frames)").c_str(), w, h);
  std::printf("  per step, frame-once (1 frame + EncodeVideo): %.3f s wall = %.2f scored steps/s\n",
              f1.median + v.median, 1 / (f1.median + v.median));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return lift::RunMain("mineclip", [&]() -> int {
    CLI::App app{"lift-mineclip: check and benchmark the MineCLIP reward model (reward.model MINECLIP)"};
    app.require_subcommand(1, 1);
    app.fallthrough();
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    std::string model_path, vocabulary, device = "cpu";
    int threads = 0;
    app.add_option("--model", model_path, "MineCLIP checkpoint (attn.pth; default: reward.model_path)");
    app.add_option("--vocabulary", vocabulary,
                   "CLIP BPE vocabulary (bpe_simple_vocab_16e6.txt.gz; default: reward.mineclip.vocabulary)");
    app.add_option("--device", device, "cpu, cuda or cuda:N");
    app.add_option("--threads", threads, "torch threads (default: torch_threads of the config)");
    auto* check = app.add_subcommand("check", "load and verify the files, print the model's summary");
    std::string text = "milk a cow";
    check->add_option("--text", text, "an instruction to tokenize and embed");
    auto* bench = app.add_subcommand("bench", "frames/s of the image encoder, window and text costs");
    int frames = 8;
    int reps = 3;
    bench->add_option("--frames", frames, "frames per EncodeFrames call (also the frame batch)");
    bench->add_option("--reps", reps, "timed repetitions (median, min, max reported)");
    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }
    lift::config::RunConfig cfg;
    lift::LoadRunConfig(flags, &cfg);
    lift::InitLogging({"mineclip", flags.id, flags.log_level, ""});
    lift::SetComputeThreads(threads > 0 ? threads : static_cast<int>(cfg.torch_threads()));
    if (frames < 1 || reps < 1) throw std::invalid_argument("--frames and --reps must be >= 1");

    lift::reward::MineClipOptions o;
    o.checkpoint = model_path.empty() ? cfg.reward().model_path() : model_path;
    o.vocabulary = vocabulary.empty() ? cfg.reward().mineclip().vocabulary() : vocabulary;
    o.device = device;
    o.window = static_cast<int>(cfg.reward().window());
    o.frame_batch = *bench ? frames : static_cast<int>(cfg.reward().mineclip().frame_batch());
    if (o.checkpoint.empty() || o.vocabulary.empty()) {
      throw std::invalid_argument(
          "--model and --vocabulary (or a config with reward.model_path and "
          "reward.mineclip.vocabulary) are required");
    }
    const auto t0 = Clock::now();
    lift::reward::MineClip m(o);
    const double load_s = Since(t0);
    if (*bench) {
      std::printf("loaded %s in %.1f s\n", o.checkpoint.c_str(), load_s);
      return Bench(m, frames, reps, m.device().is_cuda());
    }
    torch::NoGradGuard no_grad;
    const auto ids = m.tokenizer().EncodeIds(text);
    std::string id_text;
    for (int64_t id : ids) id_text += " " + std::to_string(id);
    const torch::Tensor e = m.EncodeText({text});
    std::printf("%s: MineCLIP attn, loaded in %.1f s on %s\n", o.checkpoint.c_str(), load_s, m.device().str().c_str());
    std::printf("  vocabulary %s: %d merges, %lld ids\n", o.vocabulary.c_str(), m.tokenizer().merges(),
                static_cast<long long>(m.tokenizer().vocab_size()));
    std::printf("  window %d, frames %dx%d, embedding %d, exp(logit_scale) %.4f, hash %s\n", m.window(),
                m.frame_height(), m.frame_width(), m.embed_dim(), m.LogitScale(),
                lift::HashHex(m.content_hash()).c_str());
    std::printf("  \"%s\" -> ids%s -> embedding norm %.4f\n", text.c_str(), id_text.c_str(), e.norm().item<double>());
    return lift::kExitOk;
  });
}
