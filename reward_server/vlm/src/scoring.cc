#include "lift/reward/scoring.h"

#include <stdexcept>

namespace lift::reward {
namespace {

void CheckSegment(const VideoTextModel& model, const SegmentView& s) {
  if (s.frames == nullptr || s.num_steps <= 0 || s.height != model.frame_height() || s.width != model.frame_width()) {
    throw std::invalid_argument("segment frames do not match the model (" + std::to_string(s.height) + "x" +
                                std::to_string(s.width) + ", T=" + std::to_string(s.num_steps) + ")");
  }
}

torch::Tensor FramesTensor(const SegmentView& s, int64_t first, int64_t count) {
  const int64_t frame_bytes = int64_t{s.height} * s.width * 3;
  // from_blob does not copy: the encoder reads the segment's own buffer.
  return torch::from_blob(const_cast<uint8_t*>(s.frames) + first * frame_bytes, {count, s.height, s.width, 3},
                          torch::kUInt8);
}

}  // namespace

torch::Tensor EncodeSegmentWindows(VideoTextModel& model, const std::vector<SegmentView>& segments, int frame_chunk) {
  const int64_t h = model.window();
  if (segments.empty()) return torch::zeros({0, model.embed_dim()});
  if (frame_chunk < 1) frame_chunk = 1;
  for (const auto& s : segments) CheckSegment(model, s);
  // 1. Per-frame features of every frame of every segment, in chunks that
  //    may straddle segments.
  std::vector<torch::Tensor> pieces;
  int64_t total_frames = 0;
  for (const auto& s : segments) total_frames += s.num_steps + h - 1;
  torch::Tensor buffer = torch::empty(
      {std::min<int64_t>(frame_chunk, total_frames), segments[0].height, segments[0].width, 3}, torch::kUInt8);
  std::vector<torch::Tensor> features;
  int64_t filled = 0;
  auto flush = [&]() {
    if (filled == 0) return;
    features.push_back(model.EncodeFrames(buffer.narrow(0, 0, filled)));
    filled = 0;
  };
  for (const auto& s : segments) {
    const int64_t n = s.num_steps + h - 1;
    int64_t done = 0;
    while (done < n) {
      const int64_t take = std::min<int64_t>(n - done, buffer.size(0) - filled);
      buffer.narrow(0, filled, take).copy_(FramesTensor(s, done, take));
      filled += take;
      done += take;
      if (filled == buffer.size(0)) flush();
    }
  }
  flush();
  const torch::Tensor all = torch::cat(features, 0);  // [total_frames, F]
  // 2. Windows as views of the features: step t uses frames t..t+H-1.
  std::vector<torch::Tensor> windows;
  int64_t offset = 0;
  for (const auto& s : segments) {
    const int64_t n = s.num_steps + h - 1;
    // unfold -> [T, F, H]; permute to [T, H, F].
    windows.push_back(all.narrow(0, offset, n).unfold(0, h, 1).permute({0, 2, 1}));
    offset += n;
  }
  const torch::Tensor stacked = torch::cat(windows, 0).contiguous();  // [sum T, H, F]
  // 3. Temporal encoder in chunks of windows.
  std::vector<torch::Tensor> out;
  const int64_t window_chunk = std::max<int64_t>(1, frame_chunk);
  for (int64_t i = 0; i < stacked.size(0); i += window_chunk) {
    out.push_back(model.EncodeVideo(stacked.narrow(0, i, std::min(window_chunk, stacked.size(0) - i))));
  }
  return torch::cat(out, 0);
}

torch::Tensor EncodeSegmentWindowsNaive(VideoTextModel& model, const std::vector<SegmentView>& segments,
                                        int windows_per_forward, const std::vector<int64_t>& only) {
  const int64_t h = model.window();
  std::vector<torch::Tensor> out;
  if (windows_per_forward < 1) windows_per_forward = 1;
  for (const auto& s : segments) {
    CheckSegment(model, s);
    for (int64_t t0 = 0; t0 < s.num_steps; t0 += windows_per_forward) {
      const int64_t nb = std::min<int64_t>(windows_per_forward, s.num_steps - t0);
      torch::Tensor feats;
      if (only.empty()) {
        std::vector<torch::Tensor> frames;
        for (int64_t t = t0; t < t0 + nb; ++t) frames.push_back(FramesTensor(s, t, h));
        feats = model.EncodeFrames(torch::cat(frames, 0)).view({nb, h, -1});
      } else {
        std::vector<torch::Tensor> frames;
        for (int64_t t = t0; t < t0 + nb; ++t) {
          for (int64_t j : only) frames.push_back(FramesTensor(s, t + j, 1));
        }
        const torch::Tensor used =
            model.EncodeFrames(torch::cat(frames, 0)).view({nb, static_cast<int64_t>(only.size()), -1});
        feats = torch::zeros({nb, h, used.size(2)});
        feats.index_copy_(1, torch::tensor(only, torch::kInt64), used);
      }
      out.push_back(model.EncodeVideo(feats));
    }
  }
  if (out.empty()) return torch::zeros({0, model.embed_dim()});
  return torch::cat(out, 0);
}

torch::Tensor LogitScores(const torch::Tensor& video, const torch::Tensor& text, double scale) {
  return video.matmul(text.view({-1})).mul(scale);
}

torch::Tensor SoftmaxScores(const torch::Tensor& video, const torch::Tensor& candidates, double scale) {
  const int64_t n = candidates.size(0);
  if (n <= 1) return torch::zeros({video.size(0)});
  const torch::Tensor p = torch::softmax(video.matmul(candidates.t()).mul(scale), 1);
  return (p.select(1, 0) - 1.0 / static_cast<double>(n)).clamp_min(0.0);
}

std::vector<float> ScoreSegment(VideoTextModel& model, const SegmentView& segment, const std::string& instruction) {
  torch::NoGradGuard no_grad;
  const torch::Tensor video = EncodeSegmentWindows(model, {segment});
  const torch::Tensor text = model.EncodeText({instruction});
  const torch::Tensor scores = LogitScores(video, text, model.LogitScale()).contiguous();
  return std::vector<float>(scores.data_ptr<float>(), scores.data_ptr<float>() + scores.numel());
}

}  // namespace lift::reward
