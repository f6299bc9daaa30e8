#include "lift/actors/segments.h"

#include <gtest/gtest.h>

namespace lift::actors {
namespace {

constexpr int kH = 2, kW = 3;
constexpr size_t kFrame = kH * kW * 3;

// Frame s_i is filled with the byte i.
std::vector<uint8_t> Frame(int i) { return std::vector<uint8_t>(kFrame, static_cast<uint8_t>(i)); }

struct Recorded {
  std::vector<SegmentData> segments;
};

// An episode of `steps` steps (final flag `flag`), version(t) per step.
Recorded RunEpisode(SegmentBuilder& b, int steps, uint8_t flag, uint64_t (*version)(int)) {
  Recorded run;
  b.BeginEpisode(7, "milk_cow/1", Frame(0).data());
  for (int t = 0; t < steps; ++t) {
    const uint8_t done = t + 1 == steps ? flag : 0;
    auto out = b.Step(static_cast<uint16_t>(t), -0.5f * t, 0.1f * t, version(t), done, Frame(t + 1).data());
    for (auto& s : out) run.segments.push_back(std::move(s));
  }
  EXPECT_TRUE(b.awaiting_end());
  run.segments.push_back(b.EndEpisode(3.5f));
  return run;
}

uint64_t Constant(int) { return 4; }
uint64_t ChangesAt5(int t) { return t < 5 ? 1 : 2; }

// Checks the IDL layout: frame i = s_{first+1-(H-1)+i}, clamped at 0.
void ExpectLayout(const SegmentData& s, int window) {
  ASSERT_EQ(s.context_frames, static_cast<uint32_t>(window - 1));
  ASSERT_EQ(s.frames.size(), (s.num_steps + s.context_frames) * kFrame);
  for (uint32_t i = 0; i < s.num_steps + s.context_frames; ++i) {
    const int expected = std::max(0, static_cast<int>(s.first_step) + 1 - (window - 1) + static_cast<int>(i));
    EXPECT_EQ(s.frames[i * kFrame], expected) << "frame " << i << " of segment " << s.segment_index;
    EXPECT_EQ(s.frames[i * kFrame + kFrame - 1], expected);
  }
  // The observation of step t is frame (H-2)+(t-first) = s_t.
  for (uint32_t t = 0; t < s.num_steps; ++t) {
    EXPECT_EQ(s.frames[(window - 2 + t) * kFrame], s.first_step + t);
    EXPECT_EQ(s.actions[t], s.first_step + t);
  }
}

TEST(SegmentBuilder, FrameLayoutMatchesTheIdl) {
  for (int window : {2, 4, 16}) {
    SegmentBuilder b(3, kH, kW, window, 4);
    Recorded run = RunEpisode(b, 11, 2, Constant);
    ASSERT_EQ(run.segments.size(), 3u);  // 4 + 4 + 3
    uint32_t step = 0;
    for (size_t k = 0; k < run.segments.size(); ++k) {
      const SegmentData& s = run.segments[k];
      EXPECT_EQ(s.segment_index, k);
      EXPECT_EQ(s.seq, k);
      EXPECT_EQ(s.first_step, step);
      EXPECT_EQ(s.last_segment, k + 1 == run.segments.size());
      EXPECT_EQ(s.env_id, 3u);
      EXPECT_EQ(s.policy_version, 4u);
      ExpectLayout(s, window);
      step += s.num_steps;
    }
    EXPECT_EQ(step, 11u);
    EXPECT_EQ(run.segments.back().done.back(), 2);
    EXPECT_FLOAT_EQ(run.segments.back().bootstrap_value, 3.5f);
    for (size_t k = 0; k + 1 < run.segments.size(); ++k) {
      for (uint8_t d : run.segments[k].done) EXPECT_EQ(d, 0);
    }
  }
}

TEST(SegmentBuilder, CutsAtVersionChange) {
  SegmentBuilder b(0, kH, kW, 4, 100);
  Recorded run = RunEpisode(b, 8, 1, ChangesAt5);
  ASSERT_EQ(run.segments.size(), 2u);
  EXPECT_EQ(run.segments[0].num_steps, 5u);
  EXPECT_EQ(run.segments[0].policy_version, 1u);
  EXPECT_FALSE(run.segments[0].last_segment);
  EXPECT_EQ(run.segments[1].num_steps, 3u);
  EXPECT_EQ(run.segments[1].policy_version, 2u);
  EXPECT_TRUE(run.segments[1].last_segment);
  for (auto& s : run.segments) ExpectLayout(s, 4);
}

TEST(SegmentBuilder, SeqContinuesAcrossEpisodes) {
  SegmentBuilder b(0, kH, kW, 3, 2);
  Recorded first = RunEpisode(b, 3, 2, Constant);
  Recorded second = RunEpisode(b, 2, 1, Constant);
  EXPECT_EQ(first.segments.back().seq + 1, second.segments.front().seq);
  EXPECT_EQ(second.segments.front().segment_index, 0u);
  EXPECT_EQ(second.segments.front().first_step, 0u);
  ExpectLayout(second.segments.front(), 3);
}

TEST(SegmentBuilder, AnAbandonedEpisodeWritesNothingMoreAndTheNextStartsClean) {
  SegmentBuilder b(0, kH, kW, 3, 4);
  b.BeginEpisode(1, "milk_cow/1", Frame(0).data());
  for (int t = 0; t < 6; ++t) (void)b.Step(0, 0.f, 0.f, 1, 0, Frame(t + 1).data());  // one segment cut at 4
  const uint64_t seq = b.next_seq();
  b.AbandonEpisode();
  EXPECT_FALSE(b.in_episode());
  EXPECT_EQ(b.next_seq(), seq);  // the open 2 steps are never written
  const Recorded next = RunEpisode(b, 3, 2, Constant);
  ASSERT_EQ(next.segments.size(), 1u);
  EXPECT_EQ(next.segments[0].seq, seq);
  EXPECT_EQ(next.segments[0].segment_index, 0u);
  EXPECT_EQ(next.segments[0].first_step, 0u);
  ExpectLayout(next.segments[0], 3);
}

}  // namespace
}  // namespace lift::actors
