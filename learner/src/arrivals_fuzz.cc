// libFuzzer property target: any sequence of Trajectory and Reward samples
// (well formed or not, repeated, out of order, from restarted actors, of
// other runs), deadlines passing and policy versions advancing, through the
// learner's own arrival code (Arrivals), the Joiner and the IterationBatch,
// as the learner process drives them.
//
// Property, after every step (joiner.h's accounting contract):
//   segments.received == segments.used + sum of dropped.<reason> + pending
// and nothing throws, crashes or reads out of bounds.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "lift/common/logging.h"
#include "lift/learner/arrivals.h"
#include "lift/learner/joiner.h"
#include "lift/testing/fuzz.h"

namespace {

using lift::learner::Clock;

constexpr int kHeight = 2;
constexpr int kWidth = 2;
constexpr int kActions = 12;
const char* const kRun = "fuzz";

float AnyFloat(FuzzedDataProvider& in) {
  static const float kValues[] = {0.0f,
                                  -0.5f,
                                  0.25f,
                                  -3.0f,
                                  1e5f,
                                  -1e7f,
                                  2e4f,
                                  1.0f,
                                  std::numeric_limits<float>::quiet_NaN(),
                                  std::numeric_limits<float>::infinity()};
  return in.PickValueInArray(kValues);
}

// Mostly the consistent size, sometimes one off.
size_t SizeNear(FuzzedDataProvider& in, size_t n) {
  switch (in.ConsumeIntegralInRange(0, 7)) {
    case 0: return n + 1;
    case 1: return n > 0 ? n - 1 : 0;
    default: return n;
  }
}

struct Key {
  uint32_t actor, env;
  uint64_t incarnation, seq, episode;
  uint32_t segment_index;
};

// The key fields Trajectory and Reward share.
template <typename Sample>
void SetKey(const Key& k, Sample* s) {
  s->actor_id = k.actor;
  s->env_id = k.env;
  s->incarnation = k.incarnation;
  s->seq = k.seq;
  s->episode_id = k.episode;
  s->segment_index = k.segment_index;
}

Key AnyKey(FuzzedDataProvider& in) {
  Key k;
  k.actor = in.ConsumeIntegralInRange<uint32_t>(0, 2);
  k.env = in.ConsumeIntegralInRange<uint32_t>(0, 1);
  k.incarnation = in.ConsumeIntegralInRange<uint64_t>(0, 2);
  k.seq = in.ConsumeIntegralInRange<uint64_t>(0, 7);
  k.episode = in.ConsumeIntegralInRange<uint64_t>(0, 3);
  k.segment_index = in.ConsumeIntegralInRange<uint32_t>(0, 3);
  return k;
}

lift::wire::Trajectory AnyTrajectory(FuzzedDataProvider& in) {
  static const char* const kTasks[] = {"milk_cow/1", "shear_sheep/2", "no_such/3"};
  const Key k = AnyKey(in);
  lift::wire::Trajectory t;
  SetKey(k, &t);
  t.run_id = in.ConsumeIntegralInRange(0, 15) == 0 ? "other" : kRun;
  t.task_id = in.PickValueInArray(kTasks);
  t.last_segment = in.ConsumeBool();
  t.first_step = in.ConsumeIntegralInRange<uint32_t>(0, 12);
  t.num_steps = in.ConsumeIntegralInRange<uint32_t>(0, 4);
  t.context_frames = in.ConsumeIntegralInRange<uint32_t>(0, 2);
  t.height = static_cast<uint16_t>(in.ConsumeIntegralInRange(0, 7) == 0 ? 3 : kHeight);
  t.width = static_cast<uint16_t>(in.ConsumeIntegralInRange(0, 7) == 0 ? 0 : kWidth);
  const size_t steps = t.num_steps;
  t.frames.resize(SizeNear(in, (steps + t.context_frames) * t.height * t.width * 3), in.ConsumeIntegral<uint8_t>());
  t.actions.resize(SizeNear(in, steps));
  for (auto& a : t.actions) a = in.ConsumeIntegralInRange<uint16_t>(0, kActions);
  t.log_probs.resize(SizeNear(in, steps));
  for (auto& l : t.log_probs) l = -std::fabs(AnyFloat(in)) + (in.ConsumeIntegralInRange(0, 15) == 0 ? 1.0f : 0.0f);
  t.values.resize(SizeNear(in, steps));
  for (auto& v : t.values) v = AnyFloat(in);
  t.done.resize(SizeNear(in, steps), 0);
  if (!t.done.empty()) t.done.back() = in.ConsumeIntegralInRange<uint8_t>(0, 3);
  if (!t.done.empty() && in.ConsumeIntegralInRange(0, 15) == 0) t.done.front() = 1;
  t.bootstrap_value = AnyFloat(in);
  t.policy_version = in.ConsumeIntegralInRange<uint64_t>(0, 4);
  t.success_counters.resize(in.ConsumeIntegralInRange<size_t>(0, 3), 1);
  return t;
}

lift::wire::Reward AnyReward(FuzzedDataProvider& in) {
  const Key k = AnyKey(in);
  lift::wire::Reward r;
  SetKey(k, &r);
  r.run_id = in.ConsumeIntegralInRange(0, 15) == 0 ? "other" : kRun;
  r.reward_server_id = 0;
  r.scores.resize(in.ConsumeIntegralInRange<size_t>(0, 5));
  for (auto& s : r.scores) s = AnyFloat(in);
  return r;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lift::Log()->set_level(spdlog::level::off);  // millions of "dropped" lines otherwise
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lift::learner;
  FuzzedDataProvider in(data, size);
  const bool async = in.ConsumeBool();
  const uint32_t lag = async ? in.ConsumeIntegralInRange<uint32_t>(0, 2) : 0;

  lift::Counters counters;
  JoinerOptions options;
  options.join_deadline = std::chrono::seconds(30);
  options.episode_deadline = std::chrono::seconds(60);
  options.max_policy_lag = lag;
  options.max_pending_segments = in.ConsumeIntegralInRange<size_t>(1, 12);
  Joiner joiner(options, &counters);
  Arrivals arrivals({kRun, kActions, kHeight, kWidth}, &counters);
  IterationBatch batch({"milk_cow/1", "shear_sheep/2"}, async, &counters);
  uint64_t version = 0;
  Clock::time_point now{};

  for (int step = 0; step < 200 && in.remaining_bytes() > 0; ++step) {
    switch (in.ConsumeIntegralInRange(0, 5)) {
      case 0:
      case 1: {
        const lift::wire::Trajectory t = AnyTrajectory(in);
        if (auto s = arrivals.AcceptTrajectory(lift::wire::ToSample(t).sample)) joiner.AddSegment(std::move(*s), now);
        break;
      }
      case 2: {
        const lift::wire::Reward r = AnyReward(in);
        if (auto a = arrivals.AcceptReward(lift::wire::ToSample(r).sample)) joiner.AddReward(std::move(*a), now);
        break;
      }
      case 3:
        now += std::chrono::seconds(in.ConsumeIntegralInRange(0, 90));
        joiner.Expire(now);
        break;
      case 4:
        for (JoinedEpisode& e : joiner.TakeEpisodes()) batch.Offer(std::move(e), version, lag);
        if (batch.Complete() || (!batch.empty() && in.ConsumeBool())) batch.TakeAndMarkUsed();
        break;
      case 5:
        version += 1;
        joiner.SetPolicyVersion(version);
        batch.DropStale(version, lag);
        break;
    }
    uint64_t dropped = 0;
    for (const std::string& reason : AllDropReasons()) dropped += counters.Get(DroppedCounter(reason));
    const uint64_t received = counters.Get(kReceived);
    const uint64_t accounted = counters.Get(kUsed) + dropped + joiner.PendingSegments() + batch.PendingSegments();
    if (received != accounted) {
      std::string counts = "at step " + std::to_string(step) + ":";
      for (const auto& [name, n] : counters.Snapshot()) counts += " " + name + "=" + std::to_string(n);
      counts += " pending=" + std::to_string(joiner.PendingSegments()) + "+" + std::to_string(batch.PendingSegments());
      lift::testing::Require(false, "received == used + dropped + pending", counts);
    }
  }
  return 0;
}
