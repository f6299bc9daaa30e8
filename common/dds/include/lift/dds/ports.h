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
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "lift/common/counters.h"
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

// A DDS writer as a Sink: deadline 0 writes once, else retries until it.
template <typename Sample, typename Value>
class WriterSink : public Sink<Value> {
 public:
  explicit WriterSink(Writer<Sample>& writer) : writer_(writer) {}
  Status Write(const Value& item, std::chrono::nanoseconds deadline) override {
    const auto encoded = wire::ToSample(item);  // borrows item's buffers
    return deadline.count() > 0 ? writer_.WriteWithRetry(encoded.sample, deadline) : writer_.Write(encoded.sample);
  }

 private:
  Writer<Sample>& writer_;
};

}  // namespace lift::dds
