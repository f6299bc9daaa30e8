#include "lift/learner/arrivals.h"

#include <cinttypes>
#include <cstdio>
#include <string>
#include <utility>

#include "lift/common/logging.h"
#include "lift/dds/checks.h"
#include "lift/dds/seq.h"

namespace lift::learner {

Arrivals::Arrivals(ArrivalLimits limits, Counters* counters) : limits_(std::move(limits)), counters_(counters) {}

std::optional<Segment> Arrivals::AcceptTrajectory(const lift_msgs_Trajectory& t) {
  // A refused segment of the run still took its seq: it is received, not a gap.
  if (dds::GetString(t.run_id) == limits_.run_id) TrackSequence(t);
  Status s = dds::CheckTrajectory(t, limits_.run_id, limits_.num_actions);
  if (s.ok() && t.context_frames < 1) s = Status::InvalidArgument("bad_size: no context frames");
  if (s.ok() && (t.height != limits_.height || t.width != limits_.width)) {
    s = Status::InvalidArgument("bad_size: frame size differs from the policy's");
  }
  if (!s.ok()) {
    const std::string reason = dds::DropReason(s);
    Log()->warn("trajectory from actor {} dropped: {}", t.actor_id, s.ToString());
    CountRefusedSegment(counters_, reason.empty() ? "bad_value" : reason);
    return std::nullopt;
  }
  counters_->Add("env_steps.received", t.num_steps);
  return SegmentFromWire(wire::FromSample(t));
}

void Arrivals::TrackSequence(const lift_msgs_Trajectory& t) {
  const auto stream = std::make_tuple(t.actor_id, t.env_id, t.incarnation);
  const auto it = streams_.find(stream);
  if (it == streams_.end()) {
    if (t.seq > 0) counters_->Add(kSeqBeforeFirstCounter, t.seq);
    streams_.emplace(stream, Seen{t.seq, t.seq, 1});
    return;
  }
  Seen& seen = it->second;
  // A seq at or behind the last one is a duplicate (the joiner ignores it).
  if (t.seq <= seen.last) return;
  if (t.seq > seen.last + 1) {
    const uint64_t missing = t.seq - seen.last - 1;
    counters_->Add(kSeqGapCounter, missing);
    Log()->warn("trajectory stream actor {} env {}: {} segment(s) missing before seq {}", t.actor_id, t.env_id, missing,
                t.seq);
  }
  seen.last = t.seq;
  ++seen.received;
}

std::vector<Arrivals::Stream> Arrivals::Streams() const {
  std::vector<Stream> out;
  out.reserve(streams_.size());
  for (const auto& [key, seen] : streams_) {
    out.push_back({std::get<0>(key), std::get<1>(key), std::get<2>(key), seen.first, seen.last, seen.received});
  }
  return out;
}

std::string StreamsCsv(const std::vector<Arrivals::Stream>& streams) {
  std::string csv = "actor,env,incarnation,first_seq,last_seq,received\n";
  char line[128];
  for (const Arrivals::Stream& s : streams) {
    std::snprintf(line, sizeof(line), "%u,%u,%016" PRIx64 ",%" PRIu64 ",%" PRIu64 ",%" PRIu64 "\n", s.actor_id,
                  s.env_id, s.incarnation, s.first_seq, s.last_seq, s.received);
    csv += line;
  }
  return csv;
}

std::optional<SegmentReward> Arrivals::AcceptReward(const lift_msgs_Reward& r) {
  if (Status s = dds::CheckReward(r, limits_.run_id); !s.ok()) {
    counters_->Add("ignored.bad_reward");
    Log()->warn("reward from server {} for actor {} dropped: {}", r.reward_server_id, r.actor_id, s.ToString());
    return std::nullopt;
  }
  return RewardFromWire(wire::FromSample(r));
}

Segment SegmentFromWire(wire::Trajectory&& t) {
  Segment s;
  s.key = {t.actor_id, t.env_id, t.incarnation, t.seq};
  s.task_id = std::move(t.task_id);
  s.episode_id = t.episode_id;
  s.segment_index = t.segment_index;
  s.last_segment = t.last_segment;
  s.first_step = t.first_step;
  s.num_steps = t.num_steps;
  s.height = t.height;
  s.width = t.width;
  const size_t frame = static_cast<size_t>(t.height) * t.width * 3;
  // The observation of step first+i is frame (H-2)+i = context-1+i.
  const size_t offset = (t.context_frames - 1) * frame;
  s.observations.assign(t.frames.begin() + static_cast<std::ptrdiff_t>(offset),
                        t.frames.begin() + static_cast<std::ptrdiff_t>(offset + t.num_steps * frame));
  s.actions = std::move(t.actions);
  s.log_probs = std::move(t.log_probs);
  s.values = std::move(t.values);
  s.done = std::move(t.done);
  s.bootstrap_value = t.bootstrap_value;
  s.policy_version = t.policy_version;
  s.success_counters = std::move(t.success_counters);
  return s;
}

SegmentReward RewardFromWire(wire::Reward&& r) {
  SegmentReward out;
  out.key = {r.actor_id, r.env_id, r.incarnation, r.seq};
  out.episode_id = r.episode_id;
  out.segment_index = r.segment_index;
  out.reward_server_id = r.reward_server_id;
  out.reward_model_hash = r.reward_model_hash;
  out.scores = std::move(r.scores);
  return out;
}

}  // namespace lift::learner
