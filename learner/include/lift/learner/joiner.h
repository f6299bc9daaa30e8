// Joining Trajectory segments with their Reward samples, assembling whole
// episodes, and collecting one episode per training task per iteration.
// Plain C++ (no DDS, no torch): the learner process feeds it from its DDS
// readers; tests feed it directly.
//
// Data flow:  AddSegment / AddReward -> (key match) -> joined segment ->
//             per-episode assembly (segment_index 0..last, in order) ->
//             TakeEpisodes() -> IterationBatch::Offer -> Take() -> PPO.
//
// Accounting (the contract the end-to-end test checks): every unique
// segment that arrives is counted once in "segments.received" and ends in
// exactly one of: "segments.used" (IterationBatch::MarkUsed), a
// "dropped.<reason>" counter, or still pending (PendingSegments()). Repeated
// samples are counted under "ignored.*" and are not received twice.
//
// Drop reasons (per segment): no_reward (join deadline passed), stale
// (policy version older than current - max_policy_lag), version_ahead (made
// by weights this learner never published: a previous learner incarnation),
// episode_gap (a sibling segment of the episode was dropped or never came),
// episode_timeout (episode saw no new segment within the episode deadline),
// actor_restarted (a new incarnation of the actor appeared), bad_episode
// (inconsistent steps/sizes across segments), unknown_task, surplus (sync:
// the iteration already has an episode for the task), superseded (async: a
// newer episode of the task replaced it), overflow (too many pending), and
// the arrival checks' bad_size / bad_value / wrong_run (CountRefusedSegment).
//
// Not thread-safe: the learner calls it from one thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "lift/common/counters.h"

namespace lift::learner {

using Clock = std::chrono::steady_clock;

struct SegmentKey {
  uint32_t actor_id = 0;
  uint32_t env_id = 0;
  uint64_t incarnation = 0;
  uint64_t seq = 0;
  bool operator<(const SegmentKey& o) const {
    return std::tie(actor_id, env_id, incarnation, seq) < std::tie(o.actor_id, o.env_id, o.incarnation, o.seq);
  }
  bool operator==(const SegmentKey& o) const {
    return actor_id == o.actor_id && env_id == o.env_id && incarnation == o.incarnation && seq == o.seq;
  }
};

struct EpisodeKey {
  uint32_t actor_id = 0;
  uint32_t env_id = 0;
  uint64_t incarnation = 0;
  uint64_t episode_id = 0;
  bool operator<(const EpisodeKey& o) const {
    return std::tie(actor_id, env_id, incarnation, episode_id) <
           std::tie(o.actor_id, o.env_id, o.incarnation, o.episode_id);
  }
  bool operator==(const EpisodeKey& o) const {
    return std::tie(actor_id, env_id, incarnation, episode_id) ==
           std::tie(o.actor_id, o.env_id, o.incarnation, o.episode_id);
  }
};

// One Trajectory sample reduced to what the learner trains on: the T
// observations the policy acted on (frames H-2 .. H-2+T-1 of the sample),
// not the reward context.
struct Segment {
  SegmentKey key;
  std::string task_id;
  uint64_t episode_id = 0;
  uint32_t segment_index = 0;
  bool last_segment = false;
  uint32_t first_step = 0;
  uint32_t num_steps = 0;
  int height = 0;
  int width = 0;
  std::vector<uint8_t> observations;  // num_steps * height * width * 3
  std::vector<uint16_t> actions;      // num_steps
  std::vector<float> log_probs;       // num_steps
  std::vector<float> values;          // num_steps
  std::vector<uint8_t> done;          // num_steps, lift_msgs kStep* flags
  float bootstrap_value = 0;
  uint64_t policy_version = 0;
  std::vector<int32_t> success_counters;
};

struct SegmentReward {
  SegmentKey key;
  uint64_t episode_id = 0;
  uint32_t segment_index = 0;
  uint32_t reward_server_id = 0;
  uint64_t reward_model_hash = 0;
  std::vector<float> scores;  // num_steps raw scores
};

// A whole episode with its raw rewards, segments concatenated in order.
struct JoinedEpisode {
  EpisodeKey key;
  std::string task_id;
  int height = 0;
  int width = 0;
  std::vector<uint8_t> observations;  // L frames s_0..s_{L-1}
  std::vector<uint16_t> actions;
  std::vector<float> log_probs;
  std::vector<float> values;
  std::vector<float> raw_rewards;
  bool terminal = false;
  bool truncated = false;
  float bootstrap_value = 0;
  uint64_t policy_version = 0;            // oldest version among its segments
  uint64_t newest_policy_version = 0;     // newest (differs with per-step refresh)
  std::vector<int32_t> success_counters;  // of the last segment
  uint32_t num_segments = 0;
  size_t length() const { return actions.size(); }
};

struct JoinerOptions {
  // A segment (or reward) waits at most this long for its partner.
  std::chrono::nanoseconds join_deadline = std::chrono::seconds(30);
  // An episode waits at most this long for its next segment.
  std::chrono::nanoseconds episode_deadline = std::chrono::seconds(60);
  // Segments older than current - max_policy_lag are stale (sync: 0).
  uint32_t max_policy_lag = 0;
  // Most segments held unjoined; further segments are dropped ("overflow").
  size_t max_pending_segments = 4096;
};

// Counter names.
std::string DroppedCounter(const std::string& reason);  // "dropped.<reason>"
inline constexpr const char* kReceived = "segments.received";
inline constexpr const char* kUsed = "segments.used";
// A sample refused before the join (the arrival checks): counted received
// and dropped.<reason>, as the accounting above wants.
void CountRefusedSegment(Counters* counters, const std::string& reason);
// Every drop reason the learner can report (metrics columns are fixed).
const std::vector<std::string>& AllDropReasons();

class Joiner {
 public:
  Joiner(const JoinerOptions& options, Counters* counters);

  // The learner's current policy version (for staleness).
  void SetPolicyVersion(uint64_t version) { version_ = version; }
  uint64_t policy_version() const { return version_; }

  void AddSegment(Segment segment, Clock::time_point now);
  void AddReward(SegmentReward reward, Clock::time_point now);
  // Drops what passed its deadline.
  void Expire(Clock::time_point now);
  // Episodes completed since the last call, in completion order.
  std::vector<JoinedEpisode> TakeEpisodes();

  // Segments held here (unjoined, joined in partial episodes, or in
  // completed episodes not yet taken).
  size_t PendingSegments() const;
  size_t unjoined_segments() const { return segments_.size(); }
  size_t unjoined_rewards() const { return rewards_.size(); }
  size_t partial_episodes() const { return episodes_.size(); }

 private:
  struct PendingSegment {
    Segment segment;
    Clock::time_point arrived;
  };
  struct PendingReward {
    SegmentReward reward;
    Clock::time_point arrived;
  };
  struct Joined {
    Segment segment;
    std::vector<float> scores;
  };
  struct PartialEpisode {
    std::map<uint32_t, Joined> segments;  // by segment_index
    int64_t last_index = -1;              // index of the last segment, once known
    Clock::time_point last_activity;
  };
  enum class Finished { kJoined, kDropped };

  bool Stale(uint64_t version) const;
  void Drop(const std::string& reason, uint64_t n = 1);
  void Finish(const SegmentKey& key, Finished how, Clock::time_point now);
  void Join(Segment segment, std::vector<float> scores, Clock::time_point now);
  void DropEpisode(const EpisodeKey& key, const std::string& reason, Clock::time_point now);
  void NoteIncarnation(uint32_t actor_id, uint64_t incarnation, Clock::time_point now);
  void TryComplete(const EpisodeKey& key, Clock::time_point now);

  JoinerOptions options_;
  Counters* counters_;
  uint64_t version_ = 0;
  std::map<SegmentKey, PendingSegment> segments_;
  std::map<SegmentKey, PendingReward> rewards_;
  std::map<EpisodeKey, PartialEpisode> episodes_;
  // Episodes that lost a segment: later segments of them are dropped too.
  std::map<EpisodeKey, Clock::time_point> broken_;
  // Keys already joined or dropped, so repeats are recognised.
  std::map<SegmentKey, std::pair<Finished, Clock::time_point>> finished_;
  std::map<uint32_t, uint64_t> incarnation_;  // newest incarnation per actor
  std::vector<JoinedEpisode> complete_;
};

// One episode per training task per iteration.
class IterationBatch {
 public:
  // async: a newer episode of a task replaces the held one ("superseded");
  // sync: the first one stays and later ones are "surplus", unless of a
  // newer policy version (learner.sync_rounds_ahead): that one supersedes.
  IterationBatch(std::vector<std::string> task_ids, bool async, Counters* counters);
  // Takes the episode or counts it dropped (unknown_task, stale, surplus).
  // `current_version` and `max_policy_lag` decide staleness.
  void Offer(JoinedEpisode episode, uint64_t current_version, uint32_t max_policy_lag);
  // Drops held episodes that became stale after a version change.
  void DropStale(uint64_t current_version, uint32_t max_policy_lag);
  bool Complete() const { return held_.size() == task_ids_.size(); }
  size_t size() const { return held_.size(); }
  size_t num_tasks() const { return task_ids_.size(); }
  bool empty() const { return held_.empty(); }
  // The episode held for a task, or null; valid until the next Offer,
  // DropStale or TakeAndMarkUsed.
  const JoinedEpisode* Held(const std::string& task_id) const;
  // The held episodes in task order; counts their segments "segments.used".
  std::vector<JoinedEpisode> TakeAndMarkUsed();
  size_t PendingSegments() const;
  const std::vector<std::string>& task_ids() const { return task_ids_; }

 private:
  std::vector<std::string> task_ids_;
  std::set<std::string> known_;
  bool async_;
  Counters* counters_;
  std::map<std::string, JoinedEpisode> held_;
};

}  // namespace lift::learner
