#include "lift/actors/segments.h"

#include <cstring>

#include "lift/common/check.h"

namespace lift::actors {

SegmentBuilder::SegmentBuilder(uint32_t env_id, int height, int width, int window_h, int segment_steps)
    : env_id_(env_id),
      height_(height),
      width_(width),
      window_(window_h),
      segment_steps_(segment_steps),
      frame_bytes_(static_cast<size_t>(height) * width * 3) {
  LIFT_CHECK_MSG(window_h >= 2, "reward window H=" << window_h);
  LIFT_CHECK_MSG(segment_steps >= 1, "segment_steps=" << segment_steps);
}

void SegmentBuilder::BeginEpisode(uint64_t episode_id, const std::string& task_id, const uint8_t* first_frame) {
  episode_id_ = episode_id;
  task_id_ = task_id;
  in_episode_ = true;
  awaiting_end_ = false;
  segment_index_ = 0;
  step_ = 0;
  segment_first_ = 0;
  actions_.clear();
  log_probs_.clear();
  values_.clear();
  done_.clear();
  frames_.clear();
  frames_.emplace_back(first_frame, first_frame + frame_bytes_);
  frames_base_ = 0;
}

const uint8_t* SegmentBuilder::FrameAt(int64_t index) const {
  if (index < 0) index = 0;
  LIFT_CHECK_MSG(index >= frames_base_ && index - frames_base_ < static_cast<int64_t>(frames_.size()),
                 "frame " << index << " not held (base " << frames_base_ << ")");
  return frames_[static_cast<size_t>(index - frames_base_)].data();
}

SegmentData SegmentBuilder::Cut(bool last, float bootstrap_value) {
  SegmentData s;
  s.env_id = env_id_;
  s.seq = seq_++;
  s.task_id = task_id_;
  s.episode_id = episode_id_;
  s.segment_index = segment_index_++;
  s.last_segment = last;
  s.first_step = static_cast<uint32_t>(segment_first_);
  s.num_steps = static_cast<uint32_t>(actions_.size());
  s.context_frames = static_cast<uint32_t>(window_ - 1);
  s.height = static_cast<uint16_t>(height_);
  s.width = static_cast<uint16_t>(width_);
  s.bootstrap_value = bootstrap_value;
  s.policy_version = segment_version_;
  const int64_t first_frame = static_cast<int64_t>(segment_first_) + 1 - (window_ - 1);
  const size_t num_frames = s.num_steps + s.context_frames;
  s.frames.resize(num_frames * frame_bytes_);
  for (size_t i = 0; i < num_frames; ++i) {
    std::memcpy(s.frames.data() + i * frame_bytes_, FrameAt(first_frame + static_cast<int64_t>(i)), frame_bytes_);
  }
  s.actions.swap(actions_);
  s.log_probs.swap(log_probs_);
  s.values.swap(values_);
  s.done.swap(done_);
  actions_.clear();
  log_probs_.clear();
  values_.clear();
  done_.clear();
  segment_first_ = step_;
  // The next segment's context: s_{first'+1-(H-1)} .. s_{first'}.
  const int64_t keep_from = std::max<int64_t>(0, static_cast<int64_t>(step_) + 1 - (window_ - 1));
  while (frames_base_ < keep_from && frames_.size() > 1) {
    frames_.pop_front();
    ++frames_base_;
  }
  return s;
}

std::vector<SegmentData> SegmentBuilder::Step(uint16_t action, float log_prob, float value, uint64_t policy_version,
                                              uint8_t done, const uint8_t* next_frame) {
  LIFT_CHECK_MSG(in_episode_ && !awaiting_end_, "Step outside an episode");
  std::vector<SegmentData> out;
  if (!actions_.empty() && policy_version != segment_version_) out.push_back(Cut(false, value));
  if (actions_.empty()) segment_version_ = policy_version;
  actions_.push_back(action);
  log_probs_.push_back(log_prob);
  values_.push_back(value);
  done_.push_back(done);
  ++step_;
  frames_.emplace_back(next_frame, next_frame + frame_bytes_);
  if (done != 0) {
    awaiting_end_ = true;
  } else if (static_cast<int>(actions_.size()) >= segment_steps_) {
    // Bootstrap of a non-final segment is unused by the learner (it trains
    // on whole episodes); the next step's value is not known yet.
    out.push_back(Cut(false, 0.0f));
  }
  return out;
}

void SegmentBuilder::AbandonEpisode() {
  in_episode_ = false;
  awaiting_end_ = false;
  actions_.clear();
  log_probs_.clear();
  values_.clear();
  done_.clear();
  frames_.clear();
}

SegmentData SegmentBuilder::EndEpisode(float bootstrap_value) {
  LIFT_CHECK_MSG(awaiting_end_, "EndEpisode before the episode ended");
  SegmentData s = Cut(true, bootstrap_value);
  in_episode_ = false;
  awaiting_end_ = false;
  return s;
}

}  // namespace lift::actors
