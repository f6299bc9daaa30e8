#include "lift/dds/checks.h"

#include <cmath>

#include "lift/dds/seq.h"

namespace lift::dds {
namespace {

Status BadSize(const std::string& what) { return Status::InvalidArgument("bad_size: " + what); }
Status BadValue(const std::string& what) { return Status::InvalidArgument("bad_value: " + what); }

// A finite number still poisons PPO when it is huge: a value or score of
// 1e30 squares to infinity in the value loss. Far beyond anything a real
// sample holds (scores: logit scale <= 100 times a cosine; values and
// bootstrap values: discounted sums of such rewards).
constexpr double kMaxAbsScore = 1e4;
constexpr double kMaxAbsValue = 1e6;
// log pi(a) of a discrete action is <= 0; float rounding may give a hair above.
constexpr double kMaxLogProb = 1e-3;

bool Bounded(float v, double limit) { return std::isfinite(v) && std::abs(double{v}) <= limit; }

template <typename Sample>
Status CheckRun(const Sample& s, const std::string& run_id) {
  if (!run_id.empty() && GetString(s.run_id) != run_id) {
    return Status::InvalidArgument("wrong_run: sample of run '" + GetString(s.run_id) + "' in run '" + run_id + "'");
  }
  return Status::Ok();
}

}  // namespace

Status CheckTrajectory(const lift_msgs_Trajectory& t, const std::string& run_id, int num_actions) {
  if (Status s = CheckRun(t, run_id); !s.ok()) return s;
  const uint64_t steps = t.num_steps;
  if (steps == 0) return BadSize("num_steps is 0");
  if (t.height == 0 || t.width == 0) return BadSize("zero frame size");
  const uint64_t expected_frames = (steps + t.context_frames) * uint64_t{t.height} * t.width * 3;
  if (t.frames._length != expected_frames) {
    return BadSize("frames length " + std::to_string(t.frames._length) +
                   " != (T+H-1)*H*W*3 = " + std::to_string(expected_frames));
  }
  if (t.actions._length != steps) {
    return BadSize("actions length " + std::to_string(t.actions._length) + " != T = " + std::to_string(steps));
  }
  if (t.log_probs._length != steps) return BadSize("log_probs length != T");
  if (t.values._length != steps) return BadSize("values length != T");
  if (t.done._length != steps) return BadSize("done length != T");
  if (!Bounded(t.bootstrap_value, kMaxAbsValue)) return BadValue("non-finite or huge bootstrap_value");
  for (uint32_t i = 0; i < steps; ++i) {
    if (num_actions > 0 && t.actions._buffer[i] >= num_actions) {
      return BadValue("action " + std::to_string(t.actions._buffer[i]) + " out of range");
    }
    if (t.done._buffer[i] > lift_msgs_kStepTruncated) return BadValue("done flag");
    const float log_prob = t.log_probs._buffer[i];
    if (!std::isfinite(log_prob) || log_prob > kMaxLogProb || !Bounded(t.values._buffer[i], kMaxAbsValue)) {
      return BadValue("non-finite, positive or huge log_prob, or non-finite or huge value");
    }
    // Only the last step of a segment may end the episode.
    if (t.done._buffer[i] != lift_msgs_kStepContinues && i + 1 != steps) {
      return BadValue("episode end before the last step of the segment");
    }
  }
  return Status::Ok();
}

Status CheckReward(const lift_msgs_Reward& r, const std::string& run_id) {
  if (Status s = CheckRun(r, run_id); !s.ok()) return s;
  if (r.scores._length == 0) return BadSize("no scores");
  for (uint32_t i = 0; i < r.scores._length; ++i) {
    if (!Bounded(r.scores._buffer[i], kMaxAbsScore)) return BadValue("non-finite or huge score");
  }
  return Status::Ok();
}

Status CheckTaskEmbedding(const lift_msgs_TaskEmbedding& e, const std::string& run_id) {
  if (Status s = CheckRun(e, run_id); !s.ok()) return s;
  if (e.embedding._length == 0) return BadSize("empty embedding");
  double norm2 = 0;
  for (uint32_t i = 0; i < e.embedding._length; ++i) {
    if (!std::isfinite(e.embedding._buffer[i])) return BadValue("non-finite embedding");
    norm2 += double{e.embedding._buffer[i]} * e.embedding._buffer[i];
  }
  if (std::abs(norm2 - 1.0) > 1e-3) return BadValue("embedding not L2-normalized");
  return Status::Ok();
}

}  // namespace lift::dds
