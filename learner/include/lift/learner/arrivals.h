// What the learner does with each Trajectory and Reward sample as it
// arrives, before any join: the DDS arrival checks (lift/dds/checks.h), the
// learner's own (context frames present, frames the policy's size) and the
// conversion to the joiner's Segment / SegmentReward, which the learner's
// DDS adapter hands to its core (learner_core.h). A refused trajectory is
// counted received and dropped by reason (CountRefusedSegment), a refused
// reward "ignored.bad_reward"; both are logged and the caller goes on. No DDS
// entities, no torch: the learner process and the arrival fuzzer run the
// same code.
//
// Sequence accounting: every segment an actor builds takes the next `seq` of
// its stream (actor, env, incarnation), written or not. For each trajectory
// of the run (refused or not: a refused one was received), a jump past the stream's last seq counts the seqs
// in between as "segments.seq_gap" (lost on the wire, or never written:
// the actor counts those as write drops), and a stream whose first seq seen
// is not 0 counts the seqs before it as "segments.seq_before_first" (written
// before this learner matched the writer, e.g. to the learner it replaced).
// So for actors that ran through, segments built = received + seq_gap +
// seq_before_first, less the tail written after the last one received.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "lift.h"
#include "lift/common/counters.h"
#include "lift/dds/wire.h"
#include "lift/learner/joiner.h"

namespace lift::learner {

struct ArrivalLimits {
  std::string run_id;  // samples of other runs are refused ("wrong_run")
  int num_actions = 0;
  int height = 0;  // the policy's frame size
  int width = 0;
};

class Arrivals {
 public:
  // `counters` outlives this object.
  Arrivals(ArrivalLimits limits, Counters* counters);
  // The segment or reward for the Joiner; nullopt when refused (counted).
  std::optional<Segment> AcceptTrajectory(const lift_msgs_Trajectory& t);
  std::optional<SegmentReward> AcceptReward(const lift_msgs_Reward& r);

  // Every trajectory stream of the run seen so far: its first and last seq
  // and how many distinct seqs arrived (refused ones included).
  struct Stream {
    uint32_t actor_id = 0;
    uint32_t env_id = 0;
    uint64_t incarnation = 0;
    uint64_t first_seq = 0;
    uint64_t last_seq = 0;
    uint64_t received = 0;
  };
  std::vector<Stream> Streams() const;

 private:
  void TrackSequence(const lift_msgs_Trajectory& t);

  ArrivalLimits limits_;
  Counters* counters_;
  struct Seen {
    uint64_t first = 0, last = 0, received = 0;
  };
  // Per stream (actor, env, incarnation).
  std::map<std::tuple<uint32_t, uint32_t, uint64_t>, Seen> streams_;
};

inline constexpr const char* kSeqGapCounter = "segments.seq_gap";
inline constexpr const char* kSeqBeforeFirstCounter = "segments.seq_before_first";

// A checked Trajectory (wire::FromSample) as a Segment: the T policy
// observations, not the reward context. REQUIRES: dds::CheckTrajectory
// passed on its sample, context >= 1 (Arrivals::AcceptTrajectory checks both).
Segment SegmentFromWire(wire::Trajectory&& t);
SegmentReward RewardFromWire(wire::Reward&& r);

// The stream table as CSV (actor,env,incarnation,first_seq,last_seq,received;
// incarnation in 16 hex digits): what lift-learner writes at exit to
// <metrics>/learner-streams.csv, the other half of the actors' segment
// ledgers (lift/actors/segment_ledger.h).
std::string StreamsCsv(const std::vector<Arrivals::Stream>& streams);

}  // namespace lift::learner
