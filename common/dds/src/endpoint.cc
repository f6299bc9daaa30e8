#include "lift/dds/endpoint.h"

#include <algorithm>
#include <thread>

namespace lift::dds {
namespace {

std::string Describe(const char* what, const std::string& topic, const std::string& partition) {
  return std::string(what) + " on topic '" + topic + "' partition '" + partition + "'";
}

}  // namespace

Entity CreateTopic(const Participant& participant, const dds_topic_descriptor_t* descriptor, const char* name) {
  const dds_entity_t topic = dds_create_topic(participant.handle(), descriptor, name, nullptr, nullptr);
  CheckRc(topic, std::string("dds_create_topic '") + name + "'");
  return Entity(topic);
}

WriterBase::WriterBase(ParticipantPtr participant, const dds_topic_descriptor_t* descriptor, const char* topic_name,
                       TopicKind kind, const std::string& partition, const WriterOptions& options)
    : participant_(std::move(participant)), topic_name_(topic_name), partition_(partition) {
  topic_ = CreateTopic(*participant_, descriptor, topic_name);
  Qos pub_qos;
  const char* partitions[] = {partition.c_str()};
  dds_qset_partition(pub_qos.get(), 1, partitions);
  publisher_ = Entity(CheckRc(dds_create_publisher(participant_->handle(), pub_qos.get(), nullptr),
                              Describe("dds_create_publisher", topic_name_, partition_)));
  Qos qos;
  ApplyWriterQos(kind, options, qos.get());
  writer_ = Entity(CheckRc(dds_create_writer(publisher_.get(), topic_.get(), qos.get(), nullptr),
                           Describe("dds_create_writer", topic_name_, partition_)));
}

Status WriterBase::WriteRaw(const void* sample) {
  const dds_return_t rc = dds_write(writer_.get(), sample);
  if (rc == DDS_RETCODE_OK) return Status::Ok();
  if (rc == DDS_RETCODE_TIMEOUT) {
    return Status::Timeout(Describe("dds_write blocked past max_blocking_time", topic_name_, partition_));
  }
  return Status::Internal(Describe("dds_write", topic_name_, partition_) + ": " + dds_strretcode(rc));
}

Status WriterBase::DisposeRaw(const void* sample) {
  const dds_return_t rc = dds_dispose(writer_.get(), sample);
  if (rc == DDS_RETCODE_OK) return Status::Ok();
  return Status::Internal(Describe("dds_dispose", topic_name_, partition_) + ": " + dds_strretcode(rc));
}

int WriterBase::MatchedReaders() const {
  dds_publication_matched_status_t status;
  if (dds_get_publication_matched_status(writer_.get(), &status) < 0) return 0;
  return static_cast<int>(status.current_count);
}

Status WriterBase::WaitForReaders(int n, Duration deadline) const {
  const auto until = std::chrono::steady_clock::now() + deadline;
  while (MatchedReaders() < n) {
    if (std::chrono::steady_clock::now() >= until) {
      return Status::Timeout(Describe("waiting for readers", topic_name_, partition_) + ": " +
                             std::to_string(MatchedReaders()) + " of " + std::to_string(n));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return Status::Ok();
}

Status WriterBase::WaitForAcks(Duration timeout) const {
  const dds_return_t rc = dds_wait_for_acks(writer_.get(), ToDdsDuration(timeout));
  if (rc == DDS_RETCODE_OK) return Status::Ok();
  if (rc == DDS_RETCODE_TIMEOUT) {
    return Status::Timeout(Describe("waiting for acks", topic_name_, partition_));
  }
  return Status::Internal(Describe("dds_wait_for_acks", topic_name_, partition_) + ": " + dds_strretcode(rc));
}

ReaderBase::ReaderBase(ParticipantPtr participant, const dds_topic_descriptor_t* descriptor, const char* topic_name,
                       TopicKind kind, const std::string& partition_pattern, const ReaderOptions& options)
    : participant_(std::move(participant)), topic_name_(topic_name) {
  topic_ = CreateTopic(*participant_, descriptor, topic_name);
  Qos sub_qos;
  const char* partitions[] = {partition_pattern.c_str()};
  dds_qset_partition(sub_qos.get(), 1, partitions);
  subscriber_ = Entity(CheckRc(dds_create_subscriber(participant_->handle(), sub_qos.get(), nullptr),
                               Describe("dds_create_subscriber", topic_name_, partition_pattern)));
  Qos qos;
  ApplyReaderQos(kind, options, qos.get());
  reader_ = Entity(CheckRc(dds_create_reader(subscriber_.get(), topic_.get(), qos.get(), nullptr),
                           Describe("dds_create_reader", topic_name_, partition_pattern)));
  CheckRc(dds_set_status_mask(reader_.get(), DDS_LIVELINESS_CHANGED_STATUS | DDS_SUBSCRIPTION_MATCHED_STATUS |
                                                 DDS_DATA_AVAILABLE_STATUS),
          Describe("dds_set_status_mask", topic_name_, partition_pattern));
  condition_ = Entity(CheckRc(dds_create_readcondition(reader_.get(), DDS_ANY_STATE),
                              Describe("dds_create_readcondition", topic_name_, partition_pattern)));
  waitset_ = Entity(CheckRc(dds_create_waitset(participant_->handle()),
                            Describe("dds_create_waitset", topic_name_, partition_pattern)));
  CheckRc(dds_waitset_attach(waitset_.get(), condition_.get(), condition_.get()),
          Describe("dds_waitset_attach", topic_name_, partition_pattern));
}

int ReaderBase::MatchedWriters() const {
  dds_subscription_matched_status_t status;
  if (dds_get_subscription_matched_status(reader_.get(), &status) < 0) return 0;
  return static_cast<int>(status.current_count);
}

Status ReaderBase::WaitForWriters(int n, Duration deadline) const {
  const auto until = std::chrono::steady_clock::now() + deadline;
  while (MatchedWriters() < n) {
    if (std::chrono::steady_clock::now() >= until) {
      return Status::Timeout("waiting for writers on topic '" + topic_name_ + "': " + std::to_string(MatchedWriters()) +
                             " of " + std::to_string(n));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return Status::Ok();
}

bool ReaderBase::WaitForData(Duration timeout) const {
  const dds_return_t n = dds_waitset_wait(waitset_.get(), nullptr, 0, ToDdsDuration(timeout));
  return n > 0;
}

int ReaderBase::TakeLivelinessLost() {
  dds_liveliness_changed_status_t status;
  if (dds_get_liveliness_changed_status(reader_.get(), &status) < 0) return 0;
  return static_cast<int>(status.not_alive_count_change);
}

Result<int> ReaderBase::TakeRaw(const std::function<void(const void*, const dds_sample_info_t&)>& fn, Duration timeout,
                                int max) {
  if (max <= 0) return Status::InvalidArgument("Take: max must be > 0");
  if (timeout.count() > 0) WaitForData(timeout);
  // Cyclone 0.10 caches the reader's loan at the largest `max` ever asked
  // for and fills that many pointer slots on later takes, even with a
  // smaller max: the slot arrays must never shrink (else a heap overflow).
  if (loan_slots_.size() < static_cast<size_t>(max)) {
    loan_slots_.resize(static_cast<size_t>(max));
    loan_infos_.resize(static_cast<size_t>(max));
  }
  std::fill(loan_slots_.begin(), loan_slots_.end(), nullptr);
  const dds_return_t n =
      dds_take(reader_.get(), loan_slots_.data(), loan_infos_.data(), loan_slots_.size(), static_cast<uint32_t>(max));
  if (n < 0) {
    return Status::Internal("dds_take on topic '" + topic_name_ + "': " + dds_strretcode(n));
  }
  int delivered = 0;
  for (int i = 0; i < n; ++i) {
    if (!loan_infos_[i].valid_data) continue;
    fn(loan_slots_[i], loan_infos_[i]);
    ++delivered;
  }
  if (n > 0) dds_return_loan(reader_.get(), loan_slots_.data(), n);
  return delivered;
}

WaitSet::WaitSet(ParticipantPtr participant) : participant_(std::move(participant)) {
  waitset_ = Entity(CheckRc(dds_create_waitset(participant_->handle()), "dds_create_waitset"));
}

void WaitSet::Attach(const ReaderBase& reader) {
  // A condition may sit in several waitsets; attach a fresh read condition
  // so the reader's own waitset keeps working.
  const dds_entity_t condition =
      CheckRc(dds_create_readcondition(reader.handle(), DDS_ANY_STATE), "dds_create_readcondition for WaitSet");
  CheckRc(dds_waitset_attach(waitset_.get(), condition, condition), "dds_waitset_attach");
  attached_.push_back(condition);
}

int WaitSet::Wait(Duration timeout) const {
  const dds_return_t n = dds_waitset_wait(waitset_.get(), nullptr, 0, ToDdsDuration(timeout));
  return n > 0 ? static_cast<int>(n) : 0;
}

}  // namespace lift::dds
