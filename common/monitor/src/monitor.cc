#include "lift/monitor/monitor.h"

#include <dds/ddsc/dds_opcodes.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_typelib.h>
#include <dds/ddsi/ddsi_xqos.h>
#include <dds/ddsi/ddsi_xt_typeinfo.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <sstream>
#include <thread>

#include "lift/common/logging.h"
#include "lift/dds/seq.h"

namespace lift::monitor {

namespace {

using Clock = std::chrono::steady_clock;

std::string GuidHex(const dds_guid_t& guid) {
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (unsigned char b : guid.v) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

std::string Prop(const dds_qos_t* qos, const char* name) {
  char* value = nullptr;
  if (qos == nullptr || !dds_qget_prop(qos, name, &value) || value == nullptr) return "";
  std::string s(value);
  dds_free(value);
  return s;
}

std::vector<std::string> Partitions(const dds_qos_t* qos) {
  std::vector<std::string> out;
  uint32_t n = 0;
  char** ps = nullptr;
  if (qos != nullptr && dds_qget_partition(qos, &n, &ps)) {
    for (uint32_t i = 0; i < n; ++i) {
      out.emplace_back(ps[i]);
      dds_free(ps[i]);
    }
    dds_free(ps);
  }
  if (out.empty()) out.emplace_back("");
  return out;
}

std::string Join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

std::string HumanBytes(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB"};
  int u = 0;
  while (bytes >= 1000 && u < 3) {
    bytes /= 1000;
    ++u;
  }
  return Fixed(bytes, u == 0 ? 0 : 1) + " " + units[u];
}

bool Stopped(const MonitorOptions& o) { return o.stop != nullptr && o.stop->requested(); }

// Runs until the duration passed (or until *stop is requested when duration is 0).
class Deadline {
 public:
  explicit Deadline(const MonitorOptions& o) : o_(o), end_(Clock::now() + o.duration) {}
  bool Passed() const {
    if (Stopped(o_)) return true;
    return o_.duration.count() > 0 && Clock::now() >= end_;
  }

 private:
  const MonitorOptions& o_;
  Clock::time_point end_;
};

}  // namespace

struct Monitor::StatusRow {
  lift_msgs_Status status{};
  std::vector<std::pair<std::string, double>> values;
  Clock::time_point received;
};

struct WriterStats {
  std::string participant;  // GUID; labelled at print time (roles arrive late)
  uint64_t samples = 0;
  uint64_t bytes = 0;
  Clock::time_point first;
};

struct Monitor::Subscription {
  std::string topic;
  std::string type_name;
  std::shared_ptr<const DynamicType> type;
  dds_topic_descriptor_t* descriptor = nullptr;    // from type discovery, or
  std::unique_ptr<dds_topic_descriptor_t> opaque;  // the key prefix (see Subscribe)
  std::string opaque_name;
  std::vector<uint32_t> opaque_ops;
  std::vector<std::string> key_names;
  std::vector<dds_key_descriptor_t> keys;
  dds_entity_t topic_entity = 0;
  dds_entity_t subscriber = 0;
  dds_entity_t reader = 0;
  bool reliable = false;
  Clock::time_point created = Clock::now();
  std::map<dds_instance_handle_t, WriterStats> writers;

  ~Subscription() {
    if (subscriber > 0) dds_delete(subscriber);
    if (topic_entity > 0) dds_delete(topic_entity);
    if (descriptor != nullptr) dds_delete_topic_descriptor(descriptor);
  }
};

// Fills sub->opaque with an appendable type made of the members of `type`
// up to its last key member; false when one of them is not a primitive or
// a string (the ops language needs more for those).
bool BuildPrefixDescriptor(const DynamicType& type, const std::string& name, Monitor::Subscription* sub) {
  if (type.kind() != DynamicType::Kind::kStruct || !(type.extensibility & DDS_XTypes_IS_APPENDABLE)) {
    return false;
  }
  size_t count = 0;
  for (size_t i = 0; i < type.members.size(); ++i) {
    if (type.members[i].key) count = i + 1;
  }
  std::vector<uint32_t>& ops = sub->opaque_ops;
  ops = {DDS_OP_DLC};
  std::vector<std::pair<std::string, uint32_t>> key_adr;  // name, index of ADR op
  uint32_t offset = 0, align = 1;
  for (size_t i = 0; i < count; ++i) {
    const DynamicType::Member& m = type.members[i];
    const DynamicType& t = *m.type;
    if (m.optional) return false;
    uint32_t op = DDS_OP_ADR, size = 0, a = 1, extra = 0;
    if (t.kind() == DynamicType::Kind::kString) {
      if (t.bound > 0) {
        op |= DDS_OP_TYPE_BST;
        size = t.bound + 1;
        extra = t.bound + 1;
      } else {
        op |= DDS_OP_TYPE_STR;
        size = a = sizeof(char*);
      }
    } else if (t.kind() == DynamicType::Kind::kPrimitive && PrimitiveSize(t.primitive) > 0) {
      size = a = static_cast<uint32_t>(PrimitiveSize(t.primitive));
      op |= size == 1 ? DDS_OP_TYPE_1BY : size == 2 ? DDS_OP_TYPE_2BY : size == 4 ? DDS_OP_TYPE_4BY : DDS_OP_TYPE_8BY;
      if (t.primitive == DDS_XTypes_TK_FLOAT32 || t.primitive == DDS_XTypes_TK_FLOAT64) {
        op |= DDS_OP_FLAG_FP;
      } else if (t.primitive == DDS_XTypes_TK_INT16 || t.primitive == DDS_XTypes_TK_INT32 ||
                 t.primitive == DDS_XTypes_TK_INT64 || t.primitive == 0x0C /* INT8 */) {
        op |= DDS_OP_FLAG_SGN;
      }
    } else {
      return false;
    }
    if (m.key) op |= DDS_OP_FLAG_KEY | DDS_OP_FLAG_MU;
    offset = (offset + a - 1) / a * a;
    align = std::max(align, a);
    if (m.key) key_adr.emplace_back(m.name, static_cast<uint32_t>(ops.size()));
    ops.push_back(op);
    ops.push_back(offset);
    if (extra) ops.push_back(extra);
    offset += size;
  }
  ops.push_back(DDS_OP_RTS);
  sub->key_names.clear();
  sub->keys.clear();
  for (const auto& [key_name, adr] : key_adr) sub->key_names.push_back(key_name);
  for (size_t k = 0; k < key_adr.size(); ++k) {
    sub->keys.push_back({sub->key_names[k].c_str(), static_cast<uint32_t>(ops.size()), static_cast<uint32_t>(k)});
    ops.push_back(DDS_OP_KOF | 1);
    ops.push_back(key_adr[k].second);
  }
  const uint32_t size = std::max<uint32_t>(align, (offset + align - 1) / align * align);
  sub->opaque_name = name;
  sub->opaque =
      std::unique_ptr<dds_topic_descriptor_t>(new dds_topic_descriptor_t{size,
                                                                         align,
                                                                         0,
                                                                         static_cast<uint32_t>(sub->keys.size()),
                                                                         sub->opaque_name.c_str(),
                                                                         sub->keys.empty() ? nullptr : sub->keys.data(),
                                                                         static_cast<uint32_t>(ops.size()),
                                                                         ops.data(),
                                                                         "",
                                                                         {nullptr, 0},
                                                                         {nullptr, 0},
                                                                         0});
  return true;
}

Monitor::Monitor(const MonitorOptions& options) : options_(options) {
  participant_ = lift::dds::MakeParticipant({options.domain, options.cyclone_config});
  const dds_entity_t pp = participant_->handle();
  participant_reader_ = lift::dds::CheckRc(dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
                                           "reader of DCPSParticipant");
  publication_reader_ = lift::dds::CheckRc(dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                                           "reader of DCPSPublication");
  subscription_reader_ = lift::dds::CheckRc(dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
                                            "reader of DCPSSubscription");
  lift::dds::ReaderOptions status_options;
  status_options.best_effort = true;
  status_options.history_depth = 1;
  status_ = std::make_unique<lift::dds::Reader<lift_msgs_Status>>(
      participant_, options.run_id.empty() ? "*" : lift::dds::RunPartition(options.run_id), status_options);
}

Monitor::~Monitor() {
  subscriptions_.clear();
  status_.reset();
  // The participant (and the built-in readers with it) goes with participant_.
}

bool Monitor::InRun(const std::vector<std::string>& partitions) const {
  if (options_.run_id.empty()) return true;
  const std::string& run = options_.run_id;
  for (const std::string& p : partitions) {
    if (p == run || p.rfind(run + ".", 0) == 0) return true;
  }
  return false;
}

void Monitor::TakeParticipants() {
  void* samples[64] = {nullptr};
  dds_sample_info_t infos[64];
  while (true) {
    const dds_return_t n = dds_take(participant_reader_, samples, infos, 64, 64);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      const auto* p = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
      const std::string guid = GuidHex(p->key);
      ParticipantInfo& info = participants_[guid];
      info.guid = guid;
      if (infos[i].valid_data) {
        info.host = Prop(p->qos, "__Hostname");
        info.process = Prop(p->qos, "__ProcessName");
        info.pid = Prop(p->qos, "__Pid");
      }
      info.alive = infos[i].instance_state == DDS_IST_ALIVE;
    }
    dds_return_loan(participant_reader_, samples, n);
  }
}

void Monitor::TakeEndpoints(dds_entity_t reader, bool writer) {
  void* samples[64] = {nullptr};
  dds_sample_info_t infos[64];
  while (true) {
    const dds_return_t n = dds_take(reader, samples, infos, 64, 64);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      const std::string guid = GuidHex(e->key);
      EndpointInfo& info = endpoints_[guid];
      info.guid = guid;
      info.writer = writer;
      info.alive = infos[i].instance_state == DDS_IST_ALIVE;
      if (!infos[i].valid_data) continue;
      info.participant_guid = GuidHex(e->participant_key);
      info.topic = e->topic_name ? e->topic_name : "";
      info.type = e->type_name ? e->type_name : "";
      info.partitions = Partitions(e->qos);
      dds_reliability_kind_t rel = DDS_RELIABILITY_BEST_EFFORT;
      dds_duration_t blocking = 0;
      info.reliable = dds_qget_reliability(e->qos, &rel, &blocking) && rel == DDS_RELIABILITY_RELIABLE;
      dds_durability_kind_t dur = DDS_DURABILITY_VOLATILE;
      info.transient_local = dds_qget_durability(e->qos, &dur) && dur >= DDS_DURABILITY_TRANSIENT_LOCAL;
      dds_history_kind_t hist = DDS_HISTORY_KEEP_LAST;
      int32_t depth = 0;
      info.keep_all = dds_qget_history(e->qos, &hist, &depth) && hist == DDS_HISTORY_KEEP_ALL;
      const dds_typeinfo_t* type_info = nullptr;
      if (writer && !info.type_info &&
          dds_builtintopic_get_endpoint_type_info(const_cast<dds_builtintopic_endpoint_t*>(e), &type_info) ==
              DDS_RETCODE_OK &&
          type_info != nullptr) {
        // The sample is loaned: keep our own copy. (Writers in this process
        // have none in their built-in sample: SEDP adds it on the wire.)
        info.type_info.reset(ddsi_typeinfo_dup(type_info), [](dds_typeinfo_t* t) {
          ddsi_typeinfo_fini(t);
          dds_free(t);
        });
      }
    }
    dds_return_loan(reader, samples, n);
  }
}

void Monitor::TakeStatus() {
  (void)status_->Take(
      [this](const lift_msgs_Status& s, const dds_sample_info_t&) {
        auto& row = status_rows_[{lift::dds::GetString(s.role), s.id}];
        if (!row) row = std::make_unique<StatusRow>();
        row->status = s;
        row->status.values = {};  // the loaned sequence is not ours to keep
        row->values.clear();
        for (uint32_t i = 0; i < s.values._length; ++i) {
          row->values.emplace_back(lift::dds::GetString(s.values._buffer[i].name), s.values._buffer[i].value);
        }
        row->received = Clock::now();
      },
      std::chrono::milliseconds(0), 256);
  // Name participants after the role their process reports.
  for (const auto& [key, row] : status_rows_) {
    const std::string host = lift::dds::GetString(row->status.host);
    const std::string pid = std::to_string(row->status.pid);
    for (auto& [guid, p] : participants_) {
      if (p.host == host && p.pid == pid) p.role = key.first + "." + std::to_string(key.second);
    }
  }
}

void Monitor::PollDiscovery(std::chrono::milliseconds timeout) {
  std::this_thread::sleep_for(timeout);
  TakeParticipants();
  TakeEndpoints(publication_reader_, true);
  TakeEndpoints(subscription_reader_, false);
  TakeStatus();
}

std::string FormatTable(const std::vector<std::vector<std::string>>& rows) {
  std::vector<size_t> width;
  for (const auto& row : rows) {
    if (row.size() > width.size()) width.resize(row.size(), 0);
    for (size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  }
  std::string out;
  for (const auto& row : rows) {
    std::string line;
    for (size_t i = 0; i < row.size(); ++i) {
      line += row[i];
      if (i + 1 < row.size()) line += std::string(width[i] - row[i].size() + 2, ' ');
    }
    out += line + "\n";
  }
  return out;
}

int Monitor::List(std::ostream& out) {
  Deadline deadline(options_);
  while (!deadline.Passed()) PollDiscovery(std::chrono::milliseconds(100));
  const std::string self = GuidHex([this] {
    dds_guid_t g{};
    dds_get_guid(participant_->handle(), &g);
    return g;
  }());

  // Participants of the run: those with an endpoint in its partitions.
  std::set<std::string> in_run;
  for (const auto& [guid, e] : endpoints_) {
    if (e.alive && InRun(e.partitions)) in_run.insert(e.participant_guid);
  }
  std::vector<std::vector<std::string>> rows = {{"PARTICIPANT", "HOST", "PID", "PROCESS", "ROLE"}};
  for (const auto& [guid, p] : participants_) {
    if (!p.alive || guid == self || (!options_.run_id.empty() && in_run.count(guid) == 0)) continue;
    rows.push_back({guid.substr(0, 24), p.host, p.pid, p.process, p.role.empty() ? "-" : p.role});
  }
  out << "participants (" << rows.size() - 1 << ")" << (options_.run_id.empty() ? "" : " in run " + options_.run_id)
      << ":\n"
      << FormatTable(rows);

  struct TopicRow {
    std::set<std::string> types, partitions;
    int writers = 0, readers = 0;
    std::set<std::string> qos;
  };
  std::map<std::string, TopicRow> topics;
  for (const auto& [guid, e] : endpoints_) {
    if (!e.alive || e.participant_guid == self || !InRun(e.partitions)) continue;
    TopicRow& t = topics[e.topic];
    t.types.insert(e.type);
    for (const auto& p : e.partitions) t.partitions.insert(p);
    (e.writer ? t.writers : t.readers)++;
    if (e.writer) {
      t.qos.insert(std::string(e.reliable ? "reliable" : "best-effort") +
                   (e.transient_local ? " transient-local" : " volatile") + (e.keep_all ? " keep-all" : " keep-last"));
    }
  }
  rows = {{"TOPIC", "TYPE", "WRITERS", "READERS", "PARTITIONS", "WRITER QOS"}};
  for (const auto& [name, t] : topics) {
    rows.push_back({name, Join({t.types.begin(), t.types.end()}, ","), std::to_string(t.writers),
                    std::to_string(t.readers), Join({t.partitions.begin(), t.partitions.end()}, ","),
                    Join({t.qos.begin(), t.qos.end()}, "; ")});
  }
  out << "topics (" << rows.size() - 1 << "):\n" << FormatTable(rows);
  return 0;
}

Monitor::Subscription* Monitor::Subscribe(const std::string& topic, std::ostream& out) {
  if (auto it = subscriptions_.find(topic); it != subscriptions_.end()) return it->second.get();
  if (failed_topics_.count(topic)) return nullptr;
  // Type info and QoS from the writers of the topic in the run.
  bool all_state = true;
  bool any_writer = false;
  std::string writer_guid;
  for (const auto& [guid, e] : endpoints_) {
    if (!e.writer || !e.alive || e.topic != topic || !InRun(e.partitions)) continue;
    any_writer = true;
    writer_guid = guid;
    all_state = all_state && e.transient_local && e.reliable && !e.keep_all;
  }
  if (!any_writer) return nullptr;

  const EndpointInfo& writer = endpoints_.at(writer_guid);
  if (!writer.type_info) {
    out << "# " << topic << ": its writers publish no type information (idlc -t?)\n";
    failed_topics_.insert(topic);
    return nullptr;
  }
  // Resolving asks the writers' TypeLookup service for unknown types.
  auto owned = std::make_unique<Subscription>();
  auto type = DynamicType::Resolve(participant_->handle(), writer.type_info.get(), DDS_SECS(5));
  if (type.ok()) {
    owned->type = *type;
  } else {
    out << "# " << topic << ": " << type.status().ToString() << " (samples shown by size)\n";
  }
  dds_topic_descriptor_t* desc = nullptr;
  const dds_return_t rc = dds_create_topic_descriptor(DDS_FIND_SCOPE_GLOBAL, participant_->handle(),
                                                      writer.type_info.get(), DDS_SECS(5), &desc);
  if (rc == DDS_RETCODE_OK) {
    owned->descriptor = desc;
  } else if (owned->type) {
    // Cyclone 0.10.2's type builder rejects bounded sequences (Unsupported).
    // An appendable reader type may be a prefix of the writer's (the DHEADER
    // skips the rest), so describe only the leading key members: instances
    // stay keyed like the writer's, takecdr never deserializes, and
    // DynamicType decodes the whole sample.
    if (!BuildPrefixDescriptor(*owned->type, writer.type, owned.get())) {
      out << "# " << topic << ": dds_create_topic_descriptor: " << dds_strretcode(rc)
          << " and its keys are not leading primitive/string members\n";
      failed_topics_.insert(topic);
      return nullptr;
    }
    Log("monitor")->debug("{}: dds_create_topic_descriptor: {}; using its key prefix", topic, dds_strretcode(rc));
  } else {
    out << "# " << topic << ": dds_create_topic_descriptor: " << dds_strretcode(rc)
        << (owned->type ? " (type " + owned->type->name() + " is not an appendable struct)" : "") << "\n";
    failed_topics_.insert(topic);
    return nullptr;
  }
  auto it = subscriptions_.emplace(topic, std::move(owned)).first;
  Subscription* sub = it->second.get();
  sub->topic = topic;
  const dds_topic_descriptor_t* descriptor = sub->descriptor ? sub->descriptor : sub->opaque.get();
  sub->type_name = descriptor->m_typename;
  sub->topic_entity = dds_create_topic(participant_->handle(), descriptor, topic.c_str(), nullptr, nullptr);
  if (sub->topic_entity < 0) {
    out << "# " << topic << ": dds_create_topic: " << dds_strretcode(sub->topic_entity) << "\n";
    sub->topic_entity = 0;
    subscriptions_.erase(it);
    failed_topics_.insert(topic);
    return nullptr;
  }
  lift::dds::Qos sqos;
  if (options_.run_id.empty()) {
    const char* all[] = {"*"};
    dds_qset_partition(sqos.get(), 1, all);
  } else {
    const std::string run = options_.run_id, shards = options_.run_id + ".*";
    const char* ps[] = {run.c_str(), shards.c_str()};
    dds_qset_partition(sqos.get(), 2, ps);
  }
  sub->subscriber =
      lift::dds::CheckRc(dds_create_subscriber(participant_->handle(), sqos.get(), nullptr), "monitor subscriber");
  lift::dds::Qos rqos;
  sub->reliable = all_state;
  if (all_state) {
    // State topics: KEEP_LAST writers never block, so a reliable reader is
    // free for them and gets the history (TRANSIENT_LOCAL).
    dds_qset_reliability(rqos.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(rqos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(rqos.get(), DDS_HISTORY_KEEP_LAST, 1);
  } else {
    dds_qset_reliability(rqos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_durability(rqos.get(), DDS_DURABILITY_VOLATILE);
    dds_qset_history(rqos.get(), DDS_HISTORY_KEEP_LAST, 32);
  }
  sub->reader = dds_create_reader(sub->subscriber, sub->topic_entity, rqos.get(), nullptr);
  if (sub->reader < 0) {
    out << "# " << topic << ": dds_create_reader: " << dds_strretcode(sub->reader) << "\n";
    subscriptions_.erase(it);
    failed_topics_.insert(topic);
    return nullptr;
  }
  sub->created = Clock::now();
  Log("monitor")->debug("subscribed to {} ({}, {})", topic, sub->type_name,
                        all_state ? "reliable transient-local" : "best-effort");
  return sub;
}

std::string Monitor::WriterParticipant(Subscription* sub, dds_instance_handle_t publication) {
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(sub->reader, publication);
  if (e == nullptr) return "";
  const std::string pguid = GuidHex(e->participant_key);
  dds_builtintopic_free_endpoint(e);
  return pguid;
}

std::string Monitor::WriterLabel(Subscription* sub, dds_instance_handle_t publication) {
  return ParticipantLabel(WriterParticipant(sub, publication));
}

std::string Monitor::ParticipantLabel(const std::string& pguid) const {
  auto it = participants_.find(pguid);
  if (it == participants_.end()) return pguid.empty() ? "?" : pguid.substr(0, 24);
  const ParticipantInfo& p = it->second;
  std::string label = p.role.empty() ? p.process : p.role;
  return label + "@" + p.host + ":" + p.pid;
}

int Monitor::Hz(const std::string& topic, std::ostream& out) {
  Deadline deadline(options_);
  struct ddsi_serdata* data[64];
  dds_sample_info_t infos[64];
  auto last_discovery = Clock::time_point{};
  while (!deadline.Passed()) {
    if (Clock::now() - last_discovery > std::chrono::milliseconds(200)) {
      PollDiscovery(std::chrono::milliseconds(0));
      last_discovery = Clock::now();
      std::set<std::string> topics;
      for (const auto& [guid, e] : endpoints_) {
        if (e.writer && e.alive && InRun(e.partitions) && (topic.empty() || e.topic == topic)) topics.insert(e.topic);
      }
      for (const std::string& t : topics) Subscribe(t, out);
    }
    for (auto& [name, sub] : subscriptions_) {
      while (true) {
        const dds_return_t n = dds_takecdr(sub->reader, data, 64, infos, DDS_ANY_STATE);
        if (n <= 0) break;
        for (int i = 0; i < n; ++i) {
          if (infos[i].valid_data) {
            WriterStats& w = sub->writers[infos[i].publication_handle];
            if (w.samples == 0) {
              w.first = Clock::now();
              w.participant = WriterParticipant(sub.get(), infos[i].publication_handle);
            }
            ++w.samples;
            w.bytes += ddsi_serdata_size(data[i]);
          }
          ddsi_serdata_unref(data[i]);
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const auto end = Clock::now();
  PollDiscovery(std::chrono::milliseconds(0));
  std::vector<std::vector<std::string>> rows = {{"TOPIC", "WRITER", "SAMPLES", "SAMPLES/S", "BYTES/S", "MEAN SIZE"}};
  for (const auto& [name, sub] : subscriptions_) {
    const double window = std::chrono::duration<double>(end - sub->created).count();
    uint64_t total_samples = 0, total_bytes = 0;
    for (const auto& [handle, w] : sub->writers) {
      total_samples += w.samples;
      total_bytes += w.bytes;
      rows.push_back({name, ParticipantLabel(w.participant), std::to_string(w.samples), Fixed(w.samples / window, 2),
                      HumanBytes(w.bytes / window) + "/s",
                      HumanBytes(static_cast<double>(w.bytes) / std::max<uint64_t>(1, w.samples))});
    }
    rows.push_back({name, "(all " + std::to_string(sub->writers.size()) + ")", std::to_string(total_samples),
                    Fixed(total_samples / window, 2), HumanBytes(total_bytes / window) + "/s",
                    HumanBytes(static_cast<double>(total_bytes) / std::max<uint64_t>(1, total_samples))});
  }
  if (subscriptions_.empty()) {
    out << "no writers of " << (topic.empty() ? "any topic" : "'" + topic + "'")
        << (options_.run_id.empty() ? "" : " in run " + options_.run_id) << " seen\n";
    return 1;
  }
  out << FormatTable(rows);
  out << "(best-effort sampling: a writer faster than the monitor reads shows fewer samples)\n";
  return 0;
}

int Monitor::Echo(const std::string& topic, std::ostream& out) {
  Deadline deadline(options_);
  struct ddsi_serdata* data[16];
  dds_sample_info_t infos[16];
  size_t printed = 0;
  std::vector<uint8_t> buffer;
  const auto start = Clock::now();
  Subscription* sub = nullptr;
  while (!deadline.Passed()) {
    if (sub == nullptr) {
      PollDiscovery(std::chrono::milliseconds(50));
      sub = Subscribe(topic, out);
      if (sub == nullptr && failed_topics_.count(topic)) return 1;
      if (sub != nullptr) {
        out << "# " << topic << " (" << sub->type_name << ", "
            << (sub->reliable ? "reliable transient-local" : "best-effort") << ")\n";
      }
      continue;
    }
    const dds_return_t n = dds_takecdr(sub->reader, data, 16, infos, DDS_ANY_STATE);
    if (n <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    for (int i = 0; i < n; ++i) {
      if (infos[i].valid_data && (options_.max_samples == 0 || printed < options_.max_samples)) {
        const uint32_t size = ddsi_serdata_size(data[i]);
        buffer.resize(size);
        ddsi_serdata_to_ser(data[i], 0, size, buffer.data());
        const double t = std::chrono::duration<double>(Clock::now() - start).count();
        PollDiscovery(std::chrono::milliseconds(0));
        out << "[" << Fixed(t, 3) << "s " << WriterLabel(sub, infos[i].publication_handle) << " " << size << " B] "
            << (sub->type ? sub->type->Format(buffer.data(), size, options_.format) : "<type not resolved>") << "\n";
        ++printed;
      }
      ddsi_serdata_unref(data[i]);
    }
    out.flush();
    if (options_.max_samples > 0 && printed >= options_.max_samples) break;
  }
  if (sub == nullptr) {
    out << "no writer of '" << topic << "'" << (options_.run_id.empty() ? "" : " in run " + options_.run_id)
        << " seen\n";
    return 1;
  }
  return 0;
}

int Monitor::StatusTable(std::ostream& out) {
  Deadline deadline(options_);
  while (!deadline.Passed()) PollDiscovery(std::chrono::milliseconds(100));
  if (status_rows_.empty()) {
    out << "no Status heartbeats" << (options_.run_id.empty() ? "" : " in run " + options_.run_id) << " within "
        << Fixed(options_.duration.count() / 1000.0, 1) << " s\n";
    return 1;
  }
  uint64_t learner_version = 0;
  bool have_learner = false;
  for (const auto& [key, row] : status_rows_) {
    if (key.first == "learner") {
      have_learner = true;
      learner_version = std::max(learner_version, row->status.policy_version);
    }
  }
  auto order = [](const std::string& role) {
    static const std::vector<std::string> kOrder = {"learner", "proposer", "reward", "actor"};
    auto it = std::find(kOrder.begin(), kOrder.end(), role);
    return it == kOrder.end() ? kOrder.size() : static_cast<size_t>(it - kOrder.begin());
  };
  std::vector<std::pair<std::string, uint32_t>> keys;
  for (const auto& [key, row] : status_rows_) keys.push_back(key);
  std::sort(keys.begin(), keys.end(), [&](const auto& a, const auto& b) {
    return std::make_tuple(order(a.first), a.first, a.second) < std::make_tuple(order(b.first), b.first, b.second);
  });
  const auto now = Clock::now();
  std::vector<std::vector<std::string>> rows = {
      {"ROLE", "ID", "RUN", "HOST", "PID", "INCARNATION", "VERSION", "LAG", "UPTIME", "AGE", "STATE", "VALUES"}};
  for (const auto& key : keys) {
    const StatusRow& r = *status_rows_[key];
    const lift_msgs_Status& s = r.status;
    std::vector<std::string> values;
    for (const auto& [name, v] : r.values) {
      char buf[96];
      std::snprintf(buf, sizeof(buf), "%s=%.4g", name.c_str(), v);
      values.emplace_back(buf);
    }
    char inc[24];
    std::snprintf(inc, sizeof(inc), "%016" PRIx64, s.incarnation);
    const std::string lag =
        have_learner && key.first != "learner"
            ? std::to_string(static_cast<int64_t>(learner_version) - static_cast<int64_t>(s.policy_version))
            : "-";
    rows.push_back({key.first, std::to_string(key.second), lift::dds::GetString(s.run_id), lift::dds::GetString(s.host),
                    std::to_string(s.pid), inc, std::to_string(s.policy_version), lag, Fixed(s.uptime_s, 0) + "s",
                    Fixed(std::chrono::duration<double>(now - r.received).count(), 1) + "s",
                    lift::dds::GetString(s.state), Join(values, " ")});
  }
  out << FormatTable(rows);
  return 0;
}

}  // namespace lift::monitor
