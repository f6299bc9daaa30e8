// Typed writers and readers over the generated C types (lift_msgs_*).
//
//   auto pp = MakeParticipant({.domain = 0});
//   Writer<lift_msgs_Task> tasks(pp, RunPartition(run));
//   Status s = tasks.Write(task);                    // rc checked
//   Reader<lift_msgs_Task> reader(pp, RunPartition(run));
//   Result<int> n = reader.Take([&](const lift_msgs_Task& t, const dds_sample_info_t&) {...},
//                               std::chrono::seconds(1));
//
// Writers write app-owned C structs (sequences may borrow app buffers, see
// seq.h). Readers take with loans and hand each valid sample to a callback;
// the sample is only valid inside the callback. A Reader is used by one
// thread at a time (its own waitset); Writer::Write is thread-safe.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "lift/common/status.h"
#include "lift/dds/participant.h"
#include "lift/dds/topics.h"

namespace lift::dds {

// Creates (or re-opens) the topic of type T on the participant.
Entity CreateTopic(const Participant& participant, const dds_topic_descriptor_t* descriptor, const char* name);

class WriterBase {
 public:
  WriterBase(ParticipantPtr participant, const dds_topic_descriptor_t* descriptor, const char* topic_name,
             TopicKind kind, const std::string& partition, const WriterOptions& options);
  // Number of matched readers right now.
  int MatchedReaders() const;
  // Waits until at least n readers are matched; Timeout otherwise.
  Status WaitForReaders(int n, Duration deadline) const;
  // Waits until every matched reader acknowledged what was written.
  Status WaitForAcks(Duration timeout) const;
  const std::string& topic_name() const { return topic_name_; }
  const std::string& partition() const { return partition_; }
  dds_entity_t handle() const { return writer_.get(); }

 protected:
  Status WriteRaw(const void* sample);
  Status DisposeRaw(const void* sample);

 private:
  ParticipantPtr participant_;
  std::string topic_name_;
  std::string partition_;
  Entity topic_;
  Entity publisher_;
  Entity writer_;
};

template <typename T>
class Writer : public WriterBase {
 public:
  Writer(ParticipantPtr participant, const std::string& partition, const WriterOptions& options = {})
      : WriterBase(std::move(participant), TopicTraits<T>::Descriptor(), TopicTraits<T>::kName, TopicTraits<T>::kKind,
                   partition, options) {}
  // Ok, Timeout (keep-all readers full for max_blocking; not written), or
  // Internal with the DDS return code.
  Status Write(const T& sample) { return WriteRaw(&sample); }
  // Retries on Timeout until `deadline` has passed.
  Status WriteWithRetry(const T& sample, Duration deadline);
  // Disposes the instance with the key of `sample` (state topics).
  Status Dispose(const T& sample) { return DisposeRaw(&sample); }
};

class ReaderBase {
 public:
  ReaderBase(ParticipantPtr participant, const dds_topic_descriptor_t* descriptor, const char* topic_name,
             TopicKind kind, const std::string& partition_pattern, const ReaderOptions& options);
  int MatchedWriters() const;
  Status WaitForWriters(int n, Duration deadline) const;
  // Blocks until data is available or `timeout` passes; true when data.
  bool WaitForData(Duration timeout) const;
  const std::string& topic_name() const { return topic_name_; }
  dds_entity_t handle() const { return reader_.get(); }
  dds_entity_t read_condition() const { return condition_.get(); }
  // Writers whose liveliness was lost since the last call (liveliness
  // changed status), for noticing dead peers.
  int TakeLivelinessLost();

 protected:
  // Takes up to max samples with loans; calls fn(sample, info) for valid ones.
  Result<int> TakeRaw(const std::function<void(const void*, const dds_sample_info_t&)>& fn, Duration timeout, int max);

 private:
  ParticipantPtr participant_;
  std::string topic_name_;
  Entity topic_;
  Entity subscriber_;
  Entity reader_;
  Entity condition_;
  Entity waitset_;
  // Loan slots, sized for the largest `max` ever taken (see TakeRaw).
  std::vector<void*> loan_slots_;
  std::vector<dds_sample_info_t> loan_infos_;
};

template <typename T>
class Reader : public ReaderBase {
 public:
  using Callback = std::function<void(const T&, const dds_sample_info_t&)>;
  Reader(ParticipantPtr participant, const std::string& partition_pattern, const ReaderOptions& options = {})
      : ReaderBase(std::move(participant), TopicTraits<T>::Descriptor(), TopicTraits<T>::kName, TopicTraits<T>::kKind,
                   partition_pattern, options) {}
  // Waits up to `timeout` for data, then takes up to `max` samples and
  // calls fn for each valid one. Returns how many were delivered (0 when the
  // timeout passed with no data).
  Result<int> Take(const Callback& fn, Duration timeout, int max = 64) {
    return TakeRaw([&fn](const void* s, const dds_sample_info_t& i) { fn(*static_cast<const T*>(s), i); }, timeout,
                   max);
  }
};

template <typename T>
Status Writer<T>::WriteWithRetry(const T& sample, Duration deadline) {
  const auto until = std::chrono::steady_clock::now() + deadline;
  while (true) {
    Status status = Write(sample);
    if (!status.IsTimeout() || std::chrono::steady_clock::now() >= until) return status;
  }
}

// Waits on several readers at once (one thread serving several topics).
class WaitSet {
 public:
  explicit WaitSet(ParticipantPtr participant);
  void Attach(const ReaderBase& reader);
  // Number of readers with data (0 on timeout).
  int Wait(Duration timeout) const;

 private:
  ParticipantPtr participant_;
  Entity waitset_;
  std::vector<dds_entity_t> attached_;
};

}  // namespace lift::dds
