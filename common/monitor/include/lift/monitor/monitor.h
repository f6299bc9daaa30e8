// lift-monitor: a best-effort observer of a running lift system over DDS.
//
//   Monitor monitor(options);
//   monitor.List(std::cout);          // participants and topics
//   monitor.Hz("lift_trajectory", std::cout);
//   monitor.Echo("lift_task", std::cout);
//   monitor.StatusTable(std::cout);
//
// Discovery comes from the DDS built-in topics (DCPSParticipant,
// DCPSPublication, DCPSSubscription); samples of any topic are decoded
// through XTypes type discovery (DynamicType), with no compiled-in types.
// Only StatusTable uses the compiled-in lift_msgs_Status type.
//
// Never slows writers down: stream topics are read BEST_EFFORT; state topics
// (every writer TRANSIENT_LOCAL and KEEP_LAST, so it never blocks) are read
// RELIABLE + TRANSIENT_LOCAL to get their history. Each call runs for
// options.duration (bounded) and returns a process exit code.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include "lift/common/stop.h"
#include "lift/dds/endpoint.h"
#include "lift/monitor/dynamic_type.h"

namespace lift::monitor {

struct MonitorOptions {
  uint32_t domain = 0;
  std::string cyclone_config;  // empty: $CYCLONEDDS_URI, else the embedded localhost config
  std::string run_id;          // empty: every run (partition "*")
  // How long a command observes; 0 = until *stop is requested.
  std::chrono::milliseconds duration{3000};
  size_t max_samples = 0;  // echo: stop after this many (0: run for duration)
  FormatOptions format;
  // Set (e.g. from a SIGINT handler) to end a running command early.
  const StopToken* stop = nullptr;
};

// What the built-in topics say about one remote (or local) participant.
struct ParticipantInfo {
  std::string guid;  // 32 hex digits
  std::string host;
  std::string process;
  std::string pid;
  std::string role;  // "actor.3" from that process's Status, if any
  bool alive = true;
};

struct EndpointInfo {
  std::string guid;
  std::string participant_guid;
  std::string topic;
  std::string type;
  std::vector<std::string> partitions;
  bool writer = true;
  bool reliable = false;
  bool transient_local = false;
  bool keep_all = false;
  bool alive = true;
  std::shared_ptr<dds_typeinfo_t> type_info;  // writers: for type discovery
};

class Monitor {
 public:
  explicit Monitor(const MonitorOptions& options);
  ~Monitor();
  Monitor(const Monitor&) = delete;
  Monitor& operator=(const Monitor&) = delete;

  int List(std::ostream& out);
  // topic empty: every topic of the run.
  int Hz(const std::string& topic, std::ostream& out);
  int Echo(const std::string& topic, std::ostream& out);
  int StatusTable(std::ostream& out);

  // Polls the built-in topics (and Status) once, waiting up to `timeout`.
  void PollDiscovery(std::chrono::milliseconds timeout);
  const std::map<std::string, ParticipantInfo>& participants() const { return participants_; }
  const std::map<std::string, EndpointInfo>& endpoints() const { return endpoints_; }

  struct Subscription;

 private:
  struct StatusRow;

  bool InRun(const std::vector<std::string>& partitions) const;
  void TakeParticipants();
  void TakeEndpoints(dds_entity_t reader, bool writer);
  void TakeStatus();
  // Creates a generic reader for `topic` from the type info of one of its
  // writers; returns nullptr (and says why on `out`) when it cannot.
  Subscription* Subscribe(const std::string& topic, std::ostream& out);
  std::string WriterLabel(Subscription* sub, dds_instance_handle_t publication);
  std::string WriterParticipant(Subscription* sub, dds_instance_handle_t publication);
  // "actor.3@host:pid" once the process's Status arrived, else its process name.
  std::string ParticipantLabel(const std::string& participant_guid) const;

  MonitorOptions options_;
  lift::dds::ParticipantPtr participant_;
  dds_entity_t participant_reader_ = 0;
  dds_entity_t publication_reader_ = 0;
  dds_entity_t subscription_reader_ = 0;
  dds_entity_t waitset_ = 0;
  std::unique_ptr<lift::dds::Reader<lift_msgs_Status>> status_;
  std::map<std::string, ParticipantInfo> participants_;
  std::map<std::string, EndpointInfo> endpoints_;
  std::map<std::string, std::unique_ptr<Subscription>> subscriptions_;
  std::set<std::string> failed_topics_;
  std::map<std::pair<std::string, uint32_t>, std::unique_ptr<StatusRow>> status_rows_;
};

// Formats a table with left-aligned columns (first row is the header).
std::string FormatTable(const std::vector<std::vector<std::string>>& rows);

}  // namespace lift::monitor
