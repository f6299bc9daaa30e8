// Receiving helper that runs the consistency checks of checks.h before the
// application sees a sample. A sample that fails is dropped: the counter
// "dropped.<reason>" is bumped (lift::Counters), the reason is logged (first
// occurrence of each reason at once, then at most once per log_interval per
// reason with the number suppressed), and only valid samples reach the
// callback. The reader never throws on a bad sample: the process keeps
// running. Used by the reward server and the learner.
//
//   lift::Counters counters;
//   ValidatingReader<lift_msgs_Trajectory> reader(pp, ShardPartition(run, k),
//       {.run_id = run, .counters = &counters, .num_actions = 23});
//   Result<int> n = reader.Take([&](const lift_msgs_Trajectory& t, const dds_sample_info_t&) {
//     ...  // t passed CheckTrajectory
//   }, std::chrono::milliseconds(100));
//   counters.Get("dropped.bad_size");
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "lift/common/counters.h"
#include "lift/common/drop_log.h"
#include "lift/common/status.h"
#include "lift/dds/checks.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/seq.h"

namespace lift::dds {

// The check each topic type gets: Trajectory, Reward and TaskEmbedding the
// full checks of checks.h; every other type its run id.
inline Status CheckSample(const lift_msgs_Trajectory& s, const std::string& run_id, int num_actions) {
  return CheckTrajectory(s, run_id, num_actions);
}
inline Status CheckSample(const lift_msgs_Reward& s, const std::string& run_id, int) { return CheckReward(s, run_id); }
inline Status CheckSample(const lift_msgs_TaskEmbedding& s, const std::string& run_id, int) {
  return CheckTaskEmbedding(s, run_id);
}
template <typename T>
Status CheckSample(const T& s, const std::string& run_id, int) {
  if (!run_id.empty() && GetString(s.run_id) != run_id) {
    return Status::InvalidArgument("wrong_run: sample of run '" + GetString(s.run_id) + "' in run '" + run_id + "'");
  }
  return Status::Ok();
}

// Counts and logs dropped samples of one topic (lift/common/drop_log.h).
using lift::DropLog;

struct ValidatingReaderOptions {
  // Samples of another run are dropped ("wrong_run"); empty: any run.
  std::string run_id;
  // Where drops are counted; null: a counter set owned by the reader.
  Counters* counters = nullptr;
  // Trajectory action indices must be < num_actions (0: not checked).
  int num_actions = 0;
  // Per reason, at most one log line per interval after the first.
  Duration log_interval = std::chrono::seconds(10);
  ReaderOptions reader;
};

template <typename T>
class ValidatingReader {
 public:
  using Callback = typename Reader<T>::Callback;
  ValidatingReader(ParticipantPtr participant, const std::string& partition_pattern,
                   const ValidatingReaderOptions& options = {})
      : options_(options),
        own_counters_(options.counters == nullptr ? std::make_unique<Counters>() : nullptr),
        counters_(options.counters != nullptr ? options.counters : own_counters_.get()),
        drops_(TopicTraits<T>::kName, counters_, options.log_interval),
        reader_(std::move(participant), partition_pattern, options.reader) {}

  // As Reader<T>::Take, but only samples that pass CheckSample reach fn;
  // returns how many did.
  Result<int> Take(const Callback& fn, Duration timeout, int max = 64) {
    int valid = 0;
    Result<int> taken = reader_.Take(
        [&](const T& sample, const dds_sample_info_t& info) {
          Status s = CheckSample(sample, options_.run_id, options_.num_actions);
          if (!s.ok()) {
            drops_.Drop(s);
            return;
          }
          ++valid;
          fn(sample, info);
        },
        timeout, max);
    if (!taken.ok()) return taken.status();
    return valid;
  }

  uint64_t dropped() const { return drops_.total(); }
  const Counters& counters() const { return *counters_; }
  Reader<T>& reader() { return reader_; }

 private:
  ValidatingReaderOptions options_;
  std::unique_ptr<Counters> own_counters_;
  Counters* counters_;
  DropLog drops_;
  Reader<T> reader_;
};

}  // namespace lift::dds
