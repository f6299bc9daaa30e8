// Scoring trajectory segments with a VideoTextModel, frame-once.
//
// A segment has T steps and T+H-1 frames (msgs/lift.idl, Trajectory): frame
// i is s_{first_step+1-(H-1)+i}. Step t's window is frames
// [t-first_step .. t-first_step+H-1], ending at s_{t+1}. Every frame is
// encoded once; the windows are views of the per-frame features.
//
// Raw score kinds (reward_config.proto RewardScore):
//   logit:   LogitScale() * cos(video_t, instruction)
//   softmax: max(p_instruction - 1/N, 0), p = softmax(LogitScale() * cos)
//            over the instruction and N-1 negatives; 0 when N == 1.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "lift/reward/video_text_model.h"

namespace lift::reward {

// A borrowed view of one segment's frames (T+H-1 frames of h*w*3 bytes).
struct SegmentView {
  const uint8_t* frames = nullptr;
  int num_steps = 0;  // T
  int height = 0;
  int width = 0;
};

// Video embeddings [sum T_i, D] of every step of every segment, in order.
// Frames of all segments are encoded in chunks of at most frame_chunk
// (each frame exactly once). REQUIRES: frames match the model's size and
// each segment carries H-1 context frames.
torch::Tensor EncodeSegmentWindows(VideoTextModel& model, const std::vector<SegmentView>& segments,
                                   int frame_chunk = 512);

// The baseline without frame reuse: all H frames of every window are
// re-encoded (`only` non-empty: just those window positions, e.g.
// TinyClip::temporal_indices(), the frames its temporal encoder reads; the
// other positions get zero features). Same numbers as EncodeSegmentWindows;
// for benchmarks and tests only.
torch::Tensor EncodeSegmentWindowsNaive(VideoTextModel& model, const std::vector<SegmentView>& segments,
                                        int windows_per_forward = 64, const std::vector<int64_t>& only = {});

// logit scores [T] of video embeddings [T, D] against text [D].
torch::Tensor LogitScores(const torch::Tensor& video, const torch::Tensor& text, double scale);
// softmax scores [T]; candidates [N, D], row 0 the instruction.
torch::Tensor SoftmaxScores(const torch::Tensor& video, const torch::Tensor& candidates, double scale);

// Convenience for tests and tools: logit scores of one segment with one
// instruction.
std::vector<float> ScoreSegment(VideoTextModel& model, const SegmentView& segment, const std::string& instruction);

}  // namespace lift::reward
