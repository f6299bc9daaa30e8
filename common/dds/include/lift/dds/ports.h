// DDS readers and writers as the ports of a process core (lift/common/ports.h):
// the adapters of lift-actor and lift-reward wire topics to their cores with
// these, so a core sees decoded values (lift/dds/wire.h) and never DDS.
//
//   dds::Reader<lift_msgs_Task> reader(pp, RunPartition(run));
//   dds::ReaderSource<lift_msgs_Task, wire::Task> tasks(reader, counters);
//   dds::Writer<lift_msgs_Reward> writer(pp, ShardPartition(run, k));
//   dds::WriterSink<lift_msgs_Reward, wire::Reward> rewards(writer);
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "lift/common/counters.h"
#include "lift/common/logging.h"
#include "lift/common/ports.h"
#include "lift/common/status.h"
#include "lift/dds/checks.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/wire.h"

namespace lift::dds {

// A reader (dds::Reader<Sample> or a ValidatingReader) as a Source of
// decoded values. `check` (may be empty) drops a malformed sample before
// decoding, counted as dropped.<reason>; `decode` (default wire::FromSample)
// may read the sample info too (e.g. the source timestamp).
template <typename Sample, typename Value, typename ReaderT = Reader<Sample>>
class ReaderSource : public Source<Value> {
 public:
  using Check = std::function<Status(const Sample&)>;
  using Decode = std::function<Value(const Sample&, const dds_sample_info_t&)>;
  // Throws std::invalid_argument without a decode for a Value that
  // wire::FromSample does not make.
  ReaderSource(ReaderT& reader, Counters& counters, Check check = {}, Decode decode = {})
      : reader_(reader), counters_(counters), check_(std::move(check)), decode_(std::move(decode)) {
    if constexpr (!std::is_constructible_v<Value, decltype(wire::FromSample(std::declval<const Sample&>()))>) {
      if (!decode_) throw std::invalid_argument("ReaderSource: this value type needs a decode function");
    }
  }
  Result<int> Take(const std::function<void(Value&&)>& on_item, std::chrono::nanoseconds timeout,
                   int max_items) override {
    int handed = 0;
    auto on_sample = [&](const Sample& sample, const dds_sample_info_t& info) {
      if (check_) {
        if (Status s = check_(sample); !s.ok()) return counters_.Add("dropped." + DropReason(s));
      }
      if constexpr (std::is_constructible_v<Value, decltype(wire::FromSample(sample))>) {
        on_item(decode_ ? decode_(sample, info) : Value(wire::FromSample(sample)));
      } else {
        on_item(decode_(sample, info));
      }
      ++handed;
    };
    auto r = reader_.Take(on_sample, timeout, max_items);
    if (!r.ok()) return r.status();
    return handed;
  }

 private:
  ReaderT& reader_;
  Counters& counters_;
  Check check_;
  Decode decode_;
};

// A reader as a Source of what `accept` makes of each sample: nullopt
// refuses the sample (accept counts and logs its own refusals, e.g. the
// learner's Arrivals with its received/dropped accounting).
template <typename Sample, typename Value, typename ReaderT = Reader<Sample>>
class AcceptingReaderSource : public Source<Value> {
 public:
  using Accept = std::function<std::optional<Value>(const Sample&, const dds_sample_info_t&)>;
  AcceptingReaderSource(ReaderT& reader, Accept accept) : reader_(reader), accept_(std::move(accept)) {}
  Result<int> Take(const std::function<void(Value&&)>& on_item, std::chrono::nanoseconds timeout,
                   int max_items) override {
    int handed = 0;
    auto r = reader_.Take(
        [&](const Sample& sample, const dds_sample_info_t& info) {
          if (std::optional<Value> v = accept_(sample, info)) {
            on_item(std::move(*v));
            ++handed;
          }
        },
        timeout, max_items);
    if (!r.ok()) return r.status();
    return handed;
  }

 private:
  ReaderT& reader_;
  Accept accept_;
};

// A DDS writer as a Sink: deadline 0 writes once, else retries until it.
// A value with a field longer than its IDL bound is written cut, and said so.
template <typename Sample, typename Value>
class WriterSink : public Sink<Value> {
 public:
  explicit WriterSink(Writer<Sample>& writer) : writer_(writer) {}
  Status Write(const Value& item, std::chrono::nanoseconds deadline) override {
    const auto encoded = wire::ToSample(item);  // borrows item's buffers
    if (!encoded.truncated.empty()) Log()->critical("field {} exceeds its IDL bound (written cut)", encoded.truncated);
    return deadline.count() > 0 ? writer_.WriteWithRetry(encoded.sample, deadline) : writer_.Write(encoded.sample);
  }

 private:
  Writer<Sample>& writer_;
};

}  // namespace lift::dds
