#include "lift/learner/joiner.h"

#include <algorithm>
#include <utility>

#include "lift/common/logging.h"

namespace lift::learner {

namespace {
constexpr uint8_t kContinues = 0;  // lift_msgs kStepContinues
constexpr uint8_t kTerminal = 1;   // kStepTerminal
constexpr uint8_t kTruncated = 2;  // kStepTruncated

EpisodeKey EpisodeOf(const SegmentKey& k, uint64_t episode_id) {
  return EpisodeKey{k.actor_id, k.env_id, k.incarnation, episode_id};
}
}  // namespace

std::string DroppedCounter(const std::string& reason) { return "dropped." + reason; }

const std::vector<std::string>& AllDropReasons() {
  static const std::vector<std::string> reasons = {
      "no_reward",    "stale",   "version_ahead", "episode_gap", "episode_timeout", "actor_restarted", "bad_episode",
      "unknown_task", "surplus", "superseded",    "overflow",    "bad_size",        "bad_value",       "wrong_run"};
  return reasons;
}

Joiner::Joiner(const JoinerOptions& options, Counters* counters) : options_(options), counters_(counters) {}

bool Joiner::Stale(uint64_t version) const { return version + options_.max_policy_lag < version_; }

void Joiner::Drop(const std::string& reason, uint64_t n) {
  if (n > 0) counters_->Add(DroppedCounter(reason), n);
}

void CountRefusedSegment(Counters* counters, const std::string& reason) {
  counters->Add(kReceived);
  counters->Add(DroppedCounter(reason));
}

void Joiner::Finish(const SegmentKey& key, Finished how, Clock::time_point now) { finished_[key] = {how, now}; }

void Joiner::NoteIncarnation(uint32_t actor_id, uint64_t incarnation, Clock::time_point now) {
  auto it = incarnation_.find(actor_id);
  if (it != incarnation_.end() && it->second == incarnation) return;
  const bool restarted = it != incarnation_.end();
  incarnation_[actor_id] = incarnation;
  if (!restarted) return;
  Log()->warn("actor {} restarted (incarnation {:016x}): dropping its unfinished work", actor_id, incarnation);
  // The old process is gone: what it left half-done never completes.
  for (auto e = episodes_.begin(); e != episodes_.end();) {
    if (e->first.actor_id == actor_id && e->first.incarnation != incarnation) {
      const EpisodeKey key = e->first;
      ++e;
      DropEpisode(key, "actor_restarted", now);
    } else {
      ++e;
    }
  }
  for (auto s = segments_.begin(); s != segments_.end();) {
    if (s->first.actor_id == actor_id && s->first.incarnation != incarnation) {
      Drop("actor_restarted");
      Finish(s->first, Finished::kDropped, now);
      s = segments_.erase(s);
    } else {
      ++s;
    }
  }
}

void Joiner::AddSegment(Segment segment, Clock::time_point now) {
  const SegmentKey key = segment.key;
  if (finished_.count(key) || segments_.count(key)) {
    counters_->Add("ignored.duplicate_segment");
    return;
  }
  counters_->Add(kReceived);
  NoteIncarnation(key.actor_id, key.incarnation, now);
  if (incarnation_[key.actor_id] != key.incarnation) {
    // A straggler of an older incarnation.
    Drop("actor_restarted");
    Finish(key, Finished::kDropped, now);
    return;
  }
  const EpisodeKey ekey = EpisodeOf(key, segment.episode_id);
  auto fail = [&](const std::string& reason) {
    Drop(reason);
    Finish(key, Finished::kDropped, now);
    rewards_.erase(key);
    if (!broken_.count(ekey)) DropEpisode(ekey, "episode_gap", now);
  };
  if (broken_.count(ekey)) {
    Drop("episode_gap");
    Finish(key, Finished::kDropped, now);
    rewards_.erase(key);
    return;
  }
  if (segment.policy_version > version_) return fail("version_ahead");
  if (Stale(segment.policy_version)) return fail("stale");
  auto r = rewards_.find(key);
  if (r != rewards_.end()) {
    std::vector<float> scores = std::move(r->second.reward.scores);
    rewards_.erase(r);
    if (scores.size() != segment.num_steps) return fail("bad_size");
    Join(std::move(segment), std::move(scores), now);
    return;
  }
  if (segments_.size() >= options_.max_pending_segments) return fail("overflow");
  segments_.emplace(key, PendingSegment{std::move(segment), now});
}

void Joiner::AddReward(SegmentReward reward, Clock::time_point now) {
  const SegmentKey key = reward.key;
  auto f = finished_.find(key);
  if (f != finished_.end()) {
    counters_->Add(f->second.first == Finished::kJoined ? "ignored.duplicate_reward" : "ignored.late_reward");
    return;
  }
  if (rewards_.count(key)) {
    counters_->Add("ignored.duplicate_reward");
    return;
  }
  auto s = segments_.find(key);
  if (s == segments_.end()) {
    // Reward first (a fast reward server can beat the learner's reader).
    rewards_.emplace(key, PendingReward{std::move(reward), now});
    return;
  }
  Segment segment = std::move(s->second.segment);
  segments_.erase(s);
  if (reward.scores.size() != segment.num_steps) {
    Drop("bad_size");
    Finish(key, Finished::kDropped, now);
    DropEpisode(EpisodeOf(key, segment.episode_id), "episode_gap", now);
    return;
  }
  Join(std::move(segment), std::move(reward.scores), now);
}

void Joiner::Join(Segment segment, std::vector<float> scores, Clock::time_point now) {
  const SegmentKey key = segment.key;
  const EpisodeKey ekey = EpisodeOf(key, segment.episode_id);
  Finish(key, Finished::kJoined, now);
  PartialEpisode& ep = episodes_[ekey];
  ep.last_activity = now;
  const uint32_t index = segment.segment_index;
  if (ep.segments.count(index) || (ep.last_index >= 0 && index > ep.last_index) ||
      (segment.last_segment && ep.last_index >= 0 && index != ep.last_index)) {
    // Two segments claim the same place: the actor's numbering is broken.
    Drop("bad_episode");
    Finish(key, Finished::kDropped, now);
    DropEpisode(ekey, "bad_episode", now);
    return;
  }
  if (segment.last_segment) ep.last_index = index;
  ep.segments.emplace(index, Joined{std::move(segment), std::move(scores)});
  TryComplete(ekey, now);
}

void Joiner::TryComplete(const EpisodeKey& ekey, Clock::time_point now) {
  auto it = episodes_.find(ekey);
  if (it == episodes_.end()) return;
  PartialEpisode& ep = it->second;
  if (ep.last_index < 0 || ep.segments.size() != static_cast<size_t>(ep.last_index + 1)) return;

  JoinedEpisode out;
  out.key = ekey;
  const Segment& first = ep.segments.begin()->second.segment;
  out.task_id = first.task_id;
  out.height = first.height;
  out.width = first.width;
  out.policy_version = first.policy_version;
  out.newest_policy_version = first.policy_version;
  bool consistent = true;
  uint32_t step = 0;
  for (auto& [index, joined] : ep.segments) {
    Segment& s = joined.segment;
    const bool last = static_cast<int64_t>(index) == ep.last_index;
    const size_t frame = static_cast<size_t>(s.height) * s.width * 3;
    if (s.first_step != step || s.task_id != out.task_id || s.height != out.height || s.width != out.width ||
        s.observations.size() != frame * s.num_steps) {
      consistent = false;
      break;
    }
    for (uint32_t t = 0; t < s.num_steps; ++t) {
      const bool final_step = last && t + 1 == s.num_steps;
      if (s.done[t] != kContinues && !final_step) consistent = false;
    }
    step += s.num_steps;
    out.policy_version = std::min(out.policy_version, s.policy_version);
    out.newest_policy_version = std::max(out.newest_policy_version, s.policy_version);
    out.observations.insert(out.observations.end(), s.observations.begin(), s.observations.end());
    out.actions.insert(out.actions.end(), s.actions.begin(), s.actions.end());
    out.log_probs.insert(out.log_probs.end(), s.log_probs.begin(), s.log_probs.end());
    out.values.insert(out.values.end(), s.values.begin(), s.values.end());
    out.raw_rewards.insert(out.raw_rewards.end(), joined.scores.begin(), joined.scores.end());
    if (last) {
      const uint8_t flag = s.num_steps > 0 ? s.done[s.num_steps - 1] : kContinues;
      out.terminal = flag == kTerminal;
      out.truncated = flag == kTruncated;
      out.bootstrap_value = s.bootstrap_value;
      out.success_counters = s.success_counters;
    }
  }
  out.num_segments = static_cast<uint32_t>(ep.segments.size());
  // The last step must end the episode one way or the other.
  if (!out.terminal && !out.truncated) consistent = false;
  if (!consistent || out.actions.empty()) {
    Drop("bad_episode", ep.segments.size());
    episodes_.erase(it);
    broken_[ekey] = now;
    return;
  }
  episodes_.erase(it);
  complete_.push_back(std::move(out));
}

void Joiner::DropEpisode(const EpisodeKey& ekey, const std::string& reason, Clock::time_point now) {
  broken_[ekey] = now;
  auto it = episodes_.find(ekey);
  if (it != episodes_.end()) {
    Drop(reason, it->second.segments.size());
    episodes_.erase(it);
  }
  // Unjoined siblings waiting for rewards are useless now.
  for (auto s = segments_.begin(); s != segments_.end();) {
    const Segment& seg = s->second.segment;
    const EpisodeKey sibling = EpisodeOf(seg.key, seg.episode_id);
    if (sibling < ekey || ekey < sibling) {
      ++s;
      continue;
    }
    Drop(reason);
    Finish(s->first, Finished::kDropped, now);
    s = segments_.erase(s);
  }
}

void Joiner::Expire(Clock::time_point now) {
  std::vector<SegmentKey> overdue;
  for (const auto& [key, pending] : segments_) {
    if (now - pending.arrived >= options_.join_deadline) overdue.push_back(key);
  }
  for (const SegmentKey& key : overdue) {
    auto s = segments_.find(key);
    if (s == segments_.end()) continue;  // dropped with an earlier sibling
    const EpisodeKey ekey = EpisodeOf(key, s->second.segment.episode_id);
    Drop("no_reward");
    Finish(key, Finished::kDropped, now);
    segments_.erase(s);
    DropEpisode(ekey, "episode_gap", now);
  }
  for (auto r = rewards_.begin(); r != rewards_.end();) {
    if (now - r->second.arrived >= options_.join_deadline) {
      counters_->Add("ignored.orphan_reward");
      r = rewards_.erase(r);
    } else {
      ++r;
    }
  }
  for (auto e = episodes_.begin(); e != episodes_.end();) {
    if (now - e->second.last_activity >= options_.episode_deadline) {
      const EpisodeKey key = e->first;
      ++e;
      DropEpisode(key, "episode_timeout", now);
    } else {
      ++e;
    }
  }
  // Remember finished keys and broken episodes long enough for any repeat
  // or straggler to arrive, then forget them (bounded memory).
  const auto keep = 4 * std::max(options_.join_deadline, options_.episode_deadline);
  for (auto f = finished_.begin(); f != finished_.end();) {
    f = now - f->second.second > keep ? finished_.erase(f) : std::next(f);
  }
  for (auto b = broken_.begin(); b != broken_.end();) {
    b = now - b->second > keep ? broken_.erase(b) : std::next(b);
  }
}

std::vector<JoinedEpisode> Joiner::TakeEpisodes() {
  std::vector<JoinedEpisode> out;
  out.swap(complete_);
  return out;
}

size_t Joiner::PendingSegments() const {
  size_t n = segments_.size();
  for (const auto& [key, ep] : episodes_) n += ep.segments.size();
  for (const auto& e : complete_) n += e.num_segments;
  return n;
}

IterationBatch::IterationBatch(std::vector<std::string> task_ids, bool async, Counters* counters)
    : task_ids_(std::move(task_ids)), known_(task_ids_.begin(), task_ids_.end()), async_(async), counters_(counters) {}

void IterationBatch::Offer(JoinedEpisode episode, uint64_t current_version, uint32_t max_policy_lag) {
  const uint64_t n = episode.num_segments;
  if (!known_.count(episode.task_id)) {
    counters_->Add(DroppedCounter("unknown_task"), n);
    return;
  }
  if (episode.policy_version + max_policy_lag < current_version) {
    counters_->Add(DroppedCounter("stale"), n);
    return;
  }
  auto it = held_.find(episode.task_id);
  if (it == held_.end()) {
    held_.emplace(episode.task_id, std::move(episode));
    return;
  }
  // Sync: the first episode of a task stays, unless one of a newer version
  // comes (with rounds ahead, the first may lag a version).
  if (!async_ && episode.policy_version <= it->second.policy_version) {
    counters_->Add(DroppedCounter("surplus"), n);
    return;
  }
  counters_->Add(DroppedCounter("superseded"), it->second.num_segments);
  it->second = std::move(episode);
}

void IterationBatch::DropStale(uint64_t current_version, uint32_t max_policy_lag) {
  for (auto it = held_.begin(); it != held_.end();) {
    if (it->second.policy_version + max_policy_lag < current_version) {
      counters_->Add(DroppedCounter("stale"), it->second.num_segments);
      it = held_.erase(it);
    } else {
      ++it;
    }
  }
}

std::vector<JoinedEpisode> IterationBatch::TakeAndMarkUsed() {
  std::vector<JoinedEpisode> out;
  out.reserve(held_.size());
  for (const auto& id : task_ids_) {
    auto it = held_.find(id);
    if (it == held_.end()) continue;
    counters_->Add(kUsed, it->second.num_segments);
    out.push_back(std::move(it->second));
  }
  held_.clear();
  return out;
}

const JoinedEpisode* IterationBatch::Held(const std::string& task_id) const {
  auto it = held_.find(task_id);
  return it == held_.end() ? nullptr : &it->second;
}

size_t IterationBatch::PendingSegments() const {
  size_t n = 0;
  for (const auto& [id, e] : held_) n += e.num_segments;
  return n;
}

}  // namespace lift::learner
